"""Selection boxes as float64 corner pairs, and the one segment/box test everything uses.

Why one predicate, elementwise: the brute-force reference and the index must agree
exactly, not "up to rounding". Both call ``segments_hit`` on the same float64 values
(float32 points converted, box corners computed once here), and every operation in it is
elementwise and correctly rounded, so a segment gets the same answer whichever array it
sits in.

The test, for segment a→b and the closed box [lo, hi]:
  1. the segment's bounding box overlaps the box (exact comparisons, touching counts);
  2. a vertex inside the closed box is a hit (exact comparisons);
  3. otherwise the slab test: per axis the parameter interval t ∈ [(lo−a)/d, (hi−a)/d]
     (an axis with d = 0 constrains nothing beyond step 1), intersected with [0, 1].
Step 1 makes the index's grid filter provably conservative (a hit always has an
overlapping bounding box, so it is always among the grid's candidates), and step 2 makes
vertex-only selection a subset of segment selection (rounding in the slab test can never
lose a segment whose vertex is inside). Touching a face, an edge or a corner exactly is a
hit whenever the touching point is representable; a zero-size box is a point.
"""

from __future__ import annotations

from collections.abc import Iterable

import numpy as np

from touchframe.scene import Box

BoxBounds = tuple[tuple[float, float, float], tuple[float, float, float]]
"""(lo, hi) corners in mm, float64 values as Python floats: hashable, so results cache."""


def box_bounds(box: Box | BoxBounds) -> BoxBounds:
    """Corners of a ``touchframe.scene.Box`` (centre, size) or of a (lo, hi) pair."""
    if isinstance(box, Box):
        c = np.asarray(box.center, dtype=np.float64).reshape(-1)
        s = np.asarray(box.size, dtype=np.float64).reshape(-1)
        if c.shape != (3,) or s.shape != (3,):
            raise ValueError(f"box centre and size need 3 values each, got {box}")
        if not (np.isfinite(c).all() and np.isfinite(s).all()):
            raise ValueError(f"box centre and size must be finite, got {box}")
        if (s < 0).any():
            raise ValueError(f"box size must be >= 0 mm on every axis, got {tuple(s.tolist())}")
        lo, hi = c - 0.5 * s, c + 0.5 * s
    else:
        try:
            lo_in, hi_in = box
        except (TypeError, ValueError):
            raise ValueError(f"a box is a touchframe.scene.Box or a (lo, hi) pair, got {box!r}") from None
        lo = np.asarray(lo_in, dtype=np.float64).reshape(-1)
        hi = np.asarray(hi_in, dtype=np.float64).reshape(-1)
        if lo.shape != (3,) or hi.shape != (3,):
            raise ValueError(f"box corners need 3 values each, got {box!r}")
        if not (np.isfinite(lo).all() and np.isfinite(hi).all()):
            raise ValueError(f"box corners must be finite, got {box!r}")
        if (lo > hi).any():
            raise ValueError(f"box lo corner must be <= hi corner on every axis, got {box!r}")
    return (tuple(float(v) for v in lo), tuple(float(v) for v in hi))  # type: ignore[return-value]


def all_bounds(boxes: Iterable[Box | BoxBounds]) -> list[BoxBounds]:
    return [box_bounds(b) for b in boxes]


def points_in(p: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """(K,) bool: which points (K, 3) lie in the closed box (exact comparisons)."""
    return ((p >= lo) & (p <= hi)).all(axis=1)


def segments_hit(a: np.ndarray, b: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """(K,) bool: which segments a[k]→b[k] (float64, (K, 3)) meet the closed box [lo, hi].

    Staged so the costly slab test runs only on segments that need it: most candidates are
    rejected by their bounding box or accepted by a vertex inside.
    """
    hit = ((np.maximum(a, b) >= lo) & (np.minimum(a, b) <= hi)).all(axis=1)
    idx = np.flatnonzero(hit)
    if not idx.size:
        return hit
    a, b = a[idx], b[idx]
    inside = points_in(a, lo, hi) | points_in(b, lo, hi)
    rest = np.flatnonzero(~inside)
    if rest.size:
        ar, d = a[rest], b[rest] - a[rest]
        flat = d == 0.0
        with np.errstate(divide="ignore", invalid="ignore"):
            t1 = (lo - ar) / d
            t2 = (hi - ar) / d
        near = np.where(flat, -np.inf, np.minimum(t1, t2)).max(axis=1)
        far = np.where(flat, np.inf, np.maximum(t1, t2)).min(axis=1)
        inside[rest] = np.maximum(near, 0.0) <= np.minimum(far, 1.0)
    hit[idx] = inside
    return hit


def segment_interval(a: np.ndarray, b: np.ndarray, lo: np.ndarray, hi: np.ndarray
                     ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(hit, t_enter, t_exit) per segment: the part a + t (b − a), t ∈ [t_enter, t_exit], in the box.

    ``hit`` is exactly ``segments_hit``; the parameters are meaningful where ``hit`` is
    true (clamped to [0, 1]; 0 and 1 exactly when the vertex itself is inside, so pieces
    of consecutive segments join at shared vertices).
    """
    hit = segments_hit(a, b, lo, hi)
    d = b - a
    flat = d == 0.0
    with np.errstate(divide="ignore", invalid="ignore"):
        t1 = (lo - a) / d
        t2 = (hi - a) / d
    near = np.where(flat, -np.inf, np.minimum(t1, t2)).max(axis=1)
    far = np.where(flat, np.inf, np.maximum(t1, t2)).min(axis=1)
    t0 = np.where(points_in(a, lo, hi), 0.0, np.clip(near, 0.0, 1.0))
    t1_ = np.where(points_in(b, lo, hi), 1.0, np.clip(far, 0.0, 1.0))
    t1_ = np.maximum(t1_, t0)
    return hit, t0, t1_
