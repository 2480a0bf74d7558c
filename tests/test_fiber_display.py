"""Display subsets of big tractograms (touchframe.fibers.display_subset) and how the illustrative
renderer draws them: a prefix of one order sized to the image, the selection exactly."""

from __future__ import annotations

import numpy as np
import pytest
from render_rig import gl_context, projection, scene

from renderers.base import FiberSet, FrameState
from renderers.frame import OffscreenFrame
from renderers.illustrative import IllustrativeRenderer
from renderers.illustrative.fibers import FiberStyle
from touchframe.commands.bench.tractogram_synth import synthetic_tractogram
from touchframe.fibers import display_subset as display
from touchframe.fibers.display_subset import DisplaySubset, budget_segments, coverage, display_order, strata
from touchframe.fibers.tractogram import Tractogram

gl = pytest.fixture(scope="module", name="gl")(gl_context)
STYLE = FiberStyle(line_px=1.0, halo_px=0.0, moving_tolerance_mm=None)
SIZE = 128


def _bundles() -> Tractogram:
    """A thick bundle (600 lines) and a thin one (3 lines) between other regions."""
    rng = np.random.default_rng(0)
    lines = []
    for n, (a, b) in ((600, ((-60, 0, 0), (60, 0, 0))), (3, ((0, -60, 40), (0, 60, 40)))):
        for _ in range(n):
            t = np.linspace(0, 1, 30)[:, None]
            lines.append(np.asarray(a) + t * (np.asarray(b) - np.asarray(a)) + rng.normal(0, 2, 3))
    return Tractogram.from_arrays(lines)


def test_the_order_is_a_deterministic_permutation_and_bundles_keep_their_share():
    tr = _bundles()
    order = display_order(tr)
    assert sorted(order.tolist()) == list(range(tr.n_streamlines))
    assert np.array_equal(order, display_order(tr))
    ids = strata(tr)
    thin = set(np.flatnonzero(ids == ids[-1]).tolist())
    first = order[: len(np.unique(ids))]
    assert thin & set(first.tolist()), "a line of the thin bundle is among the first"
    # any prefix keeps about the share of the thick bundle (600 of 603)
    part = order[:60]
    assert 50 <= np.isin(part, np.arange(600)).sum() <= 60


def _numpy_order(tr: Tractogram, seed: int = 0, cell_mm: float = display.STRATUM_MM) -> np.ndarray:
    """The order as first written, in whole-array numpy (what the compiled build must equal)."""
    o, n = tr.offsets, tr.n_streamlines
    ends = np.concatenate([tr.points[o[:-1]], tr.points[o[1:] - 1]]).astype(np.float64)
    lo = ends.min(axis=0)
    cells = np.floor((ends - lo) / cell_mm).astype(np.int64)
    dims = cells.max(axis=0) + 1
    flat = (cells[:, 0] * dims[1] + cells[:, 1]) * dims[2] + cells[:, 2]
    pair = np.minimum(flat[:n], flat[n:]) * int(dims.prod()) + np.maximum(flat[:n], flat[n:])
    stratum = np.unique(pair, return_inverse=True)[1]
    u = np.random.default_rng(seed).random(n)
    by = np.lexsort((u, stratum))
    size = np.bincount(stratum)
    rank = np.empty(n, np.int64)
    rank[by] = np.arange(n) - np.repeat(np.concatenate(([0], np.cumsum(size)[:-1])), size)
    key = (rank + u) / size[stratum]
    key[rank == 0] = u[rank == 0] - 1.0
    return np.argsort(key, kind="stable")


@pytest.mark.parametrize("n, spread", [(5000, 40.0), (300, 1e6)])
def test_the_compiled_order_is_the_numpy_order(n, spread):
    """Same permutation as the whole-array form, with single-point streamlines, and on a span
    wide enough that the stratum ids fall back from the table to a sort."""
    rng = np.random.default_rng(2)
    offsets = np.concatenate(([0], np.cumsum(rng.integers(1, 6, n))))
    tr = Tractogram((rng.normal(size=(offsets[-1], 3)) * spread).astype(np.float32), offsets)
    assert np.array_equal(display_order(tr), _numpy_order(tr))
    assert np.array_equal(display_order(tr, seed=3), _numpy_order(tr, seed=3))
    if spread > 1e3:
        assert (np.prod(np.ptp(tr.points, axis=0) / display.STRATUM_MM)) ** 2 > display.DENSE_TABLE_MAX


def test_budget_floor_keeps_small_tractograms_whole():
    assert budget_segments(16, 16) == display.MIN_BUDGET_SEGMENTS
    assert budget_segments(880, 720) == int(0.5 * 880 * 720)
    small = synthetic_tractogram(200, seed=0)
    assert display.drawn_whole(small)
    subset = DisplaySubset(synthetic_tractogram(3000, seed=0))
    k = subset.count(100_000)
    assert 0 < k < 3000 and subset.cumsum[k - 1] <= 100_000 < subset.cumsum[k]
    assert subset.count(10**9) == 3000


def test_coverage_of_a_subset():
    tr = synthetic_tractogram(3000, seed=0)
    d = DisplaySubset(tr)
    assert coverage(tr, tr) == 1.0
    half, tenth = coverage(tr, d.subset(1500)), coverage(tr, d.subset(300))
    assert 0 < tenth < half < 1


@pytest.mark.gl
def test_a_big_set_draws_a_prefix_at_rest_less_moving_and_the_selection_exactly(gl):
    big = synthetic_tractogram(2500, seed=3, bounds=((-40, 40), (-40, 40), (-40, 40)))
    assert not display.drawn_whole(big)
    r = IllustrativeRenderer(fibers=STYLE)
    r.prepare(gl, scene(fibers=[FiberSet("big", big, (1, 0, 0))]))
    frame = OffscreenFrame(gl)
    still = frame.render(r, projection(), (SIZE, SIZE), 1)
    b = r.fiber_layer.sets[0]
    k = b.display.count(display.MIN_BUDGET_SEGMENTS)
    assert b.uploaded == k < big.n_streamlines and b.full.draws.count == k
    assert b.full.tractogram.n_points < big.n_points
    frame.render(r, projection(), (SIZE, SIZE), 1, state=FrameState(moving=True))
    assert b.full.draws.count == int(k * display.MOVING_FRACTION)
    memory = {e.name: e for e in r.memory()}
    assert f"{k} of 2500 streamlines" in memory["fibers:big"].why
    assert memory["fibers:big"].bytes == 12 * b.full.tractogram.n_points

    # selection: every selected streamline (also those outside the display subset), nothing else
    mask = np.zeros(big.n_streamlines, bool)
    mask[b.display.order[-40:]] = True  # the last 40 of the order: none is in the subset
    selected = frame.render(r, projection(), (SIZE, SIZE), 1,
                            state=FrameState(selection_mode=True, selected={"big": mask}))
    assert b.selection is not None and b.selection.tractogram.n_streamlines == 40
    assert "fibers:big:selection" in {e.name for e in r.memory()}
    alone = IllustrativeRenderer(fibers=STYLE)
    alone.prepare(gl, scene(fibers=[FiberSet("big", big.subset(np.flatnonzero(mask)), (1, 0, 0))]))
    exact = frame.render(alone, projection(), (SIZE, SIZE), 1)
    assert np.array_equal(selected, exact)
    assert not np.array_equal(selected, still)
    again = frame.render(r, projection(), (SIZE, SIZE), 1)  # leaving selection mode
    assert b.selection is None and np.array_equal(again, still)
    alone.release()
    r.release()


@pytest.mark.gl
def test_display_trade_rows_grow_towards_drawing_all(gl):
    from touchframe.commands.bench.display_trade import trade_rows

    rows = trade_rows(gl, 3_000, (440, 360), 1, (0.5, 1.0, None))
    assert [r["density"] for r in rows] == [0.5, 1.0, "all"]
    assert rows[0]["segments"] <= display.MIN_BUDGET_SEGMENTS < rows[1]["segments"] < rows[2]["segments"]
    assert rows[0]["streamlines"] < rows[1]["streamlines"] < rows[2]["streamlines"] == 3_000
    assert rows[0]["coverage"] < rows[1]["coverage"] < rows[2]["coverage"] == 1.0
    assert rows[2]["image_diff"] == 0.0 < rows[1]["image_diff"] <= rows[0]["image_diff"]
    assert rows[0]["fiber_gpu_mb"] < rows[2]["fiber_gpu_mb"]


@pytest.mark.gl
def test_the_shaded_renderer_draws_big_sets_the_same_way(gl):
    from renderers.shaded.renderer import ShadedRenderer

    big = synthetic_tractogram(2500, seed=3, bounds=((-40, 40), (-40, 40), (-40, 40)))
    r = ShadedRenderer()
    r.prepare(gl, scene(fibers=[FiberSet("big", big, (1, 0, 0, 1))]))
    frame = OffscreenFrame(gl)
    frame.render(r, projection(), (SIZE, SIZE), 1)
    f = r._fibers[0]
    k = f.display.count(display.MIN_BUDGET_SEGMENTS)
    assert f.prefix == k == f.lines.draws.count < 2500 and f.drawn.n_points < big.n_points
    frame.render(r, projection(), (SIZE, SIZE), 1, state=FrameState(moving=True))
    assert f.lines.draws.count == int(k * display.MOVING_FRACTION)
    mask = np.zeros(2500, bool)
    mask[f.display.order[-30:]] = True
    selected = frame.render(r, projection(), (SIZE, SIZE), 1,
                            state=FrameState(selection_mode=True, selected={"big": mask}))
    assert f.drawn.n_streamlines == f.lines.draws.count == 30
    alone = ShadedRenderer()
    alone.prepare(gl, scene(fibers=[FiberSet("big", big.subset(np.flatnonzero(mask)), (1, 0, 0, 1))]))
    assert np.array_equal(selected, frame.render(alone, projection(), (SIZE, SIZE), 1))
    assert "display subset" not in r.memory()[0].why and "the selection" in r.memory()[0].why
    alone.release()
    r.release()
