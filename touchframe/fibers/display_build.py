"""The display order's build as compiled loops (numba), in memory that does not grow with the points.

Why compiled (``touchframe.fibers.display_subset.display_order`` is computed while a big file is
first converted, ``touchframe.data.tractogram_cache``): the numpy form took 1.4 s and ~1.5 GB of
temporaries at 10^7 streamlines per 10^6 x 10 (a float64 copy of both end points, their int64
cells, flat cells, pair codes, ``np.unique``'s sort, ``lexsort``, ranks, keys): at 10^7 the
first open's private memory went over 2 GB for the order alone. Here the end points are read
where they lie (``end_extent``, ``pair_codes``: one int64 per streamline), the dense stratum ids
come from a table over the (few thousand) cell pairs instead of a sort, and the within-stratum
order is a counting sort by stratum followed by a sort of each stratum's random keys
(``stratum_keys``), written over the random numbers: three int64/float64 arrays of the
streamline count at the peak, plus numpy's final ``argsort``.

The arithmetic is numpy's, step for step (float64 end points minus the float64 minimum, divided
by the cell, floored; ``(rank + u) / size``; stable sorts), so the order is the same permutation
the numpy form gave (tested against it).
"""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True, nogil=True)
def bounds_and_ends(points: np.ndarray, offsets: np.ndarray, s_begin: int, s_end: int,
                    lo: np.ndarray, hi: np.ndarray, first: np.ndarray, last: np.ndarray) -> None:
    """Streamlines ``s_begin``..``s_end - 1`` in one sequential pass: every point widens
    ``lo``/``hi`` (float64, per axis), and each streamline's first and last points are copied to
    ``first[s]``/``last[s]``. Why together: at 10^7 streamlines the points are 12 GB of a
    map; the bounds need one pass anyway, and the end points read on their own are two random
    touches of it per streamline (13 s, against a few for the pass)."""
    for s in range(s_begin, s_end):
        p0, p1 = offsets[s], offsets[s + 1]
        for p in range(p0, p1):
            for k in range(3):
                v = np.float64(points[p, k])
                if v < lo[k]:
                    lo[k] = v
                if v > hi[k]:
                    hi[k] = v
        for k in range(3):
            first[s, k] = points[p0, k]
            last[s, k] = points[p1 - 1, k]


@njit(cache=True, nogil=True)
def end_extent(first: np.ndarray, last: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(min, max) per axis, float64, of the end points ``first`` and ``last`` (S, 3)."""
    lo = np.full(3, np.inf)
    hi = np.full(3, -np.inf)
    for ends in (first, last):
        for s in range(ends.shape[0]):
            for k in range(3):
                v = np.float64(ends[s, k])
                lo[k] = min(lo[k], v)
                hi[k] = max(hi[k], v)
    return lo, hi


@njit(cache=True, nogil=True, inline="always")
def _cell(ends: np.ndarray, s: int, lo: np.ndarray, cell_mm: float, dims: np.ndarray) -> int:
    cx = np.int64(np.floor((np.float64(ends[s, 0]) - lo[0]) / cell_mm))
    cy = np.int64(np.floor((np.float64(ends[s, 1]) - lo[1]) / cell_mm))
    cz = np.int64(np.floor((np.float64(ends[s, 2]) - lo[2]) / cell_mm))
    return (cx * dims[1] + cy) * dims[2] + cz


@njit(cache=True, nogil=True)
def pair_codes(first: np.ndarray, last: np.ndarray, lo: np.ndarray, cell_mm: float,
               dims: np.ndarray) -> np.ndarray:
    """(S,) int64: the unordered pair of end-point cells, ``min * n_cells + max``."""
    n = first.shape[0]
    n_cells = dims[0] * dims[1] * dims[2]
    out = np.empty(n, np.int64)
    for s in range(n):
        a = _cell(first, s, lo, cell_mm, dims)
        b = _cell(last, s, lo, cell_mm, dims)
        out[s] = min(a, b) * n_cells + max(a, b)
    return out


@njit(cache=True, nogil=True)
def dense_ids(codes: np.ndarray, n_codes: int) -> None:
    """Replace ``codes`` (each < ``n_codes``) by their rank among the distinct codes, in place:
    ``np.unique(codes, return_inverse=True)[1]`` through a table instead of a sort."""
    rank = np.zeros(n_codes, np.int64)
    for c in codes:
        rank[c] = 1
    k = 0
    for c in range(n_codes):
        if rank[c]:
            rank[c] = k
            k += 1
    for i in range(codes.shape[0]):
        codes[i] = rank[codes[i]]


@njit(cache=True, nogil=True)
def stratum_keys(stratum: np.ndarray, u: np.ndarray) -> None:
    """Overwrite the random numbers ``u`` with the display keys: by stratum, then by ``u``
    within it (stable, as ``lexsort((u, stratum))``), rank ``r`` of ``n`` gets ``(r + u) / n``
    and each stratum's first ``u - 1``."""
    n = stratum.shape[0]
    k = 0
    for i in range(n):
        k = max(k, stratum[i] + 1)
    size = np.zeros(k, np.int64)
    for i in range(n):
        size[stratum[i]] += 1
    first = np.zeros(k + 1, np.int64)
    for j in range(k):
        first[j + 1] = first[j] + size[j]
    by = np.empty(n, np.int64)
    free = first[:-1].copy()
    for i in range(n):
        j = stratum[i]
        by[free[j]] = i
        free[j] += 1
    for j in range(k):
        members = by[first[j]: first[j + 1]]
        within = members[np.argsort(u[members], kind="mergesort")]
        for r in range(within.shape[0]):
            i = within[r]
            u[i] = u[i] - 1.0 if r == 0 else (r + u[i]) / size[j]
