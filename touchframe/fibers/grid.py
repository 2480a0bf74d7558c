"""A uniform grid over segment bounding boxes, stored as CSR lists of runs per cell.

Why a grid and not the thesis's octree (Blass et al. 2005): fiber segments are all about
the same size (the tracking step), so an adaptive tree buys nothing over a uniform grid,
and a grid is simple and fast: cell numbers are one floor per axis, the cells a box covers
are (nx × ny) contiguous runs of the z-ordered cell list, and the whole build is a counting
sort of runs by cell (``grid_build``: two compiled walks over the points).

Why runs: a streamline stays in a 4 mm cell for ~3 of its 1 mm steps, so listing each segment
in each cell (1.4 entries a segment) would sort and store 3x more than needed. An entry is a
*run*: the consecutive points
of one streamline in one cell, listed as the segments from the one that enters the cell (from
the previous point, in the previous cell) to the one that leaves it (or the last point's own
zero-length segment). A segment between two cells is so in both cells' runs; when its bounding
box overlaps more cells than its two end cells (a step across an edge or a corner, or longer
than a cell) it is listed once more in each of those. Entries: ~0.42 a point at 1 mm steps
in 4 mm cells.

Layout: ``cell_start`` (C + 1,) int64 into three parallel entry arrays: ``point`` (int32, P <
2^31: the run's first segment, named by its first point), ``count`` (uint8: segments in the
run, longer runs split) and ``streamline`` (int32): 9 bytes per run, ~4 bytes per point; a
cell's entries in ascending first segment. A box query's candidates (the segments of the runs
of the cells it covers, ``grid_query``) are a superset of the segments whose bounding box
overlaps it, and ``segments_hit`` first requires that overlap, so the grid never loses a hit.
The cell numbers come from the same float32 floor on both sides (points at build, box corners
rounded to float32 at query); rounding, subtraction, scaling and floor are each monotone, so
the filter is conservative without any epsilon.
"""

from __future__ import annotations

import contextlib
from collections.abc import Callable, Iterator
from dataclasses import dataclass

import numpy as np

from touchframe.fibers import parallel
from touchframe.fibers.tractogram import Tractogram
from touchframe.progress import Progress

BUILD_THREAD_POINTS = 1 << 20
"""Below this many points a build walks on the calling thread alone (a thread's start costs
more than walking them)."""
MAX_CELLS = 1 << 24


@contextlib.contextmanager
def no_hugepage_advice() -> Iterator[None]:
    """Let the build's large fresh arrays use plain pages (restored afterwards).

    numpy advises the kernel to back large arrays with transparent huge pages; where THP
    defrag is "madvise" (a common default) every first touch then waits for memory
    compaction: measured 6.5x slower to fill a fresh 224 MB array (0.65 s vs 0.10 s), which
    made up a third of the build time at 10^6 streamlines. The setting is process-global
    and private to numpy, hence the guarded, scoped switch.
    """
    try:
        from numpy._core import multiarray
    except ImportError:  # numpy < 2
        from numpy.core import multiarray  # type: ignore[no-redef]
    getter = getattr(multiarray, "_get_madvise_hugepage", None)
    setter = getattr(multiarray, "_set_madvise_hugepage", None)
    if getter is None or setter is None:
        yield
        return
    previous = getter()
    setter(False)
    try:
        yield
    finally:
        setter(previous)


def default_cell_mm(tractogram: Tractogram) -> float:
    """Four typical steps: few cells per segment, few cells per 20 mm box (measured best)."""
    n = min(tractogram.n_points, 200_000)
    if n < 2:
        return 4.0
    d = np.linalg.norm(np.diff(tractogram.points[:n].astype(np.float64), axis=0), axis=1)
    d = d[d > 0]
    step = float(np.median(d)) if d.size else 1.0
    return float(np.clip(4.0 * step, 0.5, 50.0))


Allocate = Callable[[np.ndarray, int], tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]]
"""Given the build's ``cell_start`` and its entry count: (cell_start, point int32, count uint8,
streamline int32, the scratch cell byte uint8), each of that many entries, the first a copy of
``cell_start`` where it lives elsewhere (``touchframe.data.tractogram_cache``: over the index's
file while it is written, so the build's arrays are file-backed, not private)."""


@dataclass(frozen=True, eq=False)
class SegmentGrid:
    origin: np.ndarray
    """(3,) float64: the corner of cell (0, 0, 0) = the data minimum."""
    cell_mm: float
    dims: tuple[int, int, int]
    cell_start: np.ndarray
    """(nx·ny·nz + 1,) int64: entries of cell k are [cell_start[k], cell_start[k + 1])."""
    point: np.ndarray
    """(E,) int32: the first segment of each run (a segment is named by its first point)."""
    count: np.ndarray
    """(E,) uint8: segments in each run (``point``, ``point + 1``, …; longer runs are split)."""
    streamline: np.ndarray
    """(E,) int32: the streamline of each run."""

    @property
    def nbytes(self) -> int:
        return int(self.cell_start.nbytes + self.point.nbytes + self.count.nbytes + self.streamline.nbytes)

    @property
    def n_segments_listed(self) -> int:
        """Segments over all entries (a segment crossing into a cell is in both cells' runs)."""
        return int(self.count.sum())

    @property
    def n_entries(self) -> int:
        return len(self.point)

    # cells ---------------------------------------------------------------------------------

    def cells_of(self, xyz: np.ndarray) -> np.ndarray:
        """Cell numbers per axis of points (K, 3) (unclipped), in float32 arithmetic.

        The build's walk (``grid_build.walk``) does the same float32 operations on the points;
        here they apply to box corners rounded to float32: rounding, the subtraction and the
        scaling are each monotone, so a point inside a box never gets a cell outside the box's
        cells (the grid stays conservative)."""
        xyz = np.asarray(xyz)
        a = np.empty(xyz.shape, np.float32)  # worked on in place
        with np.errstate(over="ignore"):  # inf beyond float32's range: clipped below
            np.subtract(xyz, self.origin.astype(np.float32), out=a, dtype=np.float32)
        a *= np.float32(1.0 / self.cell_mm)
        np.floor(a, out=a)
        # beyond the grid on either side is all the same to the callers (they clamp), and a
        # corner 10^38 mm away (an inf in float32) must not wrap around in the integer cast
        np.clip(a, -1.0, float(MAX_CELLS), out=a)
        return a.astype(np.int64)

    def covered_runs(self, lo: tuple[float, ...], hi: tuple[float, ...]) -> tuple[np.ndarray, np.ndarray]:
        """Entry ranges [starts, stops) of the cells a box overlaps (one run per (x, y) column).

        Corners beyond the grid's top are clamped into its last cells, as the build clamps the
        points there, never declared outside: float32 rounding may put the top point's own
        cell one past the last (or at inf, for a span beyond float32's range), and a box
        touching that point must still find it. Below the origin, a corner's cell is < 0 only
        when the corner is below every point (rounding to float32 is monotone and the origin
        is a float32 value)."""
        dims = np.array(self.dims)
        clo = self.cells_of(np.array([lo]))[0]
        chi = self.cells_of(np.array([hi]))[0]
        if (chi < 0).any():
            empty = np.zeros(0, dtype=np.int64)
            return empty, empty
        clo = np.minimum(np.maximum(clo, 0), dims - 1)
        chi = np.minimum(chi, dims - 1)
        ny, nz = self.dims[1], self.dims[2]
        ix = np.arange(clo[0], chi[0] + 1)
        iy = np.arange(clo[1], chi[1] + 1)
        base = ((ix[:, None] * ny + iy[None, :]) * nz).reshape(-1)
        starts = self.cell_start[base + clo[2]]
        stops = self.cell_start[base + chi[2] + 1]
        keep = stops > starts
        return starts[keep], stops[keep]

    # build ---------------------------------------------------------------------------------

    @classmethod
    def build(cls, tractogram: Tractogram, cell_mm: float | None = None,
              progress: Progress | None = None, allocate: Allocate | None = None) -> SegmentGrid:
        """Grid over every segment of ``tractogram``; ``cell_mm`` None = ``default_cell_mm``.
        ``progress`` hears the fraction done after each of the build's three walks (count,
        place, order): a build of 10^8 points takes seconds, a command shows it. ``allocate``
        gives the entry arrays (``Allocate``; default: fresh private ones)."""
        with no_hugepage_advice():
            return cls._build(tractogram, cell_mm, progress or (lambda fraction: None), allocate)

    @classmethod
    def _build(cls, tractogram: Tractogram, cell_mm: float | None, progress: Progress,
               allocate: Allocate | None = None) -> SegmentGrid:
        if cell_mm is None:
            cell_mm = default_cell_mm(tractogram)
        if not (np.isfinite(cell_mm) and cell_mm > 0):
            raise ValueError(f"cell size must be a positive number of mm, got {cell_mm}")
        pts, offsets = tractogram.points, tractogram.offsets
        n_points = tractogram.n_points
        empty = np.zeros(0, np.int32)
        if n_points == 0:
            return cls(np.zeros(3), float(cell_mm), (1, 1, 1), np.zeros(2, np.int64), empty,
                       np.zeros(0, np.uint8), empty)
        if n_points >= 2**31:
            raise ValueError(f"tractogram too large to index ({n_points} points; the grid counts in int32)")
        # numba (and its LLVM) is imported on the first build, not with the package: most
        # commands never build an index
        from touchframe.fibers.grid_build import BUCKET_BITS, extent, sort_buckets, walk

        stored = tractogram.sidecar.bounds if tractogram.sidecar is not None else None
        if stored is not None:  # what ``extent`` gives, saved by the conversion: no pass over the points
            origin, top = (np.array(side, np.float64) for side in zip(*stored, strict=True))
        else:
            origin, top = extent(pts)
        # grow the cells until the grid is of sane size; counted in float64 first, so a span
        # of 10^38 mm (garbage, but finite) cannot overflow the integer cast
        while np.prod(np.floor((top - origin) / cell_mm) + 1.0) > MAX_CELLS:
            cell_mm *= 1.5
        dims_arr = np.floor((top - origin) / cell_mm).astype(np.int64) + 1
        dims = (int(dims_arr[0]), int(dims_arr[1]), int(dims_arr[2]))
        n_cells = dims[0] * dims[1] * dims[2]

        # two compiled walks (grid_build): count the entries of each cell; write each entry at
        # the next slot of its bucket of 256 cells (a few hundred write fronts stay in cache,
        # where one front per cell, ~10^5 of them, missed it on every store: 2x slower); then
        # order each bucket by cell. The walks release the GIL, so the streamlines are split
        # into one contiguous range per thread, each with its own counts and slots (a cell's
        # entries stay in streamline order: range 0's first); the explorer's window keeps
        # drawing while this runs on its background thread.
        ranges = parallel.even_slices(offsets[1:], parallel.threads(n_points, BUILD_THREAD_POINTS))
        origin32 = origin.astype(np.float32)
        inv_cell = np.float32(1.0 / cell_mm)
        dims_i = np.array(dims, np.int64)
        n_buckets = -(-n_cells // (1 << BUCKET_BITS))
        per_thread = np.zeros((len(ranges), n_buckets << BUCKET_BITS), np.int64)
        no_i32, no_u8, no_i64 = empty, np.zeros(0, np.uint8), np.zeros(0, np.int64)

        def count_range(t: int) -> None:
            walk(pts, offsets, ranges[t][0], ranges[t][1], origin32, inv_cell, dims_i, False,
                 per_thread[t], no_i64, no_i32, no_u8, no_i32, no_u8)

        parallel.run(count_range, len(ranges), "grid-build")
        progress(1 / 3)
        cell_start = np.zeros(n_cells + 1, np.int64)
        np.cumsum(per_thread.sum(axis=0)[:n_cells], out=cell_start[1:])
        # thread t's first slot in a bucket: the bucket's start + the entries of the ranges
        # before it
        in_bucket = per_thread.reshape(len(ranges), n_buckets, -1).sum(axis=2)
        bucket_free = (cell_start[np.arange(n_buckets) << BUCKET_BITS]
                       + np.cumsum(in_bucket, axis=0) - in_bucket)
        n_entries = int(cell_start[-1])
        if allocate is None:
            point, count = np.empty(n_entries, np.int32), np.empty(n_entries, np.uint8)
            streamline, low = np.empty(n_entries, np.int32), np.empty(n_entries, np.uint8)
        else:
            cell_start, point, count, streamline, low = allocate(cell_start, n_entries)

        def place_range(t: int) -> None:
            walk(pts, offsets, ranges[t][0], ranges[t][1], origin32, inv_cell, dims_i, True,
                 no_i64, bucket_free[t], point, count, streamline, low)

        parallel.run(place_range, len(ranges), "grid-build")
        progress(2 / 3)
        # buckets split between the threads by entries
        bucket_end = cell_start[np.minimum((np.arange(n_buckets) + 1) << BUCKET_BITS, n_cells)]
        buckets = parallel.even_slices(bucket_end, len(ranges))

        def sort_range(t: int) -> None:
            sort_buckets(cell_start, buckets[t][0], buckets[t][1], point, count, streamline, low)

        parallel.run(sort_range, len(buckets), "grid-build")
        progress(1.0)
        return cls(origin, float(cell_mm), dims, cell_start, point, count, streamline)
