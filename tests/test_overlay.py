"""Interaction overlays: geometry as numbers (no GL), then pixels on llvmpipe."""

from __future__ import annotations

import numpy as np
import pytest
from render_rig import gl_context, projection, scene
from rig import Rig

from renderers.base import FrameState
from renderers.frame import OffscreenFrame
from renderers.overlay import OverlayPainter
from renderers.overlay.shapes import (
    BOX_EDGES,
    PLANE_LINE_FRACTION,
    box_corners,
    box_face,
    edge_icon_center,
    frame_rect,
    icon_half_size,
    overlay_shapes,
    overlay_wanted,
    plane_line_segments,
    project,
    tessellate,
)
from renderers.png import to_bw
from renderers.shaded import ShadedRenderer
from renderers.view import View
from touchframe import quaternion as qt
from touchframe.camera import Camera
from touchframe.gestures.overlay import Overlay, PlaneLine
from touchframe.gestures.states import State
from touchframe.scene import Box

BORDER = (0.05, 0.1)
BOXES = (Box((-20.0, 0.0, 0.0), (20.0, 20.0, 20.0)), Box((25.0, 10.0, 5.0), (16.0, 24.0, 12.0)))
TURNED = Camera(qt.normalize((0.9, 0.3, 0.25, 0.1)))


def view_of(state: FrameState, size=(200, 100), camera=None) -> View:
    return View.from_projection(projection(camera, size[0] / size[1]), *size, state=state)


# -- geometry ---------------------------------------------------------------------------------------


def test_frame_rect_is_the_inner_edge_of_the_band():
    assert frame_rect(BORDER, (200, 100)) == pytest.approx((10.0, 10.0, 190.0, 90.0))
    assert frame_rect((0.025, 0.04), (1600, 900)) == pytest.approx((40.0, 36.0, 1560.0, 864.0))


def test_plane_lines_start_at_the_second_touch_along_their_direction():
    lines = (PlaneLine("x", 0.8, 0.3, True), PlaneLine("y", 0.0, 0.5, True), PlaneLine("z", 0.05, 0.0, False))
    segments = plane_line_segments(lines, (0.25, 0.5), (200, 100))
    assert [axis for axis, _, _ in segments] == ["x", "y"]  # disabled z omitted
    reach = PLANE_LINE_FRACTION * 100
    for (axis, a, b), line in zip(segments, lines, strict=False):
        assert axis == line.axis
        assert (a + b) / 2 == pytest.approx((50.0, 50.0))  # through the second finger
        assert b - a == pytest.approx(2 * reach * np.array([line.du, -line.dv]))  # y down on screen


def test_plane_lines_from_the_gesture_machine():
    rig = Rig()
    rig.down(1, 0.5, 0.01)  # top edge
    rig.down(2, 0.6, 0.55)  # inside: PlaneChoose
    assert rig.state is State.PlaneChoose
    ov = rig.machine.overlay()
    segments = plane_line_segments(ov.plane_lines, ov.plane_origin, (1600, 900))
    assert [a for a, _, _ in segments] == [p.axis for p in ov.plane_lines if p.enabled] == ["x", "y"]
    shapes = overlay_shapes(view_of(FrameState(overlay=ov), (160, 90)))
    assert shapes and ov.border == pytest.approx((50 / 1600, 50 / 900))


def test_box_edges_and_faces():
    assert len(set(BOX_EDGES)) == 12
    assert all(bin(i ^ j).count("1") == 1 for i, j in BOX_EDGES)
    corners = box_corners(BOXES[1])
    assert corners.min(axis=0) == pytest.approx((17.0, -2.0, -1.0))
    assert corners.max(axis=0) == pytest.approx((33.0, 22.0, 11.0))
    for axis in range(3):
        for sign in (-1, 1):
            face = corners[list(box_face(axis, sign))]
            assert np.all(face[:, axis] == (corners[:, axis].max() if sign > 0 else corners[:, axis].min()))
            # in order around the face: consecutive corners share an edge
            idx = box_face(axis, sign)
            assert all(bin(idx[k] ^ idx[(k + 1) % 4]).count("1") == 1 for k in range(4))


def test_overlay_is_wanted_only_with_hints_or_shown_boxes():
    assert not overlay_wanted(view_of(FrameState()))
    assert not overlay_wanted(view_of(FrameState(boxes=BOXES)))  # boxes, not in selection mode
    assert overlay_wanted(view_of(FrameState(boxes=BOXES, selection_mode=True)))
    assert overlay_wanted(view_of(FrameState(overlay=Overlay("Idle", BORDER))))
    grabbed = FrameState(boxes=BOXES, overlay=Overlay("BoxDrag", BORDER, lit_face=(0, 2, 1)))
    fills = overlay_shapes(view_of(grabbed)).fills
    assert len(fills) == 1 and len(fills[0].triangles) == 6  # the lit face, two triangles


def test_tessellated_segment_covers_its_width_plus_the_ramp():
    from renderers.overlay.shapes import Shapes, Stroke

    v = tessellate(Shapes([Stroke(np.array([(10.0, 20.0), (50.0, 20.0)]), 2.0, (0, 0, 0, 1))], []))
    assert v.shape == (6, 8)
    assert v[:, 0].min() == pytest.approx(9.0) and v[:, 0].max() == pytest.approx(51.0)  # square caps
    assert v[:, 1].min() == pytest.approx(18.0) and v[:, 1].max() == pytest.approx(22.0)  # 1 + 1 px ramp
    assert set(np.abs(v[:, 6])) == {2.0} and set(v[:, 7]) == {1.0}


def test_boxes_project_with_the_view_and_crop():
    full = view_of(FrameState(boxes=BOXES, selection_mode=True), (200, 100), TURNED)
    tile = full.crop(60, 30, 80, 50)
    a, ok_a = project(full, box_corners(BOXES[0]))
    b, ok_b = project(tile, box_corners(BOXES[0]))
    assert ok_a.all() and ok_b.all()
    assert np.abs(a - b).max() < 1e-6  # whole-image pixels from a tile as well
    assert tile.origin_px == (60, 30) and tile.image_size == (200, 100)


# -- pixels ---------------------------------------------------------------------------------------

gl = pytest.fixture(scope="module", name="gl")(gl_context)


def paint(gl, state: FrameState, size=(200, 100), camera=None):
    """The overlay alone on white paper, (H, W, 3) uint8 top row first."""
    ctx = gl.ctx
    fbo = ctx.simple_framebuffer(size)
    fbo.use()
    fbo.clear(1.0, 1.0, 1.0, 1.0)
    painter = OverlayPainter(gl)
    painter.draw(view_of(state, size, camera), fbo)
    data = np.frombuffer(fbo.read(components=3, alignment=1), np.uint8).reshape(size[1], size[0], 3)[::-1]
    memory = painter.memory()
    painter.release()
    fbo.release()
    return data.copy(), memory


def dark(image) -> np.ndarray:
    return image.min(axis=2) < 200


@pytest.mark.gl
def test_border_is_inked_and_the_centre_untouched(gl):
    image, memory = paint(gl, FrameState(overlay=Overlay("Idle", BORDER)))
    ink = dark(image)
    # inner edge at x = 10, 190 and y = 10, 90 (pixel rows/columns either side of the line)
    assert ink[50, 9:11].any() and ink[50, 189:191].any()
    assert ink[9:11, 100].any() and ink[89:91, 100].any()
    assert np.all(image[15:85, 15:185] == 255)  # the picture inside stays clean
    assert not ink[50, 0:8].any()  # band itself: only the corner ticks
    assert ink[0:9, 9:11].any(axis=1).all() and ink[9:11, 0:9].any(axis=0).all()  # corner ticks
    assert [e.name for e in memory] == ["overlay:vertices"]
    white = to_bw(image)  # a 1-bit print keeps the frame: the line sits on whole pixels
    assert not white[50, 10] and not white[10, 100] and not white[50, 190] and white[50, 12]


@pytest.mark.gl
def test_nothing_to_draw_allocates_nothing(gl):
    image, memory = paint(gl, FrameState(boxes=BOXES))
    assert memory == [] and np.all(image == 255)


@pytest.mark.gl
@pytest.mark.parametrize(("edge", "kind", "x", "y"), [("top", "translate", 0.3, 0.02),
                                                      ("left", "rotate", 0.01, 0.6),
                                                      ("bottom", "undecided", 0.7, 0.99)])
def test_edge_icon_appears_near_the_touch(gl, edge, kind, x, y):
    image, _ = paint(gl, FrameState(overlay=Overlay("Border", BORDER, (edge, kind, x, y))))
    plain, _ = paint(gl, FrameState(overlay=Overlay("Border", BORDER)))
    extra = np.argwhere(np.any(image != plain, axis=2))  # (row, col) the icon changed
    c = edge_icon_center(edge, x, y, BORDER, (200, 100))
    half = icon_half_size(BORDER, (200, 100))
    assert len(extra) > 20
    centre = extra.mean(axis=0)[::-1]
    assert np.abs(centre - c).max() < half
    assert np.abs(extra[:, ::-1] - c).max() < 2.5 * half  # all of it near the touch
    accent = image[..., 2].astype(int) - image[..., 0] > 60
    assert accent.any() == (kind != "undecided")  # a decided gesture is drawn in the accent colour


@pytest.mark.gl
def test_box_wireframe_corners_are_inked(gl):
    state = FrameState(boxes=BOXES, selection_mode=True)
    image, _ = paint(gl, state, (200, 100), TURNED)
    px, ok = project(view_of(state, (200, 100), TURNED), np.vstack([box_corners(b) for b in BOXES]))
    assert ok.all()
    for x, y in px:
        i, j = int(y), int(x)
        assert dark(image[i - 1:i + 2, j - 1:j + 2]).any(), (x, y)
    assert dark(image).mean() < 0.2  # lines, not filled boxes


@pytest.mark.gl
def test_frame_draws_overlay_at_image_resolution_on_every_tile(gl):
    renderer = ShadedRenderer()
    renderer.prepare(gl, scene())
    frame = OffscreenFrame(gl)
    proj = projection(TURNED, 2.0)
    plain = frame.render(renderer, proj, (200, 100))
    assert frame._painter is None and frame.memory() == []  # no hints: no painter at all
    ov = Overlay("PlaneChoose", BORDER, ("top", "undecided", 0.4, 0.02),
                 plane_lines=(PlaneLine("x", 0.9, 0.1, True), PlaneLine("y", 0.1, 0.7, True),
                              PlaneLine("z", 0.0, 0.1, False)), plane_origin=(0.55, 0.5), chosen_plane="y")
    state = FrameState(boxes=BOXES, selection_mode=True, overlay=ov)
    one = frame.render(renderer, proj, (200, 100), 1, state=state)
    two = frame.render(renderer, proj, (200, 100), 2, state=state)  # drawn after the resolve
    tiled = frame.render(renderer, proj, (200, 100), 1, max_tile=64, state=state)
    assert frame.last_plan is not None and len(frame.last_plan.origins()) > 4
    assert np.all(plain == 255) and dark(one).sum() > 300
    assert np.array_equal(one, two)  # paper under it: the same image-resolution lines
    assert np.abs(one.astype(int) - tiled).max() <= 2  # seams continue (float32 rounding only)
    assert [e.name for e in frame.memory()] == ["overlay:vertices"]
    assert np.array_equal(frame.render(renderer, proj, (200, 100), 1, state=state, overlays=False), plain)
    frame.release()
    renderer.release()


@pytest.mark.gl
def test_plane_lines_are_drawn_from_the_second_touch(gl):
    lines = (PlaneLine("x", 0.9, 0.3, True), PlaneLine("y", -0.2, 0.8, True),
             PlaneLine("z", 0.0, -0.9, False))
    ov = Overlay("PlaneChoose", BORDER, plane_lines=lines, plane_origin=(0.5, 0.5), chosen_plane="x")
    image, _ = paint(gl, FrameState(overlay=ov), (200, 200))
    ink = dark(image)
    segments = plane_line_segments(lines, (0.5, 0.5), (200, 200))
    assert [axis for axis, _, _ in segments] == ["x", "y"]
    for axis, a, b in segments:
        for t in (0.15, 0.35, 0.65, 0.85):
            x, y = a + t * (b - a)
            assert ink[int(y) - 1:int(y) + 2, int(x) - 1:int(x) + 2].any(), (axis, t)
    # the disabled z line (straight down from the finger) is not drawn
    assert not ink[130:160, 97:104].any()
    accent = image[..., 2].astype(int) - image[..., 0] > 60
    x, y = 100 + 0.5 * 0.9 * 40, 100 - 0.5 * 0.3 * 40
    assert accent[int(y) - 1:int(y) + 2, int(x) - 1:int(x) + 2].any()  # the chosen one stands out
