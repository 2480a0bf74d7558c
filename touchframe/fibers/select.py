"""Which streamlines pass through every include region and through no exclude region.

Regions are boxes or spheres (``touchframe.fibers.regions``); "box" below stands for either.

``select_bruteforce`` tests every segment with numpy, in chunks: the reference the index
(``touchframe.fibers.index``) must agree with exactly, and the benchmark's baseline.

Segments: streamline i with n ≥ 2 points has the n − 1 segments between consecutive points;
a single-point streamline is one degenerate segment (the point itself), so "a point inside
a box passes through it". In the flat point array that is: segment j runs from point j to
point j + 1, except at the last point of a streamline, where it runs from point j to itself
(a redundant vertex test for long streamlines, the whole test for a single point).

``vertex_only=True`` asks only whether some vertex is inside the box: cheaper, and it
misses streamlines that cross a box corner or a thin box between two vertices
(``touchframe bench select`` measures how many at 1 mm and 5 mm steps).
"""

from __future__ import annotations

from collections.abc import Iterable

import numpy as np

from touchframe.fibers.regions import Region, RegionKey, region_keys, segments_hit_region
from touchframe.fibers.tractogram import Tractogram

CHUNK_POINTS = 1 << 18
"""Points per brute-force chunk: the float64 scratch stays small and in cache (a fair baseline:
2x faster than 2M-point chunks, measured)."""


def segment_ends(tractogram: Tractogram, start: int, stop: int) -> np.ndarray:
    """Index of the end point of segments ``start..stop-1`` (j + 1, or j at a streamline's end)."""
    j = np.arange(start + 1, stop + 1, dtype=np.int64)
    offsets = tractogram.offsets  # streamline ends in [start, stop) are offsets[k] - 1 there
    ends_here = offsets[np.searchsorted(offsets, start + 1): np.searchsorted(offsets, stop, side="right")] - 1
    j[ends_here - start] = ends_here
    return j


def box_mask_bruteforce(tractogram: Tractogram, bounds: RegionKey, vertex_only: bool = False
                        ) -> np.ndarray:
    """(S,) bool: which streamlines pass through one region (``regions.region_key``), testing
    every segment."""
    mask = np.zeros(tractogram.n_streamlines, dtype=bool)
    pts, offsets = tractogram.points, tractogram.offsets
    for start in range(0, tractogram.n_points, CHUNK_POINTS):
        stop = min(start + CHUNK_POINTS, tractogram.n_points)
        a = pts[start:stop].astype(np.float64)
        if vertex_only:  # every point is some segment's first vertex
            hit = segments_hit_region(bounds, a, a, vertex_only=True)
        else:
            b = pts[segment_ends(tractogram, start, stop)].astype(np.float64)
            hit = segments_hit_region(bounds, a, b)
        idx = np.flatnonzero(hit) + start
        mask[np.searchsorted(offsets, idx, side="right") - 1] = True
    return mask


def combine(n_streamlines: int, include_masks: Iterable[np.ndarray],
            exclude_masks: Iterable[np.ndarray]) -> np.ndarray:
    """Through every include box (none: all streamlines) and through no exclude box."""
    mask = np.ones(n_streamlines, dtype=bool)
    for m in include_masks:
        mask &= m
    for m in exclude_masks:
        mask &= ~m
    return mask


def select_bruteforce(tractogram: Tractogram, include: Iterable[Region],
                      exclude: Iterable[Region] = (), vertex_only: bool = False
                      ) -> np.ndarray:
    """(S,) bool mask of the selected streamlines, by testing all segments against all regions
    (boxes or spheres, mixed as wanted)."""
    inc, exc = region_keys(include), region_keys(exclude)
    n = tractogram.n_streamlines
    return combine(n, (box_mask_bruteforce(tractogram, b, vertex_only) for b in inc),
                   (box_mask_bruteforce(tractogram, b, vertex_only) for b in exc))
