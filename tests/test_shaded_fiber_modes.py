"""The shaded renderer honours ``[style] fibers`` and ``clip`` as the illustrative one does: end
dots (lit spheres of ``endpoint_mm``) where ``FiberSet.ends`` places them, the same selection
rules, a big set's subset dots snapped as the whole set's, and the clipped pieces instead of the
whole selected streamlines; checked pixel by pixel on llvmpipe."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from render_rig import fiber, gl_context, projection, scene
from test_fiber_render import SIZE, ink, line_x, pixel, plane

from renderers.base import FiberSet, FrameState, RenderStyle
from renderers.fiber_draws import end_dots
from renderers.frame import OffscreenFrame
from renderers.illustrative import IllustrativeRenderer
from renderers.illustrative.fibers import FiberStyle
from renderers.shaded import ShadedRenderer
from renderers.view import View
from touchframe.fibers.tractogram import Tractogram

pytestmark = pytest.mark.gl
gl = pytest.fixture(scope="module", name="gl")(gl_context)

DOT_MM = 6.0
LINES = [line_x(20.0, 0.0, half=30.0), line_x(-20.0, 0.0, half=30.0)]
PLACED = np.array([[-30.0, 32.0, 0.0], [30.0, 32.0, 0.0], [-30.0, -8.0, 0.0], [30.0, -8.0, 0.0]])
"""Where the scene placed the four ends: 12 mm off the line ends (as a snap onto a surface would)."""


def shaded(gl, s, state=None, renderer=None):
    r = renderer or ShadedRenderer()
    r.prepare(gl, s)
    image = OffscreenFrame(gl).render(r, projection(), (SIZE, SIZE), 1, state=state)
    return image, r


def red(image) -> np.ndarray:
    """The red set's pixels: lit red (lines, dots) against white paper and a gray surface."""
    rgb = image.astype(int)
    return (rgb[..., 0] > rgb[..., 1] + 60) & (rgb[..., 0] > rgb[..., 2] + 60)


def dots_scene(mode: str, ends=PLACED, surfaces=()):
    fibers = replace(fiber(LINES), mode=mode, ends=None if ends is None else np.asarray(ends))
    return replace(scene(surfaces, [fibers]), style=RenderStyle(endpoint_mm=DOT_MM))


def radius_px() -> float:
    view = View.from_projection(projection(), SIZE, SIZE)
    a, b = view.world_to_pixel(np.array([[0.0, 0.0, 0.0], [DOT_MM, 0.0, 0.0]]))
    return float(np.linalg.norm(b - a))


def window(mask: np.ndarray, xy, reach: int) -> np.ndarray:
    x, y = xy
    return mask[y - reach:y + reach + 1, x - reach:x + reach + 1]


def test_endpoints_draw_lit_dots_where_placed_and_no_lines(gl):
    rpx = radius_px()
    images = {}
    for mode in ("lines", "endpoints", "both"):
        images[mode], r = shaded(gl, dots_scene(mode))
        r.release()
    reach = int(np.ceil(rpx)) + 1
    middles = pixel([(0.0, 20.0, 0.0), (0.0, -20.0, 0.0)])
    for x, y in middles:
        assert red(images["lines"])[y - 1:y + 2, x].any() and red(images["both"])[y - 1:y + 2, x].any()
        assert not red(images["endpoints"])[y - 4:y + 5, x - 8:x + 9].any()  # no line between the dots
    for xy in pixel(PLACED):
        dot = window(red(images["endpoints"]), xy, reach)
        assert abs(dot.sum() - np.pi * rpx**2) <= 0.25 * np.pi * rpx**2, (dot.sum(), rpx)
        assert window(red(images["both"]), xy, reach).sum() >= 0.9 * dot.sum()
        assert not window(red(images["lines"]), xy, reach).any()  # 12 mm off the line: no dot
        x, y = xy  # lit: bright in the middle, darker towards the rim (a headlight on a sphere)
        centre, rim = images["endpoints"][y, x, 0], images["endpoints"][y, x + int(0.8 * rpx), 0]
        assert int(centre) > int(rim) + 30, (centre, rim)
    assert red(images["endpoints"]).sum() <= 4 * 1.25 * np.pi * rpx**2 + 4  # nothing else red


def test_without_placed_ends_the_dots_sit_on_the_end_points(gl):
    image, r = shaded(gl, dots_scene("endpoints", ends=None))
    rpx = radius_px()
    for xy in pixel([p for line in LINES for p in line]):
        assert window(red(image), xy, 1).all()
        assert window(red(image), xy, int(rpx) + 1).sum() > 0.7 * np.pi * rpx**2
    r.release()


def test_the_dots_are_where_the_illustrative_renderer_draws_them(gl):
    s = dots_scene("endpoints")
    image, r = shaded(gl, s)
    r.release()
    r = IllustrativeRenderer(fibers=FiberStyle(moving_tolerance_mm=None))
    r.prepare(gl, s)
    pen = OffscreenFrame(gl).render(r, projection(), (SIZE, SIZE), 1)
    r.release()
    reach = int(np.ceil(radius_px())) + 2
    for x, y in pixel(PLACED):
        centres = []
        for mask in (red(image), ink(pen)):
            rows, cols = np.nonzero(window(mask, (x, y), reach))
            assert len(rows) > 10
            centres.append((cols.mean(), rows.mean()))
        assert np.allclose(centres[0], centres[1], atol=0.75), centres


def test_only_the_selected_streamlines_dots_and_a_surface_in_front_hides_a_dot(gl):
    state = FrameState(selection_mode=True, selected={"fiber": np.array([True, False])})
    image, r = shaded(gl, dots_scene("endpoints"), state=state)
    r.release()
    (x0, y0), (x1, y1), (_, y2), _ = pixel(PLACED)
    reach = int(radius_px())
    assert window(red(image), (x0, y0), reach).sum() > 20 and window(red(image), (x1, y1), reach).sum() > 20
    assert not red(image)[y2 - 8:y2 + 9].any()  # the other streamline: no dot
    # on a surface (half sunk into it) a dot shows as a dome; 12 mm under it, nothing
    sunk = PLACED.copy()
    sunk[2:, 2] = -12.0
    image, r = shaded(gl, dots_scene("endpoints", ends=sunk, surfaces=[plane(z=0.0)]))
    r.release()
    assert window(red(image), (x0, y0), reach).sum() > 20 and window(red(image), (x1, y1), reach).sum() > 20
    assert not red(image)[y2 - 8:y2 + 9].any()


def test_a_scene_builds_only_what_its_mode_draws(gl):
    _, r = shaded(gl, dots_scene("lines"))
    assert [p.name for p in r.passes] == ["fibers"] and r._fibers[0].dots is None
    assert "shaded_ends.glsl" not in r._programs and not any(":ends" in e.name for e in r.memory())
    r.release()
    _, r = shaded(gl, dots_scene("endpoints"))
    assert [p.name for p in r.passes] == ["fiber_ends"] and r._fibers[0].lines is None
    assert "shaded_lines.glsl" not in r._programs
    assert [e.name for e in r.memory()] == ["fibers:fiber:ends", "fibers:fiber:ends:draws"]
    assert r.memory()[0].bytes == 4 * 12  # two points per streamline, float32
    r.release()
    _, r = shaded(gl, dots_scene("both"))
    assert [p.name for p in r.passes] == ["fibers", "fiber_ends"]
    r.release()


def test_clipped_pieces_replace_the_whole_selected_streamlines(gl):
    """``FrameState.clipped``: lines only inside the boxes; the dots stay the whole selected
    streamline's ends; the unselected streamline never; leaving selection mode: whole again."""
    from touchframe.fibers.clip_query import clip_compiled
    from touchframe.scene import Box

    s = replace(dots_scene("both", ends=None), style=RenderStyle(endpoint_mm=2.0))  # dots clear of x_out
    boxes = (Box((-15.0, 20.0, 0.0), (10.0, 20.0, 20.0)), Box((15.0, 20.0, 0.0), (10.0, 20.0, 20.0)))
    selected = np.array([True, False])
    (x_box, y_sel), (x_mid, _), (x_out, _), (x_end, _), (_, y_other) = pixel(
        [(15.0, 20.0, 0.0), (0.0, 20.0, 0.0), (-25.0, 20.0, 0.0), (-30.0, 20.0, 0.0), (0.0, -20.0, 0.0)])
    r = ShadedRenderer()

    def row(clipped=None, selection=True) -> np.ndarray:
        state = FrameState(selection_mode=selection, boxes=boxes, selected={"fiber": selected},
                           clipped=clipped)
        image, _ = shaded(gl, s, state=state, renderer=r)
        assert selection or red(image)[y_other - 1:y_other + 2].any()
        assert not selection or not red(image)[y_other - 6:y_other + 7].any()  # unselected: nothing
        return red(image)[y_sel - 1:y_sel + 2].any(axis=0)

    whole = row()
    assert whole[x_out] and whole[x_mid] and whole[x_box]
    inside, _ = clip_compiled(s.fibers[0].tractogram, selected, boxes, "inside")
    clipped = row({"fiber": inside})
    assert clipped[x_box] and not clipped[x_mid] and not clipped[x_out]  # pieces outside: absent
    assert clipped[x_end]  # ... but the selected streamline's end dot stays
    assert r._fibers[0].pieces is not None and r._fibers[0].pieces.tractogram is inside
    assert "fibers:fiber:pieces" in {e.name for e in r.memory()}
    assert np.array_equal(row({"fiber": inside}, selection=False)[x_mid - 2:x_mid + 3],
                          whole[x_mid - 2:x_mid + 3])  # not in selection mode: nothing is clipped
    nothing = row({"fiber": Tractogram(np.zeros((0, 3), np.float32), np.zeros(1, np.int64))})
    assert not nothing[x_mid] and not nothing[x_box] and nothing[x_end]  # no piece: only the dots
    again = row()
    assert np.array_equal(again, whole) and r._fibers[0].pieces is None
    r.release()


def _big_with_ends(n: int = 2500) -> tuple[FiberSet, np.ndarray]:
    """A set too big to draw whole whose ends the scene placed on two points only, A and B."""
    from touchframe.commands.bench.tractogram_synth import synthetic_tractogram

    big = synthetic_tractogram(n, seed=3, bounds=((-40, 40), (-40, 40), (-40, 40)))
    corners = np.array([[-30.0, 30.0, 0.0], [30.0, -30.0, 0.0]])
    return FiberSet("big", big, (1.0, 0.0, 0.0, 1.0), "endpoints", np.tile(corners, (n, 1))), corners


def test_a_big_sets_subset_dots_are_snapped_as_the_whole_sets(gl):
    """The display prefix and the selection of a big set draw their dots where ``FiberSet.ends``
    places them, in both renderers: here every end on A or B, so no dot anywhere else."""
    from touchframe.fibers import display_subset as display

    big, corners = _big_with_ends()
    assert not display.drawn_whole(big.tractogram)
    s = replace(scene(fibers=[big]), style=RenderStyle(endpoint_mm=DOT_MM))
    near = np.zeros((SIZE, SIZE), bool)
    reach = int(np.ceil(radius_px())) + 2
    for x, y in pixel(corners):
        near[y - reach:y + reach + 1, x - reach:x + reach + 1] = True
    mask = np.zeros(big.tractogram.n_streamlines, bool)
    r = ShadedRenderer()
    r.prepare(gl, s)
    d = r._fibers[0].display
    mask[d.order[-30:]] = True  # none of them in the display prefix
    pen = IllustrativeRenderer(fibers=FiberStyle(moving_tolerance_mm=None))
    pen.prepare(gl, s)
    frame = OffscreenFrame(gl)
    for state in (None, FrameState(selection_mode=True, selected={"big": mask})):
        lit = red(frame.render(r, projection(), (SIZE, SIZE), 1, state=state))
        inked = ink(frame.render(pen, projection(), (SIZE, SIZE), 1, state=state))
        for drawn in (lit, inked):
            assert drawn[near].sum() > 20 and not drawn[~near].any()
    f, b = r._fibers[0], pen.fiber_layer.sets[0]
    assert f.dots is not None and f.dots.tractogram.n_streamlines == 30 and b.ends is not None
    assert np.allclose(f.dots.tractogram.points, b.ends.tractogram.points)
    r.release()
    pen.release()


def test_end_dots_of_a_subset_are_the_sets_rows():
    t = Tractogram.from_arrays([np.full((3, 3), float(i)) for i in range(5)])
    placed = np.arange(30, dtype=np.float64).reshape(10, 3)
    s = FiberSet("f", t, mode="both", ends=placed)
    picked = np.array([3, 0])
    dots = end_dots(s, t.subset(picked), picked)
    assert np.array_equal(dots.offsets, [0, 2, 4])
    assert np.array_equal(dots.points, placed[[6, 7, 0, 1]])
    assert np.array_equal(end_dots(s).points, placed)
    bare = end_dots(replace(s, ends=None), t.subset(picked), picked)
    assert np.array_equal(bare.points[:, 0], [3.0, 3.0, 0.0, 0.0])


def test_the_sample_in_shaded_draws_its_dots_and_keeps_its_default_picture():
    import touchframe

    size = (160, 120)
    lines = touchframe.render("sample", size=size, renderer="shaded")
    assert np.array_equal(lines, touchframe.render("sample", size=size, renderer="shaded", fibers="lines"))
    ends = touchframe.render("sample", size=size, renderer="shaded", fibers="endpoints")
    both = touchframe.render("sample", size=size, renderer="shaded", fibers="both")
    assert np.mean(np.any(ends != lines, axis=2)) > 0.02 and not np.array_equal(both, ends)


def test_dots_tile_seamlessly(gl):
    """A dot cut by a tile edge is drawn in both tiles (its square is geometry, clipped per tile)."""
    s = dots_scene("both", surfaces=[plane(z=0.0)])
    r = ShadedRenderer()
    r.prepare(gl, s)
    frame = OffscreenFrame(gl)
    whole = frame.render(r, projection(), (SIZE, SIZE), 2)
    tiled = frame.render(r, projection(), (SIZE, SIZE), 2, max_tile=40)
    assert len(frame.last_plan.origins()) > 4
    assert (np.abs(tiled.astype(int) - whole.astype(int)).max(axis=2) > 0).sum() <= 5
    r.release()


def test_clip_through_the_api_in_shaded_keeps_the_lines_in_the_boxes():
    """The arcuate alone with two boxes (the partial-selection test's state): clipped, the shaded
    picture's fibers stay in the boxes' corner, which the illustrative picture shows (it draws the
    boxes' outlines); whole, they spread over the picture."""
    from test_partial_selection import ARCUATE, THROUGH, _state

    import touchframe

    size = (160, 120)
    camera = _state(True, THROUGH, ((-37.0, -20.0, 35.0), 14.0))
    outlines = (touchframe.render([ARCUATE], size=size, camera=camera, clip="inside") < 128).all(axis=2)
    rows, cols = np.nonzero(outlines)
    near = np.zeros(outlines.shape, bool)
    near[max(0, rows.min() - 3):rows.max() + 4, max(0, cols.min() - 3):cols.max() + 4] = True
    drawn = {mode: np.any(touchframe.render([ARCUATE], size=size, camera=camera, clip=mode,
                                            renderer="shaded") < 200, axis=2)
             for mode in ("none", "inside", "between")}
    assert (drawn["none"] & ~near).sum() > 300
    for mode in ("inside", "between"):
        assert drawn[mode].sum() > 100 and not (drawn[mode] & ~near).any(), mode
        assert drawn[mode].sum() < 0.5 * drawn["none"].sum()
