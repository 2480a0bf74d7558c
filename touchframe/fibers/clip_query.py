"""Partial selection as compiled loops (numba): ``clip_compiled``, exactly ``clip.clip``'s pieces.

Why: ``clip.clip`` does Python and small-numpy work per selected streamline (~30 µs each), so a
selection of 10^4 streamlines would cost a third of a second per drag step. Here one loop walks
the selected streamlines' segments in place: per region the segment test of
``touchframe.fibers.grid_query`` (the reference's hit, bit for bit), then the entry and exit
parameters with ``boxes.segment_interval`` / ``spheres.segment_interval_sphere``'s float64
operations in their order (``fastmath`` off: no fused multiply-add), the intervals joined at
shared vertices, the window or the pieces chosen as ``clip`` chooses them, and the pieces'
points interpolated as ``clip._at`` does. A second loop writes the points once their count is
known. Long selections are split over the cores (``touchframe.fibers.parallel``).
"""

from __future__ import annotations

from collections.abc import Iterable

import numpy as np
from numba import njit

from touchframe.fibers import parallel
from touchframe.fibers.grid_query import _in_ball, _inside, _segment_hits, _segment_hits_sphere, slab
from touchframe.fibers.regions import Region, region_keys
from touchframe.fibers.spheres import SphereBounds
from touchframe.fibers.tractogram import Tractogram

SPLIT_POINTS = 1 << 16
"""Points of the selected streamlines above which the walk is split over the cores."""


@njit(cache=True, nogil=True)
def _interval(pts, p, q, sphere, lo, hi, c, r):
    """(hit, t0, t1) of segment pts[p]→pts[q] and one region (``regions.segment_interval_region``)."""
    hit = _segment_hits_sphere(pts, p, q, c, r, False) if sphere else _segment_hits(pts, p, q, lo, hi, False)
    if not hit:
        return False, 0.0, 0.0
    a0, a1, a2 = np.float64(pts[p, 0]), np.float64(pts[p, 1]), np.float64(pts[p, 2])
    b0, b1, b2 = np.float64(pts[q, 0]), np.float64(pts[q, 1]), np.float64(pts[q, 2])
    if sphere:
        d0, d1, d2 = b0 - a0, b1 - a1, b2 - a2
        w0, w1, w2 = c[0] - a0, c[1] - a1, c[2] - a2
        dd = d0 * d0 + d1 * d1 + d2 * d2
        wd = w0 * d0 + w1 * d1 + w2 * d2
        flat = dd == 0.0
        safe = 1.0 if flat else dd
        disc = max(wd * wd - safe * ((w0 * w0 + w1 * w1 + w2 * w2) - r * r), 0.0)
        root = np.sqrt(disc)
        near = min(max((wd - root) / safe, 0.0), 1.0)
        far = min(max((wd + root) / safe, 0.0), 1.0)
        t0 = 0.0 if (_in_ball(a0, a1, a2, c, r) or flat) else near
        t1 = 1.0 if (_in_ball(b0, b1, b2, c, r) or flat) else far
        return True, t0, max(t1, t0)
    near, far = slab(a0, a1, a2, b0, b1, b2, lo, hi)
    t0 = 0.0 if _inside(a0, a1, a2, lo, hi) else min(max(near, 0.0), 1.0)
    t1 = 1.0 if _inside(b0, b1, b2, lo, hi) else min(max(far, 0.0), 1.0)
    return True, t0, max(t1, t0)


@njit(cache=True, nogil=True)
def _windows(indices, pts, offsets, sphere, lo, hi, center, radius, between,
             out_src, out_s0, out_s1, scratch):
    """The pieces (streamline, s0, s1) of ``indices``, in ``clip``'s order; returns their count.

    ``scratch`` (4, n_regions, max segments + 1): per region the start and end of its
    intervals, and their count in ``scratch[2, k, 0]``."""
    n_regions = sphere.shape[0]
    found = 0
    for i in indices:
        first, stop = offsets[i], offsets[i + 1]
        n = stop - first
        for k in range(n_regions):
            m = 0
            sk, lk, hk, ck, rk = sphere[k], lo[k], hi[k], center[k], radius[k]
            # the segment tests' own first rejection (their bounding box), inline: most
            # segments of a selected streamline are far from a region
            if sk:
                x0, y0, z0 = ck[0] - rk, ck[1] - rk, ck[2] - rk
                x1, y1, z1 = ck[0] + rk, ck[1] + rk, ck[2] + rk
            else:
                x0, y0, z0, x1, y1, z1 = lk[0], lk[1], lk[2], hk[0], hk[1], hk[2]
            if n == 1:
                hit, _, _ = _interval(pts, first, first, sk, lk, hk, ck, rk)
                if hit:
                    scratch[0, k, 0] = 0.0
                    scratch[1, k, 0] = 0.0
                    m = 1
            else:
                for j in range(n - 1):
                    p, q = first + j, first + j + 1
                    a0, b0 = np.float64(pts[p, 0]), np.float64(pts[q, 0])
                    a1, b1 = np.float64(pts[p, 1]), np.float64(pts[q, 1])
                    a2, b2 = np.float64(pts[p, 2]), np.float64(pts[q, 2])
                    if (max(a0, b0) < x0 or min(a0, b0) > x1 or max(a1, b1) < y0 or min(a1, b1) > y1
                            or max(a2, b2) < z0 or min(a2, b2) > z1):
                        continue
                    hit, t0, t1 = _interval(pts, p, q, sk, lk, hk, ck, rk)
                    if not hit:
                        continue
                    s0, s1 = j + t0, j + t1
                    if m and scratch[1, k, m - 1] == s0:
                        scratch[1, k, m - 1] = s1
                    else:
                        scratch[0, k, m] = s0
                        scratch[1, k, m] = s1
                        m += 1
            scratch[2, k, 0] = m
        if not between:
            for k in range(n_regions):
                for q in range(int(scratch[2, k, 0])):
                    out_src[found], out_s0[found], out_s1[found] = i, scratch[0, k, q], scratch[1, k, q]
                    found += 1
            continue
        if n_regions == 0:
            continue
        empty = False
        for k in range(n_regions):
            if scratch[2, k, 0] == 0:
                empty = True
        if empty:
            continue
        # the shortest [L, R] meeting an interval of every region, the earliest among equals,
        # trying each interval end as L in ascending order (``clip._shortest_window``)
        n_ends = 0
        for k in range(n_regions):
            for q in range(int(scratch[2, k, 0])):
                scratch[3, 0, n_ends] = scratch[0, k, q]
                scratch[3, 0, n_ends + 1] = scratch[1, k, q]
                n_ends += 2
        lefts = np.sort(scratch[3, 0, :n_ends])
        best_l, best_r, have = 0.0, 0.0, False
        for e in range(n_ends):
            left = lefts[e]
            if e and left == lefts[e - 1]:
                continue
            right = left
            ok = True
            for k in range(n_regions):
                reach = np.inf
                any_reach = False
                for q in range(int(scratch[2, k, 0])):
                    if scratch[1, k, q] >= left:
                        any_reach = True
                        reach = min(reach, max(scratch[0, k, q], left))
                if not any_reach:
                    ok = False
                    break
                right = max(right, reach)
            if ok and (not have or right - left < best_r - best_l):
                best_l, best_r, have = left, right, True
        if have:
            out_src[found], out_s0[found], out_s1[found] = i, best_l, best_r
            found += 1
    return found


@njit(cache=True, nogil=True, inline="always")
def _at(pts, first, n, s, out, row):
    k = min(int(np.floor(s)), n - 1)
    t = s - k
    for axis in range(3):
        a = np.float64(pts[first + k, axis])
        if t == 0.0 or k == n - 1:
            out[row, axis] = a
        else:
            out[row, axis] = a + t * (np.float64(pts[first + k + 1, axis]) - a)


@njit(cache=True, nogil=True)
def _piece_points(src, s0, s1):
    """Points per piece (``clip._piece``): one where s0 == s1, else both ends and the vertices
    strictly between."""
    counts = np.empty(src.shape[0], np.int64)
    for p in range(src.shape[0]):
        if s1[p] == s0[p]:
            counts[p] = 1
        else:
            counts[p] = 2 + max(0, int(np.ceil(s1[p])) - int(np.floor(s0[p])) - 1)
    return counts


@njit(cache=True, nogil=True)
def _fill(src, s0, s1, pts, offsets, starts, out):
    for p in range(src.shape[0]):
        i = src[p]
        first, n = offsets[i], offsets[i + 1] - offsets[i]
        row = starts[p]
        _at(pts, first, n, s0[p], out, row)
        if s1[p] == s0[p]:
            continue
        for v in range(int(np.floor(s0[p])) + 1, int(np.ceil(s1[p]))):
            row += 1
            for axis in range(3):
                out[row, axis] = np.float64(pts[first + v, axis])
        _at(pts, first, n, s1[p], out, row + 1)


def _regions(include: Iterable[Region]):
    keys = region_keys(include)
    k = len(keys)
    sphere = np.zeros(k, bool)
    lo, hi, center = (np.zeros((k, 3), np.float64) for _ in range(3))
    radius = np.zeros(k, np.float64)
    for n, key in enumerate(keys):
        if isinstance(key, SphereBounds):
            sphere[n], center[n], radius[n] = True, key.center, key.radius
        else:
            lo[n], hi[n] = key[0], key[1]
    return sphere, lo, hi, center, radius


def clip_compiled(tractogram: Tractogram, selected: np.ndarray, include: Iterable[Region],
                  mode: str = "between") -> tuple[Tractogram, np.ndarray]:
    """``clip.clip(tractogram, selected, include, mode)``, compiled: the same pieces, bit for bit."""
    if mode not in ("between", "inside"):
        raise ValueError(f"clip mode must be 'between' or 'inside', got {mode!r}")
    regions = _regions(include)
    sel = np.asarray(selected)
    indices = np.flatnonzero(sel) if sel.dtype == bool else sel.astype(np.int64).reshape(-1)
    offsets, pts = tractogram.offsets, tractogram.points
    lengths = offsets[indices + 1] - offsets[indices]
    done = np.cumsum(lengths)
    parts = parallel.even_slices(done, parallel.threads(int(done[-1]) if len(done) else 0, SPLIT_POINTS))
    longest = int(lengths.max()) if len(lengths) else 1
    found: list[tuple[np.ndarray, np.ndarray, np.ndarray]] = [None] * len(parts)  # type: ignore[list-item]

    def walk(t: int) -> None:
        a, b = parts[t]
        chunk = indices[a:b]
        capacity = int(lengths[a:b].sum()) * max(1, len(regions[0])) + 1  # at most an interval a segment
        src, s0, s1 = np.empty(capacity, np.int64), np.empty(capacity), np.empty(capacity)
        scratch = np.empty((4, max(1, len(regions[0])), 2 * max(1, len(regions[0])) * (longest + 1)))
        n = _windows(chunk, pts, offsets, *regions, mode == "between", src, s0, s1, scratch)
        found[t] = (src[:n], s0[:n], s1[:n])

    parallel.run(walk, len(parts), "fiber-clip")
    src, s0, s1 = (np.concatenate(c) for c in zip(*found, strict=True)) if found else (
        np.zeros(0, np.int64), np.zeros(0), np.zeros(0))
    if not len(src):
        return Tractogram(np.zeros((0, 3), np.float32), np.zeros(1, np.int64)), np.zeros(0, np.int64)
    counts = _piece_points(src, s0, s1)
    piece_offsets = np.concatenate(([0], np.cumsum(counts)))
    out = np.empty((int(piece_offsets[-1]), 3), np.float64)
    _fill(src, s0, s1, pts, offsets, piece_offsets[:-1], out)
    return Tractogram(out.astype(np.float32), piece_offsets), src
