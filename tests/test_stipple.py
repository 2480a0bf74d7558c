"""Recursive Wang tiles and the tile walk (CPU): determinism, Wang edges, density under zoom,
blue-noise statistics against random points, frustum culling, the trade table."""

from __future__ import annotations

import numpy as np

from renderers.stipple import default_tiles, generate
from renderers.stipple.measure import count_deviation, frontal, nn_stats, random_nn, screen_points, walk_ms
from renderers.stipple.tiles import DEFAULT_POINTS, SEED, package_path, tile_colors
from renderers.stipple.trade import trade_rows
from renderers.stipple.walk import Face, root_tiles, walk_face

DENSITY = 0.012


def test_generator_is_deterministic_and_made_the_committed_set():
    small = generate(n_points=12)
    again = generate(n_points=12)
    assert np.array_equal(small.points, again.points) and np.array_equal(small.children, again.children)
    assert not np.array_equal(generate(n_points=12, seed=SEED + 1).points, small.points)
    committed = default_tiles()
    assert committed.points.shape == (16, DEFAULT_POINTS, 2) and committed.seed == SEED
    # points are made rank by rank from one random stream: the first 12 ranks are the small set's
    np.testing.assert_allclose(committed.points[:, :12], small.points, atol=1e-7)
    np.testing.assert_array_equal(committed.children, small.children)
    assert package_path().stat().st_size < 100_000
    assert np.all((committed.points >= 0) & (committed.points < 1))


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
        assert set(r) >= {"density", "depth", "count_dev_pct", "nn_cv", "cpu_ms", "gpu_ms"}
        assert r["cpu_ms"] > 0 and 0 < r["nn_cv"] < 0.3
    deep = [r for r in rows if r["depth"] == 6]
    assert all(r["count_dev_pct"] <= 10.0 for r in deep), deep
