"""A uniform grid over segment bounding boxes, stored as CSR cell lists.

Why a grid and not the thesis's octree (Blass et al. 2005): fiber segments are all about
the same size (the tracking step), so an adaptive tree buys nothing over a uniform grid,
and a grid is what numpy does fast: cell numbers are one floor per axis, the cells a box
covers are (nx × ny) contiguous runs of the z-ordered cell list, and the whole build is
one sort of 64-bit keys (cell << shift | segment).

Layout: ``cell_start`` (C + 1,) int64 into two parallel entry arrays, ``point`` (the
segment's first point, int32 while P < 2^31) and ``streamline`` (int32): 8 bytes per
entry. A segment is listed in every cell its bounding box overlaps (1.4 cells on average
for 1 mm steps in 4 mm cells), so a box query's candidates are a superset of the segments
whose bounding box overlaps it — and ``segments_hit`` first requires that overlap, so the
grid never loses a hit. The cell numbers come from the same float64 floor on both sides
(points at build, box corners at query); floor is monotone, so the filter is conservative
without any epsilon.
"""

from __future__ import annotations

import contextlib
from collections.abc import Iterator
from dataclasses import dataclass

import numpy as np

from touchframe.fibers.tractogram import Tractogram

BUILD_CHUNK = 1 << 18
"""Points per build chunk: small enough that the scratch stays in cache and in the heap (2x
faster than 4M-point chunks, measured). Two threads were measured slower on 2 cores."""
BATCH_ENTRIES = 1 << 21
"""Candidates per query batch: a box covering everything is processed in bounded memory."""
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


@dataclass(frozen=True, eq=False)
class SegmentGrid:
    origin: np.ndarray
    """(3,) float64: the corner of cell (0, 0, 0) = the data minimum."""
    cell_mm: float
    dims: tuple[int, int, int]
    cell_start: np.ndarray
    """(nx·ny·nz + 1,) int64: entries of cell k are [cell_start[k], cell_start[k + 1])."""
    point: np.ndarray
    """(E,) first point of each listed segment (int32, or int64 for ≥ 2^31 points)."""
    streamline: np.ndarray
    """(E,) int32: the streamline of each listed segment."""

    @property
    def nbytes(self) -> int:
        return int(self.cell_start.nbytes + self.point.nbytes + self.streamline.nbytes)

    @property
    def n_entries(self) -> int:
        return len(self.point)

    # cells ---------------------------------------------------------------------------------

    def cells_of(self, xyz: np.ndarray) -> np.ndarray:
        """Cell numbers per axis of float64 points (K, 3) (unclipped)."""
        return np.floor((xyz - self.origin) / self.cell_mm).astype(np.int64)

    def covered_runs(self, lo: tuple[float, ...], hi: tuple[float, ...]) -> tuple[np.ndarray, np.ndarray]:
        """Entry ranges [starts, stops) of the cells a box overlaps (one run per (x, y) column)."""
        dims = np.array(self.dims)
        clo = self.cells_of(np.array([lo]))[0]
        chi = self.cells_of(np.array([hi]))[0]
        if (clo > dims - 1).any() or (chi < 0).any():
            empty = np.zeros(0, dtype=np.int64)
            return empty, empty
        clo = np.maximum(clo, 0)
        chi = np.minimum(chi, dims - 1)
        ny, nz = self.dims[1], self.dims[2]
        ix = np.arange(clo[0], chi[0] + 1)
        iy = np.arange(clo[1], chi[1] + 1)
        base = ((ix[:, None] * ny + iy[None, :]) * nz).reshape(-1)
        starts = self.cell_start[base + clo[2]]
        stops = self.cell_start[base + chi[2] + 1]
        keep = stops > starts
        return starts[keep], stops[keep]

    def candidate_batches(self, lo: tuple[float, ...], hi: tuple[float, ...]
                          ) -> Iterator[tuple[np.ndarray, np.ndarray]]:
        """(point, streamline) arrays of the candidate segments, at most ~BATCH_ENTRIES each."""
        starts, stops = self.covered_runs(lo, hi)
        i, n = 0, len(starts)
        while i < n:
            j, total = i, 0
            while j < n and (total == 0 or total + stops[j] - starts[j] <= BATCH_ENTRIES):
                total += stops[j] - starts[j]
                j += 1
            if j == i + 1:
                s, e = int(starts[i]), int(stops[i])
                yield self.point[s:e], self.streamline[s:e]
            else:
                runs = list(zip(starts[i:j].tolist(), stops[i:j].tolist(), strict=True))
                yield (np.concatenate([self.point[s:e] for s, e in runs]),
                       np.concatenate([self.streamline[s:e] for s, e in runs]))
            i = j

    # build ---------------------------------------------------------------------------------

    def _chunk_keys(self, pts: np.ndarray, is_last: np.ndarray, start: int, stop: int,
                    shift: int) -> np.ndarray:
        """Keys (cell << shift | point) of the segments starting at points start..stop-1."""
        ny, nz = self.dims[1], self.dims[2]
        n_points = len(pts)
        cells = self.cells_of(pts[start: min(stop + 1, n_points)].astype(np.float64)).astype(np.int32)
        ca = cells[: stop - start]
        cb = (cells[1: stop - start + 1].copy() if stop < n_points  # a copy: cb is edited below
              else np.concatenate((cells[1:], cells[-1:])))
        last = np.flatnonzero(is_last[start:stop])
        cb[last] = ca[last]
        lo = np.minimum(ca, cb)
        span = np.abs(ca - cb) + 1
        count = span[:, 0] * span[:, 1] * span[:, 2]
        cell = ((lo[:, 0] * ny + lo[:, 1]) * nz + lo[:, 2]).astype(np.int64)
        j = np.arange(start, stop, dtype=np.int64)
        multi = np.flatnonzero(count > 1)
        if not multi.size:
            return (cell << shift) | j
        # list a segment in every cell its bounding box overlaps
        cnt = count[multi]
        rep = np.repeat(multi, cnt)
        k = np.arange(len(rep)) - np.repeat(np.cumsum(cnt) - cnt, cnt)
        sx, sy = np.repeat(span[multi, 0], cnt), np.repeat(span[multi, 1], cnt)
        extra = cell[rep] + ((k % sx) * ny + (k // sx) % sy) * nz + k // (sx * sy)
        single = count == 1
        return np.concatenate(((cell[single] << shift) | j[single], (extra << shift) | j[rep]))

    @classmethod
    def build(cls, tractogram: Tractogram, cell_mm: float | None = None) -> SegmentGrid:
        """Grid over every segment of ``tractogram``; ``cell_mm`` None = ``default_cell_mm``."""
        with no_hugepage_advice():
            return cls._build(tractogram, cell_mm)

    @classmethod
    def _build(cls, tractogram: Tractogram, cell_mm: float | None) -> SegmentGrid:
        if cell_mm is None:
            cell_mm = default_cell_mm(tractogram)
        if not (np.isfinite(cell_mm) and cell_mm > 0):
            raise ValueError(f"cell size must be a positive number of mm, got {cell_mm}")
        pts, offsets = tractogram.points, tractogram.offsets
        n_points, n_lines = tractogram.n_points, tractogram.n_streamlines
        if n_points == 0:
            return cls(np.zeros(3), float(cell_mm), (1, 1, 1), np.zeros(2, np.int64),
                       np.zeros(0, np.int32), np.zeros(0, np.int32))
        # per column: numpy's axis-0 reduction of an (P, 3) array is ~4x slower
        origin = np.array([pts[:, k].min() for k in range(3)], dtype=np.float64)
        top = np.array([pts[:, k].max() for k in range(3)], dtype=np.float64)
        while True:  # grow the cells until the grid is of sane size
            dims_arr = np.floor((top - origin) / cell_mm).astype(np.int64) + 1
            if int(np.prod(dims_arr)) <= MAX_CELLS:
                break
            cell_mm *= 1.5
        dims = (int(dims_arr[0]), int(dims_arr[1]), int(dims_arr[2]))
        n_cells = dims[0] * dims[1] * dims[2]
        # keys are cell << shift | point; with shift = 32 the point is the low int32 half
        shift = 32 if n_points < 2**31 else int(n_points).bit_length()
        if n_cells.bit_length() + shift > 63:
            raise ValueError(f"tractogram too large to index ({n_points} points, {n_cells} cells)")
        grid = cls(origin, float(cell_mm), dims, np.zeros(n_cells + 1, np.int64),
                   np.zeros(0, np.int32), np.zeros(0, np.int32))

        # every point starts a segment: to the next point, or (the last point of a streamline)
        # to itself: redundant for long streamlines (+1 % entries), the whole test for a
        # single point, and it keeps the build to slices instead of gathers
        is_last = np.zeros(n_points, dtype=bool)
        is_last[offsets[1:] - 1] = True

        # chunks are written into one buffer (pages are touched only as they fill), not
        # concatenated at the end: that would touch every key twice
        key = np.empty(2 * n_points + 16, dtype=np.int64)
        n = 0
        for start in range(0, n_points, BUILD_CHUNK):
            part = grid._chunk_keys(pts, is_last, start, min(start + BUILD_CHUNK, n_points), shift)
            if n + len(part) > len(key):
                key = np.concatenate((key[:n], np.empty(max(len(key), len(part)), np.int64)))
            key[n: n + len(part)] = part
            n += len(part)
        key = key[:n]
        key.sort()
        cell_start = np.searchsorted(key, np.arange(n_cells + 1, dtype=np.int64) << shift)
        if shift == 32 and np.little_endian:
            point = np.ascontiguousarray(key.view(np.int32)[0::2])
        else:
            point = key & ((1 << shift) - 1)
        del key
        sid_of_point = np.repeat(np.arange(n_lines, dtype=np.int32), np.diff(offsets))
        streamline = sid_of_point[point]
        return cls(origin, float(cell_mm), dims, cell_start.astype(np.int64), point, streamline)
