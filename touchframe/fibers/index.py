"""Box and sphere queries on a tractogram at interactive rates: ``FiberIndex(tractogram).query(boxes)``.

Built once per tractogram, lazily on the first query (a scene that never selects never pays
for it). A query walks the runs of the cells its box covers in one compiled loop
(``touchframe.fibers.grid_query``), converting only those segments to float64 and testing them
with ``segments_hit``'s own operations, so the answer is exactly the brute-force reference's.
Spheres (``touchframe.fibers.spheres``) work the same way: their candidates are those of the
box [c − r, c + r], tested as ``segments_hit_sphere`` does; "box" below means either region.

Why it stays interactive while one box is dragged:
  * the full answer of each box (which streamlines pass through it) is cached, keyed by the
    box's exact corners; the box that is not moving costs nothing;
  * the moving box is tested only on the candidates whose streamline already passes the
    other boxes (one lookup in a boolean mask per candidate), so its float64 work is on a
    few thousand segments rather than a few hundred thousand.
A box that appeared unchanged in the previous query is the one computed in full (and
cached) first, so starting to drag the other box pays the full cost once, not per step.
"""

from __future__ import annotations

import threading
from collections import OrderedDict
from collections.abc import Iterable

import numpy as np

from touchframe.fibers import parallel
from touchframe.fibers.grid import SegmentGrid
from touchframe.fibers.regions import (
    Region,
    RegionKey,
    candidate_box,
    region_keys,
)
from touchframe.fibers.spheres import SphereBounds
from touchframe.fibers.tractogram import Tractogram
from touchframe.progress import Progress

QUERY_SPLIT_ENTRIES = 1 << 15
"""Covered entries above which a query's runs are split over the cores (~5 ms of work, where a
thread's start is noise; below it, the calling thread alone). The gain is modest (the walk
waits on memory more than on a core). A restricted query (the dragged box, among the other
box's streamlines) mostly skips an entry after one lookup, so it splits only above 8x as many
(splitting pays at 10^7 streamlines, not at 10^6)."""
CACHE_BOXES = 8
"""Full per-box answers kept (one bool per streamline each: 1 MB at 10^6 streamlines)."""
PREFIX_MIN_STREAMLINES = 2_000_000
"""From this many streamlines a query while a region moves runs on the display prefix
(``select_moving``): below it the exact drag query stays within a frame (1.6-2.0 ms at 10^6)."""
PREFIX_STREAMLINES = 250_000
"""Streamlines of the display order the moving query sees: a copy of their points and a grid
of its own (~0.4 GB at 100 points each), queried in about a 40th of the full index's time."""


class FiberIndex:
    """Streamline selection by include/exclude boxes, exact, with a lazily built grid."""

    def __init__(self, tractogram: Tractogram, cell_mm: float | None = None,
                 progress: Progress | None = None) -> None:
        self.tractogram = tractogram
        self.cell_mm = cell_mm
        self.progress = progress
        """Hears the build's progress (``SegmentGrid.build``): a command's bar; None in the explorer,
        which builds on a background thread."""
        self._grid: SegmentGrid | None = None
        self._build_lock = threading.Lock()
        """One build: a query arriving while a background thread builds waits for that build."""
        self._cache: OrderedDict[tuple[RegionKey, bool], np.ndarray] = OrderedDict()
        self._previous: set[tuple[RegionKey, bool]] = set()
        self._prefix: tuple[FiberIndex, np.ndarray] | None = None
        self._prefix_lock = threading.Lock()

    # building ------------------------------------------------------------------------------

    @property
    def built(self) -> bool:
        return self._grid is not None

    @property
    def grid(self) -> SegmentGrid:
        if self._grid is None:
            with self._build_lock:
                if self._grid is None:
                    self._grid = self._stored_or_built()
        return self._grid

    def _stored_or_built(self) -> SegmentGrid:
        """The grid saved with the tractogram's entry (mapped, no build), else built now and
        saved there for the next open. A chosen ``cell_mm`` always builds."""
        sidecar = self.tractogram.sidecar
        if sidecar is None or self.cell_mm is not None:
            return SegmentGrid.build(self.tractogram, self.cell_mm, self.progress)
        grid = sidecar.load_grid()
        if grid is None:  # built into the index's file, saved there
            grid = sidecar.build_grid(self.tractogram, self.progress)
        return grid

    def build(self) -> FiberIndex:
        """Build now (the benchmark times this; the explorer calls it in a background thread
        after its first frame, ``touchframe.commands.explorer.frames.FrameMaker``)."""
        _ = self.grid
        return self

    @property
    def nbytes(self) -> int:
        """Bytes held by the grid and the answer cache (0 before the first query)."""
        cache = sum(m.nbytes for m in self._cache.values())
        return (self._grid.nbytes if self._grid is not None else 0) + cache

    def clear_cache(self) -> None:
        self._cache.clear()
        self._previous = set()

    # one box -------------------------------------------------------------------------------

    def box_mask(self, box: Region, restrict: np.ndarray | None = None,
                 vertex_only: bool = False) -> np.ndarray:
        """(S,) bool: streamlines through ``box`` (or sphere); with ``restrict``, only among
        those True there."""
        bounds = region_keys([box])[0]
        return self._box_mask(bounds, restrict, vertex_only)

    def _box_mask(self, bounds: RegionKey, restrict: np.ndarray | None, vertex_only: bool) -> np.ndarray:
        from touchframe.fibers.grid_query import region_hits

        grid = self.grid
        tr = self.tractogram
        lo, hi = candidate_box(bounds)
        out = np.zeros(tr.n_streamlines, dtype=bool)
        sphere = isinstance(bounds, SphereBounds)
        center, radius = (bounds.center, bounds.radius) if sphere else ((0.0, 0.0, 0.0), 0.0)
        starts, stops = grid.covered_runs(lo, hi)
        fixed = (grid.point, grid.count, grid.streamline, tr.points, tr.offsets, sphere,
                 np.array(lo, np.float64), np.array(hi, np.float64), np.array(center, np.float64),
                 float(radius), vertex_only, restrict if restrict is not None else np.zeros(0, bool), out)
        done = np.cumsum(stops - starts)
        entries = int(done[-1]) if len(done) else 0
        parts = parallel.even_slices(done, parallel.threads(
            entries if restrict is None else entries // 8, QUERY_SPLIT_ENTRIES))

        # the compiled loop releases the GIL: the cores walk disjoint runs into one mask (each
        # writes only True; a streamline's skip test may read a stale False: more work, same answer)
        def walk_part(t: int) -> None:
            a, b = parts[t]
            region_hits(starts[a:b], stops[a:b], *fixed)

        parallel.run(walk_part, len(parts), "fiber-query")
        return out

    # queries -------------------------------------------------------------------------------

    def select(self, include: Iterable[Region], exclude: Iterable[Region] = (),
               vertex_only: bool = False) -> np.ndarray:
        """(S,) bool mask: through every include box or sphere (none given: all) and through no
        exclude one."""
        inc = [(b, vertex_only) for b in region_keys(include)]
        exc = [(b, vertex_only) for b in region_keys(exclude)]
        n = self.tractogram.n_streamlines
        mask: np.ndarray | None = None
        pending = []
        for key in inc:
            full = self._cached(key)
            if full is None:
                pending.append(key)
            else:
                mask = full.copy() if mask is None else mask & full
        # the box that did not move since the last query is computed in full and cached;
        # the moving one only among the survivors
        pending.sort(key=lambda k: k not in self._previous)
        for key in pending:
            if mask is None:
                mask = self._box_mask(key[0], None, vertex_only)
                self._remember(key, mask)
                mask = mask.copy()
            elif mask.any():
                mask = self._box_mask(key[0], mask, vertex_only)
        if mask is None:
            mask = np.ones(n, dtype=bool)
        for key in exc:
            if not mask.any():
                break
            full = self._cached(key)
            if full is None and key in self._previous:
                full = self._box_mask(key[0], None, vertex_only)
                self._remember(key, full)
            mask &= ~(full if full is not None else self._box_mask(key[0], mask, vertex_only))
        self._previous = set(inc) | set(exc)
        return mask

    def build_all(self) -> FiberIndex:
        """``build``, then the display prefix's index where moving queries use one (the
        explorer's background thread: the first drag then waits for nothing)."""
        self.build()
        if self.tractogram.n_streamlines >= PREFIX_MIN_STREAMLINES:
            self.prefix_index()[0].build()
        return self

    def select_moving(self, include: Iterable[Region], exclude: Iterable[Region] = (),
                      vertex_only: bool = False) -> tuple[np.ndarray, bool]:
        """(mask, exact) for a frame while a region moves: on a big tractogram the answer among
        the first ``PREFIX_STREAMLINES`` of the display order (``exact`` False: the streamlines
        drawn first, every bundle's among them), else ``select``'s. The caller asks ``select``
        again when the region stops."""
        n = self.tractogram.n_streamlines
        if n < PREFIX_MIN_STREAMLINES:
            return self.select(include, exclude, vertex_only), True
        index, streamlines = self.prefix_index()
        mask = np.zeros(n, dtype=bool)
        mask[streamlines[index.select(include, exclude, vertex_only)]] = True
        return mask, False

    def prefix_index(self) -> tuple[FiberIndex, np.ndarray]:
        """(index of the display prefix as its own tractogram, its streamlines' numbers here)."""
        with self._prefix_lock:  # the explorer's background build and a first drag: one copy
            if self._prefix is None:
                from touchframe.fibers.display_subset import DisplaySubset

                order = DisplaySubset(self.tractogram).order[:PREFIX_STREAMLINES]
                streamlines = np.asarray(order, np.int64)
                self._prefix = (FiberIndex(self.tractogram.subset(streamlines), self.cell_mm), streamlines)
            return self._prefix

    def query(self, include: Iterable[Region], exclude: Iterable[Region] = (),
              vertex_only: bool = False) -> np.ndarray:
        """Sorted int64 indices of the selected streamlines (exactly ``select_bruteforce``'s)."""
        return np.flatnonzero(self.select(include, exclude, vertex_only))

    def _cached(self, key: tuple[RegionKey, bool]) -> np.ndarray | None:
        mask = self._cache.get(key)
        if mask is not None:
            self._cache.move_to_end(key)
        return mask

    def _remember(self, key: tuple[RegionKey, bool], mask: np.ndarray) -> None:
        self._cache[key] = mask
        self._cache.move_to_end(key)
        while len(self._cache) > CACHE_BOXES:
            self._cache.popitem(last=False)
