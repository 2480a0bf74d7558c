"""Fibers in the illustrative renderer (llvmpipe, small images): depth-dependent halos,
thinning of the context's strokes, selection mode, the moving level, end points, and nothing
allocated for fibers when the scene has none."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from render_rig import fiber, gl_context, projection, scene, sphere_mesh

from renderers.base import FrameState, TriangleMesh
from renderers.fiber_draws import draw_commands
from renderers.frame import OffscreenFrame
from renderers.gl import memory_report
from renderers.illustrative import IllustrativeRenderer
from renderers.illustrative.fibers import FiberStyle
from renderers.passes import targets_of
from renderers.view import View
from touchframe.console import UserError

pytestmark = pytest.mark.gl
gl = pytest.fixture(scope="module", name="gl")(gl_context)

SIZE = 128
STYLE = FiberStyle(line_px=2.0, halo_px=3.0, moving_tolerance_mm=None)


def render(gl, s, renderer=None, state=None, size=SIZE, ssaa=1):
    renderer = renderer or IllustrativeRenderer(fibers=STYLE)
    renderer.prepare(gl, s)
    image = OffscreenFrame(gl).render(renderer, projection(), (size, size), ssaa, state=state)
    return image, renderer


def pixel(points, size=SIZE) -> np.ndarray:
    """(N, 2) integer pixel (column, row) of world points in the SIZE x SIZE image."""
    view = View.from_projection(projection(), size, size)
    return np.floor(view.world_to_pixel(np.asarray(points, np.float64))).astype(int)


def ink(image) -> np.ndarray:
    return np.all(image < 128, axis=2)


def line_x(y_mm, z_mm, half=40.0):
    return [(-half, y_mm, z_mm), (half, y_mm, z_mm)]


def line_y(x_mm, z_mm, half=40.0):
    return [(x_mm, -half, z_mm), (x_mm, half, z_mm)]


def test_crossing_in_front_cuts_a_paper_gap_into_the_far_fiber(gl):
    # near: along x at z = +20 (towards the eye); far: along y at z = -10, 30 mm behind
    image, r = render(gl, scene(fibers=[fiber([line_x(0, 20), line_y(0, -10)])]))
    (cx, cy), = pixel([(0, 0, -10)])
    (_, near_row), = pixel([(0, 0, 20)])
    column = ink(image)[:, cx]
    assert ink(image)[near_row, cx - 12:cx + 13].all()            # the near core runs through
    # the far fiber's column: ink far from the crossing, paper within the halo around the near core
    assert column[cy - 20:cy - 8].all() and column[cy + 8:cy + 20].all()
    gap = np.flatnonzero(~column[cy - 8:cy + 9]) + cy - 8
    assert len(gap) >= 4 and set(range(near_row - 3, near_row - 1)) <= set(gap) and \
        set(range(near_row + 2, near_row + 4)) <= set(gap), gap
    assert [p.name for p in r.passes] == ["fibers", "fibers_paper"]
    r.release()


@pytest.mark.parametrize("behind_mm, kept", [(0.0, True), (30.0, False)])
def test_no_halo_between_parallel_fibers_at_the_same_depth(gl, behind_mm, kept):
    # two fibers 2 mm apart (about 3 px: inside each other's halo); same depth: both cores stay
    # whole (a bundle reads as a bundle); 30 mm apart in depth: the near halo hides the far core
    image, r = render(gl, scene(fibers=[fiber([line_x(0, 0), line_x(2.0, -behind_mm)])]))
    (x0, row0), (x1, _) = pixel([(-25, 0, 0), (25, 0, 0)])
    (_, row1), = pixel([(0, 2.0, -behind_mm)])
    assert abs(row1 - row0) >= 2
    assert ink(image)[row0, x0:x1].all()
    far_core = ink(image)[row1, x0:x1]
    if kept:
        assert far_core.all()
    else:
        assert not far_core.any()
    r.release()


def plane(z=0.0, half=150.0) -> TriangleMesh:
    c = np.array([(-half, -half, z), (half, -half, z), (half, half, z), (-half, half, z)], np.float64)
    return TriangleMesh("plane", c[[0, 1, 2, 0, 2, 3]], np.tile((0.0, 0.0, 1.0), (6, 1)))


def band(image, y, reach):
    """Ink in the rows whose centres lie within ``reach`` px of the line at continuous row ``y``
    but outside the core (1 px either side), columns 20..108."""
    rows = [r for r in range(SIZE) if 1.0 < abs(r + 0.5 - y) <= reach]
    return ink(image)[rows, 20:108]


def test_hatching_vanishes_around_a_fiber_on_a_hatched_surface(gl):
    surface = plane()
    bare, r0 = render(gl, scene([surface]))
    r0.release()
    image, r = render(gl, scene([surface], [fiber([line_x(0, 1.0, half=60.0)])]))
    view = View.from_projection(projection(), SIZE, SIZE)
    y = float(view.world_to_pixel(np.array([(0.0, 0.0, 1.0)]))[0, 1])
    row = int(y)
    reach = 1 + 3 + 2 - 0.5              # core half + halo + the 5x5 window's reach, to pixel centres
    assert band(bare, y, reach).sum() > 20     # strokes there without the fiber ...
    assert not band(image, y, reach).any()     # ... none around it
    assert ink(image)[row, 20:108].all()       # the fiber itself
    far = ink(image)[row + 14:row + 40, 20:108]
    assert far.mean() > 0.5 * ink(bare)[row + 14:row + 40, 20:108].mean() > 0  # hatching elsewhere
    # gray mode: the strokes stay, in gray
    r.fibers = replace(STYLE, context="gray")
    gray = OffscreenFrame(gl).render(r, projection(), (SIZE, SIZE), 1)
    rows = [r_ for r_ in range(SIZE) if 4.0 < abs(r_ + 0.5 - y) <= reach]
    near = gray[rows, 20:108, 0]
    assert ((near > 40) & (near < 220)).sum() > 10 and not (near < 40).any()
    r.release()


def test_fibers_inside_a_surface_are_hidden(gl):
    image, r = render(gl, scene([sphere_mesh(radius=30)], [fiber([line_x(0, 0, half=10)])]))
    blank, r0 = render(gl, scene([sphere_mesh(radius=30)]))
    assert np.array_equal(image, blank)
    r.release()
    r0.release()


def test_selection_mode_draws_only_the_selected_streamlines(gl):
    ys = (-20.0, 0.0, 20.0)
    s = scene(fibers=[fiber([line_x(y, 0) for y in ys], name="cst")])
    rows = [int(p[1]) for p in pixel([(0, y, 0) for y in ys])]
    r = IllustrativeRenderer(fibers=STYLE)
    r.prepare(gl, s)
    frame = OffscreenFrame(gl)
    for mask in ([True, False, True], [False, True, False], [False, False, False]):
        state = FrameState(selection_mode=True, selected={"cst": np.array(mask)})
        image = frame.render(r, projection(), (SIZE, SIZE), 1, state=state)
        drawn = [bool(ink(image)[row, 40:88].all()) for row in rows]
        empty = [not ink(image)[row, 40:88].any() for row in rows]
        assert drawn == mask and empty == [not m for m in mask], mask
    vbo = r.fiber_layer.sets[0].full.vbo
    image = frame.render(r, projection(), (SIZE, SIZE), 1)  # not in selection mode: all
    assert all(ink(image)[row, 40:88].all() for row in rows)
    assert r.fiber_layer.sets[0].full.vbo is vbo                # points uploaded once
    with pytest.raises(Exception, match="2 entries"):
        frame.render(r, projection(), (SIZE, SIZE), 1,
                     state=FrameState(selection_mode=True, selected={"cst": np.ones(2, bool)}))
    r.release()


def test_selection_in_the_shaded_renderer(gl):
    from renderers.shaded.renderer import ShadedRenderer

    ys = (-20.0, 0.0, 20.0)
    s = scene(fibers=[fiber([line_x(y, 0) for y in ys], name="cst")])
    rows = [int(p[1]) for p in pixel([(0, y, 0) for y in ys])]
    r = ShadedRenderer()
    r.prepare(gl, s)
    state = FrameState(selection_mode=True, selected={"cst": np.array([False, True, True])})
    image = OffscreenFrame(gl).render(r, projection(), (SIZE, SIZE), 1, state=state)
    red = (image[:, :, 0] > 128) & (image[:, :, 1] < 100)
    assert [bool(red[row - 1:row + 2, 40:88].any(axis=0).all()) for row in rows] == [False, True, True]
    assert not red[rows[0] - 1:rows[0] + 2].any()
    r.release()


def test_widths_are_live_uniforms(gl):
    s = scene(fibers=[fiber([line_x(0, 0)])])
    image, r = render(gl, s)
    (cx, _), = pixel([(0, 0, 0)])
    thin = int(ink(image)[:, cx].sum())
    vbo = r.fiber_layer.sets[0].full.vbo
    r.fibers = replace(STYLE, line_px=6.0)
    thick = int(ink(OffscreenFrame(gl).render(r, projection(), (SIZE, SIZE), 1))[:, cx].sum())
    assert thin in (2, 3) and thick in (6, 7), (thin, thick)
    assert r.fiber_layer.sets[0].full.vbo is vbo
    r.release()


def test_moving_draws_the_simplified_level(gl):
    t = np.linspace(0.0, np.pi, 400)
    arc = np.stack([40 * np.cos(t), 40 * np.sin(t) - 20, 0 * t], axis=1)
    style = replace(STYLE, moving_tolerance_mm=0.5)
    image, r = render(gl, scene(fibers=[fiber([arc])]), IllustrativeRenderer(fibers=style))
    b = r.fiber_layer.sets[0]
    assert b.moving is not None and b.moving.tractogram.n_points < 40 < b.full.tractogram.n_points
    moving = OffscreenFrame(gl).render(r, projection(), (SIZE, SIZE), 1, state=FrameState(moving=True))
    assert b.moving.draws.count == 1
    differ = np.count_nonzero(ink(image) != ink(moving))
    assert 0 < differ < 0.2 * ink(image).sum()   # a slightly different polyline (0.5 mm ~ 0.7 px)
    names = [e.name for e in r.memory()]
    assert "fibers:fiber:moving" in names
    r.release()


def test_end_points_as_dots(gl):
    s = scene([plane(z=-5.0)], [fiber([line_x(0, -8.0, half=30.0)])])  # 3 mm under the surface
    style = replace(STYLE, endpoints=True, endpoint_px=4.0)
    image, r = render(gl, s, IllustrativeRenderer(fibers=style))
    ends = pixel([(-30, 0, -8.0), (30, 0, -8.0)])
    for x, y in ends:
        assert ink(image)[y - 2:y + 3, x - 2:x + 3].all()
    (cx, cy), = pixel([(0, 0, -8.0)])
    assert not ink(image)[cy - 1:cy + 2, cx - 6:cx + 6].all()      # the fiber itself is hidden
    r.release()


def test_nothing_for_fibers_without_fibers(gl):
    gl.targets.release()
    _, r = render(gl, scene([sphere_mesh()]))
    names = [e.name for e in memory_report(gl, r)]
    assert not any("fiber" in n for n in names)
    assert "fibers" not in [p.name for p in r.passes] and "fiber_color" not in targets_of(r.passes)
    assert not any("fibers" in str(k[0]) for k in r.pass_context.compiled())
    r.release()


def test_draw_commands():
    offsets = np.array([0, 3, 4, 9])
    c = draw_commands(offsets, np.array([True, False, True]))
    assert c.tolist() == [[3, 1, 0, 0, 0], [5, 1, 4, 0, 0]]
    assert draw_commands(offsets, None)[:, 0].tolist() == [3, 1, 5]


def ball(radius=30.0, n=32, voxel=2.0):
    from renderers.base import VolumeSurface

    ax = (np.arange(n) - (n - 1) / 2) * voxel
    x, y, z = np.meshgrid(ax, ax, ax, indexing="ij")
    affine = np.eye(4)
    affine[:3, :3] *= voxel
    affine[:3, 3] = -(n - 1) / 2 * voxel
    return VolumeSurface("ball", (radius - np.sqrt(x**2 + y**2 + z**2)).astype(np.float32), affine, 0.0)


def test_fibers_show_in_the_cut_octant(gl):
    # a fiber inside a ball, in the octant the planes through the centre cut away (eye side)
    s = scene([ball()], [fiber([[(4, 12, 8), (26, 12, 8)]])])
    closed, r = render(gl, s)
    cut = OffscreenFrame(gl).render(r, projection(), (SIZE, SIZE), 1,
                                    state=FrameState(planes=(0.0, 0.0, 0.0)))
    (x0, y0), (x1, _) = pixel([(6, 12, 8), (24, 12, 8)])
    assert ink(cut)[y0, x0:x1].all()
    assert ink(closed)[y0, x0:x1].mean() < 0.5       # hidden: only the odd hatching stroke there
    r.release()


def test_trade_rows_tiny(gl):
    from touchframe.commands.bench.fiber_trade import trade_rows

    rows = trade_rows(gl, tolerances=(0.0, 0.5), n_streamlines=100, size=(64, 48), runs=1)
    assert [r["tolerance_mm"] for r in rows] == [0.0, 0.5]
    assert rows[1]["vertices"] < rows[0]["vertices"] and rows[0]["max_error_mm"] == 0.0
    assert 0 < rows[1]["max_error_mm"] <= 0.5 and all(r["ms_per_frame"] > 0 for r in rows)


def test_bench_render_rejects_negative_fibers():
    import argparse

    from touchframe.commands.bench.render import run as run_bench_render

    args = argparse.Namespace(size="160x120", ssaa=1, renderer=None, runs=1, json=True, fibers=-5, full=False)
    with pytest.raises(UserError, match="--fibers"):
        run_bench_render(args)


def test_fiber_targets_have_the_bytes_the_scene_needs_and_the_block_coverage_is_exact(gl):
    """Gray fibers: ``fiber_ink`` (RG8); a coloured set: ``fiber_color`` (RGBA8); either with
    ``fiber_near``, one byte per 6x6 px block holding the block's covered fraction (what the
    thinning reads), at ssaa 1 and 2; all of it in the memory report."""
    lines = [line_x(0, 1.0, half=60.0), line_y(10.0, 1.0, half=60.0)]
    for style, coloured, name, channels in ((STYLE, False, "fiber_ink", 2),  # black ink
                                            (replace(STYLE, bw=False), True, "fiber_color", 4)):  # red
        for ssaa in (1, 2):
            gl.targets.release()
            s = scene([plane()], [fiber(lines)])
            image, r = render(gl, s, IllustrativeRenderer(fibers=style), ssaa=ssaa)
            rows = {e.name: e.bytes for e in memory_report(gl, r)}
            other = "fiber_color" if name == "fiber_ink" else "fiber_ink"
            assert {name, "fiber_near"} <= set(targets_of(r.passes)) and f"target:{other}" not in rows
            side = SIZE * ssaa
            blocks = -(-SIZE // 6)
            assert rows[f"target:{name}"] == channels * side * side
            assert rows["target:fiber_near"] == blocks * blocks
            raw = np.frombuffer(gl.targets.get(name).read(alignment=1), np.uint8)
            raw = raw.reshape(side, side, channels)
            covered = raw[..., 1 if channels == 2 else 3] > 127
            pad = np.zeros((blocks * 6 * ssaa, blocks * 6 * ssaa), bool)
            pad[:side, :side] = covered
            pad[side:, :side] = covered[-1:, :]  # the edge texels repeat (clamped taps)
            pad[:, side:] = pad[:, side - 1:side]
            expect = pad.reshape(blocks, 6 * ssaa, blocks, 6 * ssaa).mean(axis=(1, 3))
            near = np.frombuffer(gl.targets.get("fiber_near").read(alignment=1), np.uint8)
            near = near.reshape(blocks, blocks) / 255.0
            assert covered.any() and np.abs(near - expect).max() <= 1.5 / 255, np.abs(near - expect).max()
            row = int(pixel([(0.0, 0.0, 1.0)])[0, 1])
            core = image[row, 30:100].astype(int)
            if coloured:  # the set's red, not ink
                assert np.all(core[:, 0] > 200) and np.all(core[:, 1] < 60), core[:3]
            else:
                assert np.all(core < 60)
            r.release()
