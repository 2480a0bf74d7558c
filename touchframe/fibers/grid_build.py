"""The segment grid's build as two compiled walks over the points (numba).

Why compiled code (the index must build no slower than the file reads): the grid is a
counting sort of runs by cell, and every step of it is one look at a point and its
predecessor. numpy would do each step as a pass over 10^8-element temporaries (flat cells,
run starts, crossings, keys, a sort per chunk, a scatter). One loop per point does the same
work in registers, twice: the first walk
counts the entries of every cell, the second writes each entry at the next slot of its
*bucket* (256 consecutive cells) with the cell's low byte, and ``sort_buckets`` then orders
each bucket by cell through a scratch copy that stays in cache. Why buckets: writing each
entry straight to its cell's slot keeps ~10^5 write fronts (one per cell, three arrays) that
do not fit the cache. Both walks visit the points in the same order and every step is stable,
so a cell's entries come out in ascending first segment (a run is written when it ends, before
any later run or crossing).

Why the build into the index file (``tractogram_cache.PackedEntry.build_grid``, so its arrays
are file pages, not private memory) is slower than into private arrays, measured at 3*10^6
streamlines (1.2 GB of entries, 2 threads on 2 cores shared with other work, so compared in CPU
seconds from ``/proc/self/stat``, file and private builds interleaved in one process): the
count walk and the sort are the same; the write walk costs ~1 s more CPU (system 1.3-1.9 s
against 0.6-0.7 s, user 3.6-4.6 s either way). Every page's first write through a shared file map
is a page-cache fault (ext4 reads the fallocated, unwritten page as zeros, adds it to the page
cache, charges it, then ``page_mkwrite``), ~3*10^5 of them as for private pages, each ~2.5x
dearer. Measured not to help: ``MADV_POPULATE_WRITE`` of the arrays first (the same work, done
up front: system 1.5-2.8 s, no faster in all); ``MADV_HUGEPAGE`` (large folios: 4*10^3 faults
instead of 3*10^5, the same system time, so the cost is per byte, not per fault); the scratch
cell bytes private (within the noise). Where the kernel writes dirty pages back during the
build (another writer's dirty data, or the index's own at 10^7: 4 GB, over the background
threshold), the sort re-faults the pages cleaned under it (4-11*10^4 faults at 3*10^6 during a
concurrent 12 GB write, none without). At 10^7 (4 GB of entries; two runs each, seconds of the
build: private 25.2 and 27.0, file-backed 36.0 and 38.0): the count walk the same (~10 s), the
write walk 5-7 s longer (system 5.9-6.8 s against 1.9-2.3 s; 3*10^5 of its faults major, the
page not in the cache), the sort ~4 s longer (5.7-6.7*10^5 faults on pages written back under
it, against none). A private buffer per range of buckets, written out with
``pwrite``, would avoid the faults but costs one write walk over all points per range (a walk
is ~3.5 CPU s at 3*10^6, more than the faults). What was lost outside the walks: the commit's
``mmap.flush`` held the GIL through the whole sync (0.5-1.1 s at 3*10^6 of the caller's build
time), now a GIL-free ``fdatasync`` in the background (``tractogram_cache.MAPS_SYNC_WITH_FILE``).

The arithmetic is the query's (``SegmentGrid.cells_of``): float32 ``(p - origin) * (1 /
cell)`` floored, so the filter stays conservative. ``fastmath`` stays off: reassociation would
break that equality. Compiled once per install (``cache=True``: next to this file, or numba's
user cache directory where that is read-only).
"""

from __future__ import annotations

import numpy as np
from numba import njit

MAX_RUN = 255
"""Segments per entry at most (``count`` is uint8)."""
BUCKET_BITS = 8
"""Cells per bucket: 2^8, so an entry's cell within its bucket fits a byte."""
BUCKET_MASK = (1 << BUCKET_BITS) - 1


@njit(cache=True, nogil=True)
def extent(pts: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(min, max) per axis of (P, 3) float32 points, in one pass, as float64."""
    lo = np.empty(3, np.float64)
    hi = np.empty(3, np.float64)
    for k in range(3):
        lo[k] = np.inf
        hi[k] = -np.inf
    for i in range(pts.shape[0]):
        for k in range(3):
            v = pts[i, k]
            if v < lo[k]:
                lo[k] = v
            if v > hi[k]:
                hi[k] = v
    return lo, hi


@njit(cache=True, nogil=True, inline="always")
def _emit(cell, first, n, sid, place, per_cell, bucket_free, point, count, streamline, low):
    """One entry per ``MAX_RUN`` segments of a run of ``n`` segments from ``first``: counted in
    its cell, or written at its bucket's next slot with the cell's low bits."""
    while n > 0:
        m = min(n, MAX_RUN)
        if place:
            b = cell >> BUCKET_BITS
            slot = bucket_free[b]
            bucket_free[b] = slot + 1
            point[slot] = first
            count[slot] = m
            streamline[slot] = sid
            low[slot] = cell & BUCKET_MASK
        else:
            per_cell[cell] += 1
        first += m
        n -= m


@njit(cache=True, nogil=True)
def walk(pts: np.ndarray, offsets: np.ndarray, s_begin: int, s_end: int, origin32: np.ndarray,
         inv_cell: np.float32, dims: np.ndarray, place: bool, per_cell: np.ndarray,
         bucket_free: np.ndarray, point: np.ndarray, count: np.ndarray, streamline: np.ndarray,
         low: np.ndarray) -> None:
    """Count (``place`` False: ``per_cell`` += entries) or write (``place`` True: each entry at
    its bucket's ``bucket_free`` slot, advanced) the runs of streamlines ``s_begin``..``s_end -
    1`` and the extra cells of their crossings.

    A run is a streamline's consecutive points in one cell, listed from the segment entering the
    cell (none at the streamline's first point) to the one leaving it, or the last point's own
    zero-length segment. A segment whose bounding box overlaps more cells than its two end cells
    is also listed (count 1) in each of those."""
    nx, ny, nz = dims[0], dims[1], dims[2]
    ox, oy, oz = origin32[0], origin32[1], origin32[2]
    for s in range(s_begin, s_end):
        p0, p1 = offsets[s], offsets[s + 1]
        px = py = pz = 0
        cur = -1
        seg0 = p0
        for p in range(p0, p1):
            # (p - origin) >= 0 exactly (the origin is the minimum), so truncation is the floor;
            # compared as floats first: a span over float32's range gives inf, clamped here
            fx = (pts[p, 0] - ox) * inv_cell
            fy = (pts[p, 1] - oy) * inv_cell
            fz = (pts[p, 2] - oz) * inv_cell
            ix = int(fx) if fx < nx else nx - 1
            iy = int(fy) if fy < ny else ny - 1
            iz = int(fz) if fz < nz else nz - 1
            cell = (ix * ny + iy) * nz + iz
            if p == p0:
                cur, seg0 = cell, p
            elif cell != cur:
                # the run in the previous cell ends with the segment p-1 -> p leaving it
                _emit(cur, seg0, p - seg0, s, place, per_cell, bucket_free, point, count,
                      streamline, low)
                if abs(ix - px) + abs(iy - py) + abs(iz - pz) >= 2:
                    for cx in range(min(ix, px), max(ix, px) + 1):
                        for cy in range(min(iy, py), max(iy, py) + 1):
                            for cz in range(min(iz, pz), max(iz, pz) + 1):
                                c = (cx * ny + cy) * nz + cz
                                if c != cur and c != cell:
                                    _emit(c, p - 1, 1, s, place, per_cell, bucket_free, point,
                                          count, streamline, low)
                cur, seg0 = cell, p - 1
            px, py, pz = ix, iy, iz
        if p1 > p0:
            _emit(cur, seg0, p1 - seg0, s, place, per_cell, bucket_free, point, count,
                  streamline, low)


@njit(cache=True, nogil=True)
def sort_buckets(cell_start: np.ndarray, b_begin: int, b_end: int, point: np.ndarray,
                 count: np.ndarray, streamline: np.ndarray, low: np.ndarray) -> None:
    """Within each bucket ``b_begin``..``b_end - 1``, order the entries by cell, stably (a
    counting sort through a scratch copy of the widest bucket: a few hundred kB, in cache, for
    a brain; as big as the entries themselves only when everything lies in 256 cells)."""
    n_cells = cell_start.shape[0] - 1
    widest = 0
    for b in range(b_begin, b_end):
        c0, c1 = b << BUCKET_BITS, min((b + 1) << BUCKET_BITS, n_cells)
        widest = max(widest, cell_start[c1] - cell_start[c0])
    s_point = np.empty(widest, np.int32)
    s_count = np.empty(widest, np.uint8)
    s_line = np.empty(widest, np.int32)
    s_low = np.empty(widest, np.uint8)
    free = np.empty(BUCKET_MASK + 1, np.int64)
    for b in range(b_begin, b_end):
        c0, c1 = b << BUCKET_BITS, min((b + 1) << BUCKET_BITS, n_cells)
        e0, e1 = cell_start[c0], cell_start[c1]
        n = e1 - e0
        for i in range(n):
            s_point[i] = point[e0 + i]
            s_count[i] = count[e0 + i]
            s_line[i] = streamline[e0 + i]
            s_low[i] = low[e0 + i]
        for j in range(c1 - c0):
            free[j] = cell_start[c0 + j]
        for i in range(n):
            j = s_low[i]
            slot = free[j]
            free[j] = slot + 1
            point[slot] = s_point[i]
            count[slot] = s_count[i]
            streamline[slot] = s_line[i]
