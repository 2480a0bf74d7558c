"""A uniform grid over segment bounding boxes, stored as CSR lists of runs per cell.

Why a grid and not the thesis's octree (Blass et al. 2005): fiber segments are all about
the same size (the tracking step), so an adaptive tree buys nothing over a uniform grid,
and a grid is what numpy does fast: cell numbers are one floor per axis, the cells a box
covers are (nx × ny) contiguous runs of the z-ordered cell list, and the whole build is
a counting sort of 64-bit keys by cell.

Why runs (issue 14): a streamline stays in a 4 mm cell for ~3 of its 1 mm steps, so listing
each segment in each cell (1.4 entries a segment, the first design) sorted and stored 3x more
than needed: 22 s and 1.1 GB at 10^8 points. An entry is now a *run*: the consecutive points
of one streamline in one cell, listed as the segments from the one that enters the cell (from
the previous point, in the previous cell) to the one that leaves it (or the last point's own
zero-length segment). A segment between two cells is so in both cells' runs; when its bounding
box overlaps more cells than its two end cells (a step across an edge or a corner, or longer
than a cell: ``_crossing_extras``) it is listed once more in each of those. Entries: ~0.42 a
point at 1 mm steps in 4 mm cells.

Layout: ``cell_start`` (C + 1,) int64 into three parallel entry arrays: ``point`` (int32, P <
2^31: the run's first segment, named by its first point), ``count`` (uint8: segments in the
run, longer runs split) and ``streamline`` (int32): 9 bytes per run, ~4 bytes per point. The
build makes one int64 key per run, ``cell << 39 | point << 8 | count``, sorted within each chunk
of streamlines and counted per cell; the cells' counts place every chunk's entries (point and
count decoded from the key, the streamline from the chunk's own per-point table). A box query's
candidates (the runs of the cells it covers, expanded to segments) are a superset of the
segments whose bounding box overlaps it, and ``segments_hit`` first requires that overlap, so
the grid never loses a hit. The cell numbers come from the same float32 floor on both sides
(points at build, box corners rounded to float32 at query); rounding, subtraction, scaling and
floor are each monotone, so the filter is conservative without any epsilon.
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
MAX_RUN = 255
"""Segments per entry at most (the count is 8 bits of the sort key)."""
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


def _expand(first: np.ndarray, sid: np.ndarray, count: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Runs (first segment, streamline, count) -> one (segment, streamline) per segment."""
    total = int(count.sum())
    if total == len(count):  # every run one segment long (or none)
        return first, sid
    step = np.ones(total, dtype=np.int32)
    heads = np.cumsum(count)[:-1]
    step[0] = first[0]
    if len(heads):
        step[heads] = first[1:] - (first[:-1] + count[:-1] - 1)
    return np.cumsum(step, dtype=np.int32), np.repeat(sid, count)


def _cell_groups(key: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(cells, first index, length) of the groups of one cell in sorted build keys."""
    cell = key >> 39
    group = np.flatnonzero(np.concatenate(([True], cell[1:] != cell[:-1])))
    return cell[group], group, np.diff(np.append(group, len(key)))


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

    def cells_of(self, xyz: np.ndarray, dtype: type = np.int64) -> np.ndarray:
        """Cell numbers per axis of points (K, 3) (unclipped), in float32 arithmetic.

        The same function for the points (float32 already) and the box corners (rounded to
        float32): rounding, the subtraction and the scaling are each monotone, so a point inside
        a box never gets a cell outside the box's cells (the grid stays conservative), and the
        float32 pass over 10^8 points costs half of the float64 one."""
        xyz = np.asarray(xyz)
        a = np.empty(xyz.shape, np.float32)  # worked on in place
        np.subtract(xyz, self.origin.astype(np.float32), out=a, dtype=np.float32)
        a *= np.float32(1.0 / self.cell_mm)
        np.floor(a, out=a)
        return a.astype(dtype)  # int32 for the build's points (inside the grid: < 2^24 cells)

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
        """(segment, streamline) arrays of the candidate segments (the runs of the covered cells
        expanded), from at most ~BATCH_ENTRIES runs each."""
        starts, stops = self.covered_runs(lo, hi)
        i, n = 0, len(starts)
        while i < n:
            j, total = i, 0
            while j < n and (total == 0 or total + stops[j] - starts[j] <= BATCH_ENTRIES):
                total += stops[j] - starts[j]
                j += 1
            if j == i + 1:
                s, e = int(starts[i]), int(stops[i])
                first, sid, count = self.point[s:e], self.streamline[s:e], self.count[s:e]
            else:
                runs = list(zip(starts[i:j].tolist(), stops[i:j].tolist(), strict=True))
                first = np.concatenate([self.point[s:e] for s, e in runs])
                sid = np.concatenate([self.streamline[s:e] for s, e in runs])
                count = np.concatenate([self.count[s:e] for s, e in runs])
            yield _expand(first, sid, count.astype(np.int32))
            i = j

    # build ---------------------------------------------------------------------------------

    def _point_cells(self, pts: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(P,) int32 flat cell of every point (x-major: (ix * ny + iy) * nz + iz) and the
        (P, 3) cell numbers per axis (float32, whole numbers), in chunks.

        The flat number is formed in float32: whole numbers below 2^24 (``MAX_CELLS``) and
        their sums and products below it are exact there, so it is ``cells_of``'s integers'
        and one cast of (P,) replaces a cast of (P, 3)."""
        ny, nz = np.float32(self.dims[1]), np.float32(self.dims[2])
        out = np.empty(len(pts), dtype=np.int32)
        ijk = np.empty((len(pts), 3), dtype=np.float32)
        for start in range(0, len(pts), BUILD_CHUNK):
            c = ijk[start: start + BUILD_CHUNK]
            np.subtract(pts[start: start + BUILD_CHUNK], self.origin.astype(np.float32), out=c,
                        dtype=np.float32)
            c *= np.float32(1.0 / self.cell_mm)
            np.floor(c, out=c)
            flat = c[:, 0] * ny
            flat += c[:, 1]
            flat *= nz
            flat += c[:, 2]
            out[start: start + len(c)] = flat
        return out, ijk

    def _crossing_extras(self, before: np.ndarray, after: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(cells, which crossing) of the cells a segment's bounding box overlaps besides its two
        end cells, for crossings (flat cells ``before`` -> ``after``) whose box has more than
        those two: a step across an edge or a corner of the grid, or longer than a cell
        (``_chunk_runs`` picks them: the per-axis steps add up to 2 or more)."""
        ny, nz = self.dims[1], self.dims[2]
        if not len(before):
            return np.zeros(0, np.int64), np.zeros(0, np.int64)
        b, a = before.astype(np.int64), after.astype(np.int64)
        ijk_b = np.stack([b // (ny * nz), (b // nz) % ny, b % nz], axis=1)
        ijk_a = np.stack([a // (ny * nz), (a // nz) % ny, a % nz], axis=1)
        lo = np.minimum(ijk_a, ijk_b)
        span = np.abs(ijk_a - ijk_b) + 1
        cnt = span[:, 0] * span[:, 1] * span[:, 2]
        rep = np.repeat(np.arange(len(b)), cnt)
        k = np.arange(len(rep)) - np.repeat(np.cumsum(cnt) - cnt, cnt)
        sx, sy = span[rep, 0], span[rep, 1]
        base = (lo[rep, 0] * ny + lo[rep, 1]) * nz + lo[rep, 2]
        cells = base + ((k % sx) * ny + (k // sx) % sy) * nz + k // (sx * sy)
        keep = (cells != b[rep]) & (cells != a[rep])
        return cells[keep], rep[keep]

    def _chunk_runs(self, pts: np.ndarray, offsets: np.ndarray, s0: int, s1: int) -> np.ndarray:
        """Keys ``cell << 39 | first segment << 8 | count`` of the runs of streamlines s0..s1-1
        (split into runs of at most ``MAX_RUN`` segments) and of the extra cells of their
        crossings: sorting them sorts by cell, and the key is the whole entry."""
        p0, p1 = int(offsets[s0]), int(offsets[s1])
        cell, ijk = self._point_cells(pts[p0:p1])
        first = (offsets[s0:s1] - p0).astype(np.int64)
        is_start = np.empty(p1 - p0, dtype=bool)
        is_start[0] = True
        np.not_equal(cell[1:], cell[:-1], out=is_start[1:])
        is_start[first] = True
        starts = np.flatnonzero(is_start)
        ends = np.empty_like(starts)  # last point of each run
        ends[:-1] = starts[1:] - 1
        ends[-1] = p1 - p0 - 1
        head = np.zeros(len(starts), dtype=bool)  # the run starts a streamline
        head[np.searchsorted(starts, first)] = True
        seg0 = starts - (~head).astype(np.int64)  # a continuing run lists the segment entering it
        run_cell = cell[starts]
        crossing = np.flatnonzero(~head)
        # a crossing's box holds more than its two end cells where the steps along the three
        # axes add up to 2 or more ((dx+1)(dy+1)(dz+1) > 2): few, and no division on the rest
        enter = starts[crossing]
        step = np.zeros(len(crossing), np.float32)
        for axis in range(3):
            column = ijk[:, axis]
            step += np.abs(column[enter] - column[enter - 1])
        multi = crossing[step >= 2]
        extra_cell, which = self._crossing_extras(cell[starts[multi] - 1], run_cell[multi])
        extra = multi[which]
        cells = np.concatenate((run_cell.astype(np.int64), extra_cell))
        point = np.concatenate((seg0, starts[extra] - 1)) + p0
        count = np.concatenate((ends - seg0 + 1, np.ones(len(extra), np.int64)))
        if count.max() > MAX_RUN:  # a streamline lingering in one cell: split its run
            parts = -(-count // MAX_RUN)
            rep = np.repeat(np.arange(len(count)), parts)
            k = np.arange(len(rep)) - np.repeat(np.cumsum(parts) - parts, parts)
            cells, point = cells[rep], point[rep] + MAX_RUN * k
            count = np.minimum(count[rep] - MAX_RUN * k, MAX_RUN)
        return (cells << 39) | (point << 8) | count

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
        empty = np.zeros(0, np.int32)
        if n_points == 0:
            return cls(np.zeros(3), float(cell_mm), (1, 1, 1), np.zeros(2, np.int64), empty,
                       np.zeros(0, np.uint8), empty)
        if n_points >= 2**31:
            raise ValueError(f"tractogram too large to index ({n_points} points; the grid counts in int32)")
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
        grid = cls(origin, float(cell_mm), dims, np.zeros(n_cells + 1, np.int64), empty,
                   np.zeros(0, np.uint8), empty)

        # runs, chunk by chunk of whole streamlines (~BUILD_CHUNK points: the temporaries stay
        # small and warm; one pass over 10^8 points in GB-sized arrays was 4x slower), each
        # chunk's keys sorted (small, in cache) and counted per cell
        chunks = []
        per_cell = np.zeros(n_cells, np.int64)
        s0 = 0
        while s0 < n_lines:
            s1 = int(np.searchsorted(offsets, offsets[s0] + BUILD_CHUNK, side="right")) - 1
            s1 = min(max(s1, s0 + 1), n_lines)
            key = grid._chunk_runs(pts, offsets, s0, s1)
            key.sort()
            cells, group, sizes = _cell_groups(key)
            per_cell[cells] += sizes  # cells are distinct within a chunk
            chunks.append((s0, s1, key))  # only the keys are kept (the groups: recounted)
            s0 = s1
        cell_start = np.zeros(n_cells + 1, np.int64)
        np.cumsum(per_cell, out=cell_start[1:])
        del per_cell
        # a counting sort by cell: chunks hold ascending, disjoint point ranges, so each cell's
        # entries in chunk order are its entries sorted by (point, count): the order one sort of
        # all keys gave, without that sort of every key nor a gather from a table of every point
        # (with the crossings' axis steps in ``_chunk_runs`` and the float32 flat cells: 10^6
        # streamlines, 10^8 points, 10.2 s and +687 MB peak against 12.1 s and +890 MB, same
        # loaded machine, run in turn; 8.6-9.1 s against 10.4-10.6 s on a quieter one)
        n_entries = int(cell_start[-1])
        point = np.empty(n_entries, np.int32)
        count = np.empty(n_entries, np.uint8)
        streamline = np.empty(n_entries, np.int32)
        free = cell_start[:-1].copy()  # the next slot of each cell
        chunks.reverse()  # popped from the end: each chunk's keys are freed once placed
        while chunks:
            s0, s1, key = chunks.pop()
            cells, group, sizes = _cell_groups(key)
            slot = np.repeat(free[cells] - group, sizes) + np.arange(len(key))
            free[cells] += sizes
            first = ((key >> 8) & 0x7FFFFFFF).astype(np.int32)
            point[slot] = first
            count[slot] = (key & 0xFF).astype(np.uint8)
            # the streamline of each run, from this chunk's own per-point table (small, in cache;
            # a lookup per query in the offsets instead cost 30 ms a drag query at 10^6 streamlines)
            p0 = int(offsets[s0])
            table = np.repeat(np.arange(s0, s1, dtype=np.int32), np.diff(offsets[s0: s1 + 1]))
            streamline[slot] = table[first - p0]
        return cls(origin, float(cell_mm), dims, cell_start, point, count, streamline)
