"""Streamline simplification with a tolerance in mm (Douglas-Peucker), and its error.

Why: without a GPU, geometry dominates a fiber frame (llvmpipe draws ~5 M segments/s), and
tractography steps are far finer than a moving picture needs: a 1 mm step on a smooth curve
is straight to within hundredths of a mm over several steps. While the view moves the renderer
draws the simplified streamlines and refines when it stops (``renderers.illustrative.fibers``).

Douglas-Peucker keeps a subsequence of each streamline's points, the first and the last always,
such that every dropped point lies within ``tolerance_mm`` of the segment between the kept
points around it. So the error of a point (its distance to the simplified polyline, measured
to the segment that spans it) is at most the tolerance by construction; ``max_error_mm`` and
``mean_error_mm`` measure it.

Vectorised: instead of recursing per streamline, every open interval of every streamline is
one row of a numpy batch; each round finds all the intervals' farthest interior points at
once and splits those beyond the tolerance, so the Python loop runs as many rounds as the
deepest recursion (tens), not once per streamline. float64 throughout; streamlines are taken
in chunks of about ``CHUNK_POINTS`` points so the scratch stays small at 10^7 points.
"""

from __future__ import annotations

import weakref

import numpy as np

from touchframe.fibers.tractogram import Tractogram

CHUNK_POINTS = 1 << 20
"""Points per batch: float64 scratch of a few tens of MB."""

_KEPT: weakref.WeakKeyDictionary[Tractogram, tuple[weakref.ref[Tractogram], np.ndarray]] = (
    weakref.WeakKeyDictionary())
"""simplified -> (its original, kept point indices): lets the error measures skip a search."""


def _segment_distance(p: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Distance of points ``p`` to segments ``a``-``b`` (row-wise, float64)."""
    ab = b - a
    den = np.einsum("ij,ij->i", ab, ab)
    t = np.einsum("ij,ij->i", p - a, ab) / np.where(den > 0.0, den, 1.0)
    t = np.clip(np.where(den > 0.0, t, 0.0), 0.0, 1.0)
    d = p - (a + t[:, None] * ab)
    return np.sqrt(np.einsum("ij,ij->i", d, d))


def _keep_chunk(pts: np.ndarray, offsets: np.ndarray, tolerance: float) -> np.ndarray:
    """Kept-point mask for streamlines with local ``offsets`` over ``pts`` (float64)."""
    keep = np.zeros(len(pts), dtype=bool)
    keep[offsets[:-1]] = True
    keep[offsets[1:] - 1] = True
    lo, hi = offsets[:-1], offsets[1:] - 1
    open_ = hi - lo >= 2
    lo, hi = lo[open_], hi[open_]
    while lo.size:
        inner = hi - lo - 1
        starts = np.concatenate(([0], np.cumsum(inner)[:-1]))
        owner = np.repeat(np.arange(lo.size), inner)
        idx = np.arange(int(inner.sum())) - starts[owner] + lo[owner] + 1
        dist = _segment_distance(pts[idx], pts[lo[owner]], pts[hi[owner]])
        worst = np.maximum.reduceat(dist, starts)
        split = worst > tolerance
        if not split.any():
            break
        # the first point reaching its interval's maximum (a stable, deterministic choice)
        at_max = np.flatnonzero(dist == worst[owner])
        first = at_max[np.unique(owner[at_max], return_index=True)[1]]
        k = idx[first][split]
        keep[k] = True
        lo2 = np.concatenate((lo[split], k))
        hi2 = np.concatenate((k, hi[split]))
        open_ = hi2 - lo2 >= 2
        lo, hi = lo2[open_], hi2[open_]
    return keep


def simplify_indices(tractogram: Tractogram, tolerance_mm: float) -> np.ndarray:
    """Indices (into ``tractogram.points``, increasing) of the points Douglas-Peucker keeps."""
    if not np.isfinite(tolerance_mm) or tolerance_mm < 0:
        raise ValueError(f"tolerance must be a finite number of mm >= 0, got {tolerance_mm}")
    offsets = tractogram.offsets
    n = tractogram.n_streamlines
    if tolerance_mm == 0 or n == 0:
        return np.arange(tractogram.n_points, dtype=np.int64)
    parts = []
    s = 0
    while s < n:
        # as many whole streamlines as fit in a chunk (at least one)
        e = int(np.searchsorted(offsets, offsets[s] + CHUNK_POINTS, side="right")) - 1
        e = min(max(e, s + 1), n)
        p0, p1 = int(offsets[s]), int(offsets[e])
        pts = tractogram.points[p0:p1].astype(np.float64)
        keep = _keep_chunk(pts, offsets[s:e + 1] - p0, float(tolerance_mm))
        parts.append(np.flatnonzero(keep) + p0)
        s = e
    return np.concatenate(parts)


def simplify_tractogram(tractogram: Tractogram, tolerance_mm: float) -> Tractogram:
    """The same streamlines (same order, same count) with the points Douglas-Peucker keeps."""
    kept = simplify_indices(tractogram, tolerance_mm)
    owner = np.searchsorted(tractogram.offsets, kept, side="right") - 1
    lengths = np.bincount(owner, minlength=tractogram.n_streamlines)
    out = Tractogram(tractogram.points[kept], np.concatenate(([0], np.cumsum(lengths))))
    _KEPT[out] = (weakref.ref(tractogram), kept)
    return out


def point_errors_mm(original: Tractogram, kept: np.ndarray) -> np.ndarray:
    """(P,) distance of every original point to the segment of kept points that spans it."""
    kept = np.asarray(kept, dtype=np.int64)
    out = np.zeros(original.n_points)
    for p0 in range(0, original.n_points, CHUNK_POINTS):
        p1 = min(p0 + CHUNK_POINTS, original.n_points)
        j = np.arange(p0, p1)
        right = np.searchsorted(kept, j, side="left")      # first kept index >= j
        right = np.minimum(right, len(kept) - 1)
        left = np.maximum(right - 1, 0)
        exact = kept[right] == j
        a = original.points[kept[left]].astype(np.float64)
        b = original.points[kept[right]].astype(np.float64)
        d = _segment_distance(original.points[j].astype(np.float64), a, b)
        out[p0:p1] = np.where(exact, 0.0, d)
    return out


def _errors(original: Tractogram, simplified: Tractogram) -> np.ndarray:
    known = _KEPT.get(simplified)
    if known is not None and known[0]() is original:
        return point_errors_mm(original, known[1])
    return _errors_general(original, simplified)


def _errors_general(original: Tractogram, simplified: Tractogram) -> np.ndarray:
    """Distance of every original point to its streamline's simplified polyline (any polyline)."""
    if original.n_streamlines != simplified.n_streamlines:
        raise ValueError(f"{original.n_streamlines} original streamlines but "
                         f"{simplified.n_streamlines} simplified")
    out = np.zeros(original.n_points)
    for i in range(original.n_streamlines):
        o = original.streamline(i).astype(np.float64)
        s = simplified.streamline(i).astype(np.float64)
        a, b = (s[:-1], s[1:]) if len(s) > 1 else (s, s)
        m, k = len(o), len(a)
        d = _segment_distance(np.repeat(o, k, axis=0), np.tile(a, (m, 1)), np.tile(b, (m, 1)))
        out[original.offsets[i]:original.offsets[i + 1]] = d.reshape(m, k).min(axis=1)
    return out


def max_error_mm(original: Tractogram, simplified: Tractogram) -> float:
    """Largest distance of an original point to the simplified polyline of its streamline."""
    e = _errors(original, simplified)
    return float(e.max()) if e.size else 0.0


def mean_error_mm(original: Tractogram, simplified: Tractogram) -> float:
    """Mean distance of the original points to the simplified polylines."""
    e = _errors(original, simplified)
    return float(e.mean()) if e.size else 0.0
