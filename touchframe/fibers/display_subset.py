"""Which streamlines a frame draws from a big tractogram: a prefix of one fixed order.

Why: a million streamlines drawn as ink lines cover every pixel (the whole-brain picture is a
black ellipse), cost 10^8 vertices per frame and over a GB of GPU buffers. A picture needs only
as many lines as it can show, so a frame draws a *display subset* sized to the image
(``budget_segments``: segments per image pixel, with a floor that keeps every tractogram up
to ``MIN_BUDGET_SEGMENTS`` whole: the sample and the tests draw every streamline), and the
selection is drawn exactly, whatever its size.

How the subset is picked (``display_order``): streamlines are grouped into *strata* by the
pair of coarse cells (``STRATUM_MM``) their two end points lie in, unordered -- a bundle is
the set of streamlines between two regions, so strata follow bundles without knowing them.
The order puts first one streamline of every stratum (in a seeded random order), then the
rest by systematic sampling within each stratum (rank ``r`` of ``n`` gets the key
``(r + u) / n``): any prefix holds about the same fraction of every stratum (the density of
each bundle is kept relative to the others) and, once the budget passes the number of
strata, a line of every stratum (no bundle vanishes, however thin). Deterministic (seeded),
and a prefix of a bigger budget contains the smaller one's, so the subset drawn while the
view moves (``MOVING_FRACTION`` of the budget) is part of the one drawn at rest, and a
bigger window only appends. ``coverage`` measures what a subset loses: the share of the
occupied voxels (of the whole tractogram) that the subset's points still touch.
"""

from __future__ import annotations

import math
import sys

import numpy as np

from touchframe.fibers.tractogram import Tractogram

STRATUM_MM = 24.0
"""End-point cell size: ~8 x 9 x 8 cells in a brain, a few thousand occupied cell pairs."""
MIN_BUDGET_SEGMENTS = 100_000
"""Tractograms up to this many segments are drawn whole (the sample has ~15 000)."""
DEFAULT_DENSITY = 0.5
"""Segments per image pixel: 317 000 at 880x720 (~3 000 streamlines of 100 points)."""
MOVING_FRACTION = 0.125
"""Share of the budget drawn while the view moves (a prefix of the subset at rest): at 10^6
streamlines the moving frame was 1.48-1.9x the sample's at 0.25 (goal 1.5x)."""


def segments(tractogram: Tractogram) -> np.ndarray:
    """(S,) int64: segments per streamline (a single point counts as one: it is drawn)."""
    return np.maximum(tractogram.lengths - 1, 1)


def budget_segments(width: int, height: int, density: float | None = DEFAULT_DENSITY) -> int:
    """Segments a ``width`` x ``height`` image draws: ``density`` per pixel, at least the floor
    (None or inf: no limit)."""
    if density is None or not math.isfinite(density):
        return sys.maxsize
    return max(MIN_BUDGET_SEGMENTS, int(density * width * height))


def drawn_whole(tractogram: Tractogram) -> bool:
    """Small enough to be drawn whole at any image size (no subset, no order needed)."""
    return int(segments(tractogram).sum()) <= MIN_BUDGET_SEGMENTS


DENSE_TABLE_MAX = 1 << 26
"""Cell pairs up to this many get their dense ids from a table (a brain has ~3 x 10^5); a wider
span (garbage coordinates) falls back to ``np.unique``'s sort."""


Ends = tuple[np.ndarray, np.ndarray]
"""(first, last): each streamline's first and last point, (S, 3) float32 each."""


def end_points(tractogram: Tractogram) -> Ends:
    """Each streamline's first and last point (``Ends``)."""
    o = tractogram.offsets
    return tractogram.points[o[:-1]], tractogram.points[o[1:] - 1]


def bounds_and_ends(tractogram: Tractogram) -> tuple[tuple[tuple[float, float], ...] | None, Ends]:
    """The bounds (as ``Tractogram.bounds``) and the ``Ends`` in one compiled pass over the
    points, split over the cores (``display_build.bounds_and_ends``: why together)."""
    from touchframe.fibers import parallel
    from touchframe.fibers.display_build import bounds_and_ends as walk

    n = tractogram.n_streamlines
    first, last = np.empty((n, 3), np.float32), np.empty((n, 3), np.float32)
    if not tractogram.n_points:
        return None, (first, last)
    offsets = np.ascontiguousarray(tractogram.offsets, np.int64)
    ranges = parallel.even_slices(offsets[1:], parallel.threads(tractogram.n_points, 1 << 20))
    lo = np.full((len(ranges), 3), np.inf)
    hi = np.full((len(ranges), 3), -np.inf)

    def job(t: int) -> None:
        walk(tractogram.points, offsets, ranges[t][0], ranges[t][1], lo[t], hi[t], first, last)

    parallel.run(job, len(ranges), "display-ends")
    bounds = tuple((float(a), float(b)) for a, b in zip(lo.min(axis=0), hi.max(axis=0), strict=True))
    return bounds, (first, last)


def strata(tractogram: Tractogram, cell_mm: float = STRATUM_MM, ends: Ends | None = None) -> np.ndarray:
    """(S,) int64 stratum id: the unordered pair of end-point cells (dense ids 0..K-1, in the
    order of the pair codes). Compiled (``touchframe.fibers.display_build``): no temporaries
    but the end points and one id per streamline. ``ends``: ``end_points`` when the caller has
    them already (``bounds_and_ends``)."""
    if tractogram.n_streamlines == 0:
        return np.zeros(0, np.int64)
    from touchframe.fibers.display_build import dense_ids, end_extent, pair_codes

    first, last = end_points(tractogram) if ends is None else ends
    lo, hi = end_extent(first, last)
    dims = np.floor((hi - lo) / cell_mm).astype(np.int64) + 1  # floor is monotone: the max cell
    codes = pair_codes(first, last, lo, float(cell_mm), dims)
    n_cells = int(np.prod(dims.astype(np.float64)))
    if float(n_cells) ** 2 <= DENSE_TABLE_MAX:
        dense_ids(codes, n_cells * n_cells)
        return codes
    return np.unique(codes, return_inverse=True)[1].astype(np.int64)


def display_order(tractogram: Tractogram, seed: int = 0, cell_mm: float = STRATUM_MM) -> np.ndarray:
    """(S,) int64 permutation of the streamlines, most important first (see the module)."""
    if tractogram.n_streamlines == 0:
        return np.zeros(0, np.int64)
    return order_of_strata(strata(tractogram, cell_mm), seed)


def order_of_strata(stratum: np.ndarray, seed: int = 0) -> np.ndarray:
    """``display_order`` from the ``strata`` ids (overwritten): for a caller that drops the end
    points before the sort (the conversion, ``tractogram_cache``: 240 MB at 10^7)."""
    from touchframe.fibers.display_build import stratum_keys

    key = np.random.default_rng(seed).random(len(stratum))
    stratum_keys(stratum, key)  # the random numbers become the keys, in place
    del stratum
    return np.argsort(key, kind="stable").astype(np.int64, copy=False)


def prefix_for(order_segments_cumsum: np.ndarray, budget: int) -> int:
    """Streamlines of the order that fit ``budget`` segments (at least one when any)."""
    k = int(np.searchsorted(order_segments_cumsum, budget, side="right"))
    return max(k, 1) if len(order_segments_cumsum) else 0


def coverage(full: Tractogram, subset: Tractogram, voxel_mm: float = 2.0) -> float:
    """Share of the ``voxel_mm`` voxels holding a point of ``full`` that ``subset`` reaches too."""
    if full.n_points == 0:
        return 1.0
    lo = np.array([full.points[:, k].min() for k in range(3)], dtype=np.float64)

    def voxels(points: np.ndarray) -> np.ndarray:
        cells = np.floor((points.astype(np.float64) - lo) / voxel_mm).astype(np.int64)
        return np.unique((cells[:, 0] << 40) | (cells[:, 1] << 20) | cells[:, 2])

    every = voxels(full.points)
    return float(np.isin(voxels(subset.points), every).sum() / len(every)) if len(every) else 1.0


def display_cumsum(tractogram: Tractogram, order: np.ndarray) -> np.ndarray:
    """(len(order),) int64: segments of the first k streamlines of ``order``, for each k."""
    return np.cumsum(segments(tractogram)[order]) if len(order) else np.zeros(0, np.int64)


class DisplaySubset:
    """A tractogram's display order with its running segment counts, for prefix lookups
    (the default order is read from the tractogram's stored entry where it has one)."""

    def __init__(self, tractogram: Tractogram, seed: int = 0) -> None:
        self.tractogram = tractogram
        stored = tractogram.sidecar.display() if tractogram.sidecar is not None and seed == 0 else None
        if stored is not None:
            self.order, self.cumsum = stored
        else:
            self.order = display_order(tractogram, seed)
            self.cumsum = display_cumsum(tractogram, self.order)

    def count(self, budget: int) -> int:
        """Streamlines drawn for ``budget`` segments (all of them when the budget covers all)."""
        return prefix_for(self.cumsum, budget)

    def subset(self, count: int) -> Tractogram:
        """The first ``count`` streamlines of the order, as a tractogram (in that order)."""
        return self.tractogram.subset(self.order[:count])
