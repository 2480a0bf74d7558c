"""The index agrees exactly with brute force: random tractograms, random boxes, drags."""

from __future__ import annotations

import numpy as np
import pytest
from fiber_strategies import cells, centre, tractograms
from hypothesis import given, settings
from hypothesis import strategies as st

from touchframe.commands.bench.tractogram_synth import synthetic_tractogram
from touchframe.fibers.grid import SegmentGrid
from touchframe.fibers.index import FiberIndex
from touchframe.fibers.select import select_bruteforce
from touchframe.fibers.tractogram import Tractogram
from touchframe.scene import Box

size = st.one_of(st.just(0.0), st.sampled_from([0.5, 1.0, 2.0, 3.0]), st.floats(0.0, 12.0),
                 st.just(1000.0))
boxes = st.builds(lambda c, s: Box(c, s), centre, st.tuples(size, size, size))


def reference(tr, include, exclude=(), vertex_only=False):
    return np.flatnonzero(select_bruteforce(tr, include, exclude, vertex_only))


@settings(max_examples=150, deadline=None)
@given(tractograms, st.lists(boxes, min_size=0, max_size=3), st.lists(boxes, max_size=2), cells)
def test_query_equals_bruteforce(tr, include, exclude, cell_mm):
    index = FiberIndex(tr, cell_mm)
    expected = reference(tr, include, exclude)
    assert index.query(include, exclude).tolist() == expected.tolist()
    # asking again (answers now cached) gives the same
    assert index.query(include, exclude).tolist() == expected.tolist()
    vertex = index.query(include, exclude, vertex_only=True)
    assert vertex.tolist() == reference(tr, include, exclude, vertex_only=True).tolist()
    if not exclude:  # a vertex inside is a segment inside: vertex-only can only miss
        assert set(vertex.tolist()) <= set(expected.tolist())


@settings(max_examples=60, deadline=None)
@given(tractograms, boxes, boxes, st.lists(st.tuples(st.integers(0, 2), st.sampled_from(
    [-1.0, -0.5, 0.5, 1.0, 0.25])), min_size=1, max_size=8), st.booleans(), cells)
def test_dragging_a_box_stays_exact(tr, a, b, moves, with_exclude, cell_mm):
    """Cached answers for the static box, restricted answers for the moving one."""
    index = FiberIndex(tr, cell_mm)
    ex = [Box((0.0, 0.0, 0.0), (1.0, 1.0, 1.0))] if with_exclude else []
    for step, (axis, delta) in enumerate(moves):
        moving = a if step % 4 < 2 else b  # drag b, then a, then b again ...
        c = list(moving.center)
        c[axis] += delta
        moved = Box(tuple(c), moving.size)
        if moving is a:
            a = moved
        else:
            b = moved
        assert index.query([a, b], ex).tolist() == reference(tr, [a, b], ex).tolist()


def test_synthetic_drag_matches_bruteforce():
    tr = synthetic_tractogram(3000, seed=1)
    index = FiberIndex(tr)
    assert not index.built
    a = Box((-20.0, -18.0, 18.0), (30.0, 30.0, 30.0))
    for dy in range(-6, 7, 3):
        b = Box((20.0, -18.0 + dy, 18.0), (30.0, 30.0, 30.0))
        got = index.query([a, b])
        assert got.tolist() == reference(tr, [a, b]).tolist()
    assert index.built and len(got) > 0


def test_grid_memory_and_lazy_build():
    tr = synthetic_tractogram(2000, seed=2)
    index = FiberIndex(tr)
    assert index.nbytes == 0  # nothing until the first query
    index.build()
    grid = index.grid
    # points + 8 bytes per entry, entries ~ 1.4 per segment: under the streamlines' own size
    # once the fixed cell table is amortized (here it is not: 2000 streamlines)
    assert grid.n_entries < 1.6 * tr.n_points
    assert grid.point.nbytes + grid.count.nbytes + grid.streamline.nbytes < tr.points.nbytes / 2  # 4 B/pt
    assert grid.cell_start[-1] == grid.n_entries


def test_huge_box_covers_every_cell():
    """A box covering the whole grid walks every run in place (no candidate arrays): every
    streamline, and the same as brute force with an exclude box."""
    tr = synthetic_tractogram(200, seed=4)
    huge = Box((0.0, 0.0, 0.0), (1e4, 1e4, 1e4))
    index = FiberIndex(tr)
    starts, stops = index.grid.covered_runs((-5e3, -5e3, -5e3), (5e3, 5e3, 5e3))
    assert int((stops - starts).sum()) == index.grid.n_entries
    assert index.query([huge]).tolist() == list(range(200))
    small = Box((0.0, 0.0, 0.0), (20.0, 20.0, 20.0))
    assert index.query([huge], [small]).tolist() == reference(tr, [huge], [small]).tolist()

def test_empty_and_bad_cell_size():
    empty = Tractogram.from_arrays([])
    assert FiberIndex(empty).query([Box((0, 0, 0), (1, 1, 1))]).tolist() == []
    with pytest.raises(ValueError, match="cell size"):
        SegmentGrid.build(synthetic_tractogram(5), cell_mm=0.0)


def test_runs_cover_long_and_diagonal_steps_exactly():
    """Steps longer than a cell and across cell edges/corners: a run lists the segment entering
    its cell, and the cells a step's box overlaps besides its two end cells get it as extras."""
    from touchframe.commands.bench.tractogram_synth import decimate

    tr = decimate(synthetic_tractogram(400, seed=5), 7)  # ~7 mm steps
    rng = np.random.default_rng(5)
    for cell_mm in (1.5, 3.0, 9.0):
        index = FiberIndex(tr, cell_mm=cell_mm)
        grid = index.grid
        assert grid.n_segments_listed >= tr.n_points and grid.count.min() >= 1
        for _ in range(25):
            centre = rng.uniform(-60, 60, size=3)
            size = rng.uniform(1.0, 12.0, size=3)
            box = Box(tuple(centre), tuple(size))
            assert index.query([box]).tolist() == reference(tr, [box]).tolist()
        index.clear_cache()


def test_runs_longer_than_a_key_holds_are_split():
    from touchframe.fibers.grid_build import MAX_RUN

    t = np.linspace(0.0, 1.0, 700)[:, None]
    slow = np.hstack([t * 3.0, np.sin(40 * t), np.zeros_like(t)])  # 700 points in one 50 mm cell
    tr = Tractogram.from_arrays([slow, slow + 60.0, np.array([[0.0, 0.0, 0.0]])])
    index = FiberIndex(tr, cell_mm=50.0)
    assert index.grid.count.max() == MAX_RUN
    assert index.grid.n_segments_listed >= tr.n_points
    for box in (Box((1.5, 0.0, 0.0), (0.2, 0.2, 0.2)), Box((62.9, 60.5, 60.0), (0.5, 1.0, 1.0)),
                Box((0.0, 0.0, 0.0), (0.01, 0.01, 0.01))):
        assert index.query([box]).tolist() == reference(tr, [box]).tolist()


def _grid_arrays(grid):
    return (grid.origin, grid.cell_start, grid.point, grid.count, grid.streamline)


def test_threaded_build_equals_one_walk(monkeypatch):
    """The streamlines split over threads (each with its own counts and slots) give the same
    arrays, entry for entry, as one walk over all of them; long diagonal steps included."""
    from touchframe.commands.bench.tractogram_synth import decimate
    from touchframe.fibers import grid as grid_module
    from touchframe.fibers import parallel

    for tr, cell_mm in ((synthetic_tractogram(1500, seed=7), None),
                        (decimate(synthetic_tractogram(600, seed=8), 5), 2.0)):
        monkeypatch.setattr(grid_module, "BUILD_THREAD_POINTS", 1 << 40)
        one = SegmentGrid.build(tr, cell_mm)
        monkeypatch.setattr(grid_module, "BUILD_THREAD_POINTS", 0)
        monkeypatch.setattr(parallel.os, "cpu_count", lambda: 3)
        assert len(parallel.even_slices(tr.offsets[1:], 3)) == 3
        threaded = SegmentGrid.build(tr, cell_mm)
        assert one.dims == threaded.dims and one.cell_mm == threaded.cell_mm
        for a, b in zip(_grid_arrays(one), _grid_arrays(threaded), strict=True):
            assert np.array_equal(a, b)
        # every cell's runs in ascending first segment (the order the queries' batches read)
        starts = one.cell_start
        for k in np.flatnonzero(np.diff(starts) > 1)[:200]:
            assert np.all(np.diff(one.point[starts[k]: starts[k + 1]]) > 0)


def test_thread_ranges_split_points_evenly():
    from touchframe.fibers.parallel import even_slices

    offsets = np.concatenate(([0], np.cumsum(np.full(1000, 10))))
    ranges = even_slices(offsets[1:], 4)  # streamlines by their cumulative points
    assert ranges == [(0, 250), (250, 500), (500, 750), (750, 1000)]
    assert even_slices(np.array([5]), 4) == [(0, 1)]  # one streamline: one range


def test_build_releases_the_gil(monkeypatch):
    """The explorer builds the index on a background thread while its window thread keeps
    drawing: the compiled walks must not hold the GIL (nogil), or the window freezes for the
    whole walk (one walk is half the build; with the GIL released the longest wait is a few
    switch intervals)."""
    import threading
    import time

    from touchframe.fibers import grid as grid_module

    monkeypatch.setattr(grid_module, "BUILD_THREAD_POINTS", 1 << 40)  # one walk per phase
    tr = synthetic_tractogram(30_000, seed=9)  # ~3 10^6 points
    SegmentGrid.build(synthetic_tractogram(5))  # compiled code loaded before timing
    done = threading.Event()
    worker = threading.Thread(target=lambda: (SegmentGrid.build(tr), done.set()))
    start = time.perf_counter()
    worker.start()
    ticks, longest, last = 0, 0.0, time.perf_counter()
    while not done.is_set():
        sum(range(2000))  # Python work: needs the GIL
        now = time.perf_counter()
        longest, last, ticks = max(longest, now - last), now, ticks + 1
    worker.join()
    duration = time.perf_counter() - start
    assert ticks > 20
    assert longest < 0.25 * duration, (longest, duration)


def test_extreme_coordinates_stay_exact():
    """Finite garbage at float32's edges: a span of 6e38 mm (its float32 difference is inf),
    denormal coordinates, a point at the top corner. The grid's size is counted in float64
    (the integer cast overflowed before), inf cells clamp into the last cell on both sides
    (build and query), so the index still equals brute force, corner boxes included."""
    big = np.float32(3e38)
    tr = Tractogram.from_arrays([np.array([[-big, 0, 0], [big, 0, 0]], np.float32),
                                 np.array([[0, 0, 0], [1, 1, 1]], np.float32),
                                 np.array([[1e-40, 1e-40, 0], [2e-40, 0, 0]], np.float32),
                                 np.array([[big, big, big]], np.float32)])
    index = FiberIndex(tr)
    assert np.prod(index.grid.dims) <= 1 << 24
    boxes = [Box((0.0, 0.0, 0.0), (1.0, 1.0, 1.0)), Box((1e38, 0.0, 0.0), (1.0, 1.0, 1.0)),
             Box((0.0, 0.0, 0.0), (1e-39, 1e-39, 1e-39)), Box((3e38, 3e38, 3e38), (1e37, 1e37, 1e37)),
             Box((float(big),) * 3, (0.0, 0.0, 0.0)), Box((0.0, 0.0, 0.0), (1e39, 1e39, 1e39)),
             Box((-3e38, -1.0, -1.0), (1.0, 1.0, 1.0)), Box((-3.4e38, 0.0, 0.0), (1e36, 1.0, 1.0))]
    for box in boxes:
        for vertex_only in (False, True):
            assert index.query([box], vertex_only=vertex_only).tolist() == \
                reference(tr, [box], vertex_only=vertex_only).tolist(), box
    assert index.query([boxes[3]]).tolist() == [3]  # the point at the top corner


def test_queries_split_over_threads_equal_brute_force(monkeypatch):
    """Big queries walk disjoint slices of the covered runs on several threads into one mask:
    the same answers, boxes and spheres, cold and restricted (a drag)."""
    from touchframe.fibers import index as index_module
    from touchframe.fibers import parallel
    from touchframe.scene import Sphere

    monkeypatch.setattr(index_module, "QUERY_SPLIT_ENTRIES", 0)
    monkeypatch.setattr(parallel.os, "cpu_count", lambda: 3)
    starts, stops = np.arange(0, 60, 10), np.arange(10, 70, 10)  # six runs of 10 entries
    parts = parallel.even_slices(np.cumsum(stops - starts), 3)
    assert parts == [(0, 2), (2, 4), (4, 6)]  # two runs each, every run once
    tr = synthetic_tractogram(3000, seed=11)
    index = FiberIndex(tr)
    a = Box((-20.0, -18.0, 18.0), (30.0, 30.0, 30.0))
    for dy in (-6.0, 0.0, 6.0):
        b = Box((20.0, -18.0 + dy, 18.0), (30.0, 30.0, 30.0))
        s = Sphere((0.0, dy, 10.0), 18.0)
        for include in ([a, b], [a, s], [s]):
            assert index.query(include).tolist() == reference(tr, include).tolist()
    assert len(index.query([a])) > 0


def test_a_moving_query_on_a_big_tractogram_is_the_exact_answer_among_the_display_prefix(monkeypatch):
    """``select_moving``: below the threshold exact; above it, exactly the selected streamlines
    among the first ``PREFIX_STREAMLINES`` of the display order (never one outside the answer)."""
    from touchframe.fibers import index as index_module
    from touchframe.fibers.display_subset import display_order

    rng = np.random.default_rng(5)
    starts = rng.uniform(-40, 40, (6000, 1, 3))
    tractogram = Tractogram.from_arrays(list(starts + np.cumsum(rng.normal(0, 1, (6000, 20, 3)), axis=1)))
    boxes = [Box((-4.0, -4.0, -4.0), (20.0, 20.0, 20.0)), Box((4.0, 4.0, 4.0), (20.0, 20.0, 20.0))]
    exact = select_bruteforce(tractogram, boxes)
    index = FiberIndex(tractogram)
    small, small_exact = index.select_moving(boxes)  # 6000 < PREFIX_MIN_STREAMLINES: exact
    assert small_exact and np.array_equal(small, exact)
    monkeypatch.setattr(index_module, "PREFIX_MIN_STREAMLINES", 1000)
    monkeypatch.setattr(index_module, "PREFIX_STREAMLINES", 1500)
    mask, is_exact = FiberIndex(tractogram).select_moving(boxes)
    prefix = np.zeros(6000, bool)
    prefix[display_order(tractogram)[:1500]] = True
    assert not is_exact and exact.sum() > mask.sum() > 0
    assert np.array_equal(mask, exact & prefix)


def test_the_build_reports_its_progress_and_a_stored_grid_none():
    """A command shows the index build as a bar (``FiberIndex(progress=…)``): a third per walk
    (count, place, order), ending at 1; the explorer's background builds pass nothing."""
    from touchframe.commands.bench.tractogram_synth import synthetic_tractogram

    heard: list[float] = []
    index = FiberIndex(synthetic_tractogram(300, seed=2), progress=heard.append)
    index.build()
    assert heard == pytest.approx([1 / 3, 2 / 3, 1.0])
    quiet = FiberIndex(synthetic_tractogram(300, seed=2))
    assert quiet.progress is None and quiet.build().built
