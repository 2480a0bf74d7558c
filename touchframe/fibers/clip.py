"""Partial selection (the thesis's future work): only the parts of the selected streamlines
that are inside the boxes (or spheres), or between them.

A streamline is parameterized by s ∈ [0, n − 1]: point k at s = k, segment k from s = k to
k + 1. Per box, the part inside is a union of s-intervals (a convex box or sphere meets each
segment in one interval, ``segment_interval`` / ``segment_interval_sphere``; consecutive ones
join at a shared vertex inside).

  * ``mode="inside"``: every maximal piece inside each include box (pieces of different
    boxes are separate, so overlapping boxes give overlapping pieces);
  * ``mode="between"``: the shortest piece of the streamline that has a point in every
    include box (for two boxes: from where it leaves the one to where it enters the other;
    a single point where the boxes overlap). Its ends lie on the box surfaces.

Piece ends are interpolated in float64 and stored as float32 like the rest of the points.
Streamlines that are not selected, or that miss a box, give nothing. Per-streamline Python
work: meant for the few thousand selected streamlines, not for the whole tractogram.
"""

from __future__ import annotations

from collections.abc import Iterable

import numpy as np

from touchframe.fibers.regions import Region, RegionKey, region_keys, segment_interval_region
from touchframe.fibers.tractogram import Tractogram

Interval = tuple[float, float]


def _inside_intervals(pts: np.ndarray, key: RegionKey) -> list[Interval]:
    """Maximal s-intervals of one streamline (float64 points) inside the closed box or ball."""
    if len(pts) == 1:  # a single point: in (s = 0) or not
        return [(0.0, 0.0)] if bool(segment_interval_region(key, pts, pts)[0][0]) else []
    hit, t0, t1 = segment_interval_region(key, pts[:-1], pts[1:])
    out: list[Interval] = []
    for k in np.flatnonzero(hit).tolist():
        s0, s1 = k + float(t0[k]), k + float(t1[k])
        if out and out[-1][1] == s0:
            out[-1] = (out[-1][0], s1)
        else:
            out.append((s0, s1))
    return out


def _at(pts: np.ndarray, s: float) -> np.ndarray:
    k = min(int(np.floor(s)), len(pts) - 1)
    t = s - k
    if t == 0.0 or k == len(pts) - 1:
        return pts[k]
    return pts[k] + t * (pts[k + 1] - pts[k])


def _piece(pts: np.ndarray, s0: float, s1: float) -> np.ndarray:
    """Points of the streamline from s0 to s1: the two ends and the vertices strictly between."""
    inner = np.arange(int(np.floor(s0)) + 1, int(np.ceil(s1)))
    if s1 == s0:
        return _at(pts, s0)[None, :]
    return np.vstack((_at(pts, s0)[None, :], pts[inner], _at(pts, s1)[None, :]))


def _shortest_window(per_box: list[list[Interval]]) -> Interval | None:
    """Smallest [L, R] that meets one interval of every box (earliest among equals)."""
    if not per_box or any(not ivs for ivs in per_box):
        return None
    best: Interval | None = None
    for left in sorted({v for ivs in per_box for iv in ivs for v in iv}):
        right = left
        for ivs in per_box:
            reach = [max(a, left) for a, b in ivs if b >= left]
            if not reach:
                right = None
                break
            right = max(right, min(reach))
        if right is not None and (best is None or right - left < best[1] - best[0]):
            best = (left, right)
    return best


def clip(tractogram: Tractogram, selected: np.ndarray, include: Iterable[Region],
         mode: str = "between") -> tuple[Tractogram, np.ndarray]:
    """(pieces, source): the pieces as a tractogram and the streamline each came from.

    ``selected``: a bool mask (S,) or streamline indices, usually ``FiberIndex.query``'s.
    """
    if mode not in ("between", "inside"):
        raise ValueError(f"clip mode must be 'between' or 'inside', got {mode!r}")
    boxes = region_keys(include)
    sel = np.asarray(selected)
    indices = np.flatnonzero(sel) if sel.dtype == bool else sel.astype(np.int64).reshape(-1)
    pieces: list[np.ndarray] = []
    source: list[int] = []
    for i in indices.tolist():
        pts = tractogram.streamline(i).astype(np.float64)
        per_box = [_inside_intervals(pts, key) for key in boxes]
        if mode == "inside":
            for ivs in per_box:
                for s0, s1 in ivs:
                    pieces.append(_piece(pts, s0, s1))
                    source.append(i)
        else:
            window = _shortest_window(per_box)
            if window is not None:
                pieces.append(_piece(pts, *window))
                source.append(i)
    if not pieces:
        return Tractogram(np.zeros((0, 3), np.float32), np.zeros(1, np.int64)), np.zeros(0, np.int64)
    return Tractogram.from_arrays(pieces), np.array(source, dtype=np.int64)
