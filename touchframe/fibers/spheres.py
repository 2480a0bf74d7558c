"""Selection spheres as float64 (centre, radius), and the one segment/sphere test everything uses.

Why one predicate, elementwise (as ``boxes``): the brute-force reference and the index must
agree exactly. Both call ``segments_hit_sphere`` on the same float64 values, and every
operation is elementwise, so a segment gets the same answer whichever array it sits in.

The test, for segment a→b and the closed ball |p − c| ≤ r:
  1. the segment's bounding box overlaps the sphere's box [c − r, c + r] (exact comparisons,
     touching counts): what the index's grid filter is conservative for, as for boxes; a
     segment within r of c always passes (its nearest point lies in that box);
  2. a vertex in the closed ball is a hit (inside the box [c − r, c + r] by exact comparisons,
     the grid's own filter, and |a − c|² ≤ r², the same sum in the same order);
  3. otherwise the nearest point of the segment: t = clamp((c − a)·d / d·d, 0, 1),
     p = a + t d, hit when |c − p|² ≤ r². A zero-length segment (d·d = 0) is its vertex,
     decided by step 2 alone: no division by zero, no NaN.
Step 2 makes vertex-only selection a subset of segment selection, as for boxes. A sphere of
radius 0 is a point.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from touchframe.scene import Sphere


class SphereBounds(NamedTuple):
    """A sphere's float64 values as Python floats: hashable, so answers cache by them."""

    center: tuple[float, float, float]
    radius: float

    def box(self) -> tuple[tuple[float, float, float], tuple[float, float, float]]:
        """The axis-aligned box [c − r, c + r]: the grid's candidate filter."""
        (x, y, z), r = self.center, self.radius
        return (x - r, y - r, z - r), (x + r, y + r, z + r)


def sphere_bounds(sphere: Sphere | SphereBounds) -> SphereBounds:
    """Validated float values of a ``touchframe.scene.Sphere`` (or of a ``SphereBounds``)."""
    c = np.asarray(sphere.center, dtype=np.float64).reshape(-1)
    r = float(sphere.radius)
    if c.shape != (3,):
        raise ValueError(f"sphere centre needs 3 values, got {sphere}")
    if not (np.isfinite(c).all() and math.isfinite(r)):
        raise ValueError(f"sphere centre and radius must be finite, got {sphere}")
    if r < 0:
        raise ValueError(f"sphere radius must be >= 0 mm, got {r}")
    return SphereBounds((float(c[0]), float(c[1]), float(c[2])), r)


def _dist2(p: np.ndarray, c: np.ndarray) -> np.ndarray:
    w = p - c
    return w[:, 0] * w[:, 0] + w[:, 1] * w[:, 1] + w[:, 2] * w[:, 2]


def points_in_sphere(p: np.ndarray, c: np.ndarray, r: float) -> np.ndarray:
    """(K,) bool: which float64 points (K, 3) lie in the closed ball.  The box test first
    keeps the answer within what the grid filter passes, whatever the rounding of the sum."""
    return ((p >= c - r) & (p <= c + r)).all(axis=1) & (_dist2(p, c) <= r * r)


def segments_hit_sphere(a: np.ndarray, b: np.ndarray, c: np.ndarray, r: float) -> np.ndarray:
    """(K,) bool: which segments a[k]→b[k] (float64, (K, 3)) meet the closed ball (c, r).

    Staged as ``boxes.segments_hit``: the bounding-box test rejects most candidates, a vertex
    inside accepts most of the rest, the nearest-point test runs on the few left."""
    lo, hi = c - r, c + r
    hit = ((np.maximum(a, b) >= lo) & (np.minimum(a, b) <= hi)).all(axis=1)
    idx = np.flatnonzero(hit)
    if not idx.size:
        return hit
    a, b = a[idx], b[idx]
    inside = points_in_sphere(a, c, r) | points_in_sphere(b, c, r)
    rest = np.flatnonzero(~inside)
    if rest.size:
        ar, d = a[rest], b[rest] - a[rest]
        w = c - ar
        dd = d[:, 0] * d[:, 0] + d[:, 1] * d[:, 1] + d[:, 2] * d[:, 2]
        wd = w[:, 0] * d[:, 0] + w[:, 1] * d[:, 1] + w[:, 2] * d[:, 2]
        flat = dd == 0.0  # a zero-length segment: its vertex, already tested (outside)
        t = np.clip(wd / np.where(flat, 1.0, dd), 0.0, 1.0)
        nearest = ar + t[:, None] * d
        inside[rest] = ~flat & (_dist2(nearest, c) <= r * r)
    hit[idx] = inside
    return hit


def segment_interval_sphere(a: np.ndarray, b: np.ndarray, c: np.ndarray, r: float
                            ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(hit, t_enter, t_exit) per segment: the part a + t (b − a), t ∈ [t_enter, t_exit], in the ball.

    ``hit`` is exactly ``segments_hit_sphere``; the parameters (where ``hit``) come from the
    roots of |a + t d − c|² = r², clamped to [0, 1]; 0 and 1 exactly when the vertex itself is
    inside, so pieces of consecutive segments join at shared vertices (as ``boxes``)."""
    hit = segments_hit_sphere(a, b, c, r)
    d = b - a
    w = c - a
    dd = (d * d).sum(axis=1)
    wd = (w * d).sum(axis=1)
    flat = dd == 0.0
    safe = np.where(flat, 1.0, dd)
    disc = np.maximum(wd * wd - safe * ((w * w).sum(axis=1) - r * r), 0.0)
    root = np.sqrt(disc)
    near = np.clip((wd - root) / safe, 0.0, 1.0)
    far = np.clip((wd + root) / safe, 0.0, 1.0)
    t0 = np.where(points_in_sphere(a, c, r) | flat, 0.0, near)
    t1 = np.where(points_in_sphere(b, c, r) | flat, 1.0, far)
    t1 = np.maximum(t1, t0)
    return hit, t0, t1
