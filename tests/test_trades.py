"""The renderer trades (touchframe.commands.bench.render_trades) at tiny sizes: the tables have
their rows and the errors go the right way."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from render_rig import gl_context

from touchframe.commands.bench import render_trades as trades

pytestmark = pytest.mark.gl
gl = pytest.fixture(scope="module", name="gl")(gl_context)


def test_supersampling_error_does_not_grow_with_the_factor(gl):
    r = trades.trade_supersampling(gl, (48, 40), runs=1)
    assert [x["ssaa"] for x in r["rows"]] == [1, 2, 3, 4]
    errors = [x["error_edges"] for x in r["rows"]]
    assert all(b <= a + 1e-9 for a, b in itertools.pairwise(errors)), errors
    assert errors[-1] < errors[0]
    mb = [x["targets_mb"] for x in r["rows"]]
    assert mb == sorted(mb) and mb[0] > 0


def test_16_bit_positions_differ_from_the_32_bit_reference(gl):
    r = trades.trade_position_bits(gl, (96, 96), runs=1)
    rows = {x["bits"]: x for x in r["rows"]}
    assert list(rows) == ["32", "32 (again)", "16"]
    assert rows["32"]["differ_fraction"] == rows["32 (again)"]["differ_fraction"] == 0.0
    assert rows["16"]["differ_fraction"] > 0.05
    assert rows["16"]["jaggedness"] > rows["32"]["jaggedness"]
    # one RG32UI G-buffer either way (the 16-bit one only rounds the depth): precision, not memory
    assert rows["16"]["position_mb"] == rows["32"]["position_mb"] == pytest.approx(96 * 96 * 8 / 1e6)


def test_ssao_error_against_the_high_sample_estimator(gl):
    r = trades.trade_ssao_samples(gl, (48, 40), samples=(4, 16, 64), runs=1)
    assert [x["samples"] for x in r["rows"]] == [4, 16, 64, trades.REFERENCE_SAMPLES]
    errors = [x["error_mean"] for x in r["rows"]]
    assert errors[-1] == 0.0 and errors[0] > errors[2]
    assert "NOT ray-traced" in r["reference"]
    # against the ray-traced AO: an error that does not vanish (bias), and SSAO follows it
    ray = [x["ray_mae"] for x in r["rows"]]
    assert all(0.0 < e < 0.5 for e in ray), ray
    assert r["rows"][-1]["ray_correlation"] > 0.3, r["rows"][-1]
    assert "ray-traced" in r["ray_reference"]


def test_hatching_trade_has_every_distance_function(gl):
    from render_rig import projection, scene, sphere_mesh

    from renderers.illustrative.styles import DISTANCES

    r = trades.trade_hatching(gl, (64, 64), runs=1, scene=scene([sphere_mesh()]), projection=projection())
    expected = [(d, w) for d in DISTANCES for w in (0.0, 1.0)]
    assert [(x["distance"], x["wide_px"]) for x in r["rows"]] == expected
    assert all(0.0 < x["ink"] < 0.5 and x["hatching_ms"] > 0 for x in r["rows"])
    widened = {x["distance"]: x["ink"] for x in r["rows"] if x["wide_px"] == 1.0}
    thin = {x["distance"]: x["ink"] for x in r["rows"] if x["wide_px"] == 0.0}
    assert all(widened[d] >= thin[d] for d in DISTANCES), (widened, thin)


def test_a_16_bit_renderer_rounds_the_depth_in_the_same_target(gl):
    """``position_bits=16``: the one ``gb_texel`` target, its depths on float16's grid; 32 bits
    keep depths float16 cannot hold (the trade measures a difference, not a second target)."""
    from render_rig import projection, scene, sphere_mesh

    from renderers.frame import OffscreenFrame
    from renderers.illustrative import IllustrativeRenderer
    from renderers.illustrative.gbuffer import read_depth

    depths = {}
    for bits in (16, 32):
        r = IllustrativeRenderer(position_bits=bits)
        r.prepare(gl, scene([sphere_mesh()]))
        OffscreenFrame(gl).render(r, projection(), (64, 64), 1)
        assert {e.name for e in gl.targets.memory() if e.name.startswith("target:gb_texel")} == {
            "target:gb_texel"}
        depths[bits] = read_depth(gl, 64, 64)
        r.release()
        gl.targets.release()
    for bits, depth in depths.items():
        on = depth[depth > 0]
        on_half_grid = on == on.astype(np.float16).astype(np.float64)
        assert on.size and (on_half_grid.all() if bits == 16 else not on_half_grid.all()), bits
