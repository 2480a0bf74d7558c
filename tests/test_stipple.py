"""Recursive Wang tiles and the tile walk (CPU): determinism, Wang edges, nesting (a tile's points
are its children's first points), zooming only adds dots, density under zoom, blue-noise
statistics against random points, frustum culling, the trade table."""

from __future__ import annotations

import numpy as np
import pytest

from renderers.stipple import default_tiles, generate
from renderers.stipple.tiles import DEFAULT_POINTS, SEED, package_path, tile_colors
from renderers.stipple.walk import Face, WalkStats, root_tiles, walk_face
from touchframe.commands.bench.stipple_measure import (
    count_deviation,
    frontal,
    nn_stats,
    random_nn,
    screen_points,
    walk_ms,
    zoom_sweep,
)
from touchframe.commands.bench.stipple_trade import trade_rows

DENSITY = 0.012


def test_generator_is_deterministic_and_made_the_committed_set():
    small = generate(n_points=18)
    again = generate(n_points=18)
    assert np.array_equal(small.points, again.points) and np.array_equal(small.children, again.children)
    assert not np.array_equal(generate(n_points=18, seed=SEED + 1).points, small.points)
    committed = default_tiles()
    assert committed.points.shape == (16, DEFAULT_POINTS, 2) and committed.seed == SEED
    fresh = generate()  # ~2 s: the committed file is exactly what the generator makes
    assert np.array_equal(fresh.points, committed.points)
    assert np.array_equal(fresh.children, committed.children)
    assert package_path().stat().st_size < 100_000
    assert np.all((committed.points > 0) & (committed.points < 1))
    with pytest.raises(ValueError, match="multiple of 9"):
        generate(n_points=20)


def test_a_tiles_points_are_exactly_its_childrens_first_points():
    """Kopf et al.'s nesting: the points of a tile are the union of its 3x3 children's first
    ``m = N / 9`` points (scaled into their cells), and a tile's own first ``m`` are the ones its
    parent holds in its cell, so replacing a tile by its children keeps every dot."""
    tiles = default_tiles()
    n, m = tiles.subdiv, tiles.inherited
    assert m * n * n == tiles.n_points == 162
    for t in range(16):
        pool = np.concatenate([(np.array([a, b], float) + tiles.points[tiles.children[t, a, b], :m]) / n
                               for a in range(n) for b in range(n)])
        ours = tiles.points[t]
        assert np.array_equal(np.unique(ours, axis=0), np.unique(pool, axis=0))  # exact, same set
        assert len(np.unique(ours, axis=0)) == tiles.n_points                   # no dot twice
        # points keep their distance inside a tile at full count (blue noise, not clumps)
        d = np.sqrt(((ours[:, None] - ours[None]) ** 2).sum(axis=2)) + np.eye(len(ours))
        assert d.min() > 0.2 / np.sqrt(tiles.n_points), (t, d.min())


@pytest.mark.parametrize("tilt", [0.0, 0.9])
def test_zooming_in_only_adds_dots_across_subdivisions(tilt):
    """Zoom 1 -> 10 in 40 steps crosses two subdivision switches (each 3x of zoom); in a window
    well inside the view every dot of a step is still there, at the same place, at the next."""
    tiles = default_tiles()
    density, size = 2 * DENSITY, (240, 180)
    zooms = np.geomspace(1.0, 10.0, 41)
    counts, lost = zoom_sweep(tiles, density, zooms, half_mm=12.0, size=size, tilt=tilt)
    assert lost == [0] * 40, lost
    assert counts[-1] > 40 * max(counts[0], 1) and all(np.diff(counts) >= 0), counts
    levels = []
    for z in (1.0, 10.0):
        view, face = frontal(z, size, tilt)
        stats = WalkStats()
        walk_face(tiles, face, view.mvp, size, density, stats=stats)
        levels.append(stats.deepest)
    assert levels[1] - levels[0] >= 2, levels


def test_subdivisions_keep_wang_edges():
    tiles = default_tiles()
    n = tiles.subdiv
    south_rows = {}
    for t in range(16):
        cs = tile_colors(t)[2]
        kids = [[tile_colors(int(tiles.children[t, a, b])) for b in range(n)] for a in range(n)]
        for a in range(n):
            for b in range(n):
                kn, ke = kids[a][b][:2]
                if b + 1 < n:
                    assert kn == kids[a][b + 1][2]      # north of one = south of the one above
                if a + 1 < n:
                    assert ke == kids[a + 1][b][3]      # east of one = west of its right neighbour
        # a parent edge colour always gives the same row of child edge colours
        row = tuple(kids[a][0][2] for a in range(n))
        assert south_rows.setdefault(cs, row) == row
    assert len(set(south_rows.values())) == 2


def test_root_lattice_tiles_agree_on_shared_edges():
    i, j = np.meshgrid(np.arange(-5, 5), np.arange(-5, 5), indexing="ij")
    kinds = root_tiles(i.ravel(), j.ravel(), axis=1).reshape(i.shape)
    colors = np.array([[tile_colors(int(k)) for k in row] for row in kinds])  # (i, j, NESW)
    assert np.array_equal(colors[:, :-1, 0], colors[:, 1:, 2])   # north of (i, j) = south of (i, j+1)
    assert np.array_equal(colors[:-1, :, 1], colors[1:, :, 3])   # east of (i, j) = west of (i+1, j)
    assert len(np.unique(kinds)) > 8                             # aperiodic: many different tiles


def test_count_per_screen_area_stable_over_8x_zoom():
    tiles = default_tiles()
    for density in (DENSITY, 2 * DENSITY):
        dev, ratios = count_deviation(tiles, density, zooms=(1.0, 1.7, 2.9, 4.6, 8.0), size=(240, 180))
        assert dev <= 10.0, ratios
    # too shallow a hierarchy runs out of points when zoomed in: the measurement sees it
    dev, _ = count_deviation(tiles, 2 * DENSITY, depth=0, zooms=(1.0, 8.0), size=(240, 180))
    assert dev > 50.0


def test_blue_noise_nearest_neighbours_beat_random_points():
    size = (240, 180)
    margin = 3.0 / np.sqrt(DENSITY)
    ours = nn_stats(screen_points(default_tiles(), 2.3, size, DENSITY), size, margin)
    rand = random_nn(DENSITY, size)
    assert ours.count > 100
    assert 0.9 < rand.nn_ratio < 1.1 and 0.45 < rand.nn_cv < 0.6, rand
    assert ours.nn_ratio > 1.45 and ours.nn_cv < 0.2, ours


def test_walk_culls_faces_outside_the_view_and_follows_density():
    tiles = default_tiles()
    view, _ = frontal(1.0, (160, 120))
    behind = Face((0.0, 0.0, 0.0), (1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (500.0, 900.0), (-50.0, 50.0), 3, 2)
    assert len(walk_face(tiles, behind, view.mvp, (160, 120), DENSITY)) == 0
    one = len(screen_points(tiles, 1.0, (160, 120), DENSITY))
    two = len(screen_points(tiles, 1.0, (160, 120), 2 * DENSITY))
    assert abs(two / one - 2.0) < 0.2, (one, two)
    ms, stats = walk_ms(tiles, DENSITY, size=(440, 360), repeat=3)
    assert stats.emitted > 0 and ms < 50.0


def test_trade_rows_have_the_fields_bench_reads():
    rows = trade_rows(quick=True, gpu=False)  # the GPU column: tests/test_slices.py
    assert {(r["density"], r["depth"]) for r in rows} >= {(DENSITY, 6)}
    for r in rows:
        assert set(r) >= {"density", "depth", "count_dev_pct", "nn_cv", "cpu_ms", "gpu_ms", "lost_dots"}
        assert r["cpu_ms"] > 0 and 0 < r["nn_cv"] < 0.3 and r["lost_dots"] == 0
    deep = [r for r in rows if r["depth"] == 6]
    assert all(r["count_dev_pct"] <= 10.0 for r in deep), deep
