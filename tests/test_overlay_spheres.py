"""Sphere regions in the overlay: their exact silhouettes as numbers, then pixels on llvmpipe."""

from __future__ import annotations

import math

import numpy as np
import pytest
from render_rig import gl_context, projection
from rig import ASPECT, Rig

from renderers.base import FrameState
from renderers.overlay import OverlayPainter
from renderers.overlay.shapes import (
    ACCENT,
    LIT,
    eye_position,
    overlay_shapes,
    overlay_wanted,
    project,
    sphere_outline,
)
from renderers.view import View
from touchframe import quaternion as qt
from touchframe.camera import Camera
from touchframe.gestures.overlay import Overlay
from touchframe.gestures.states import State
from touchframe.scene import Box, Scene, Sphere

BORDER = (0.05, 0.1)
SPHERES = (Sphere((-20.0, 0.0, 0.0), 10.0), Sphere((25.0, 10.0, 5.0), 6.0))
BOXES = (Box((-20.0, 0.0, 0.0), (20.0, 20.0, 20.0)),)
TURNED = Camera(qt.normalize((0.9, 0.3, 0.25, 0.1)), (5.0, -3.0), 1.4)


def view_of(state: FrameState, size=(200, 100), camera=None) -> View:
    return View.from_projection(projection(camera, size[0] / size[1]), *size, state=state)


def spheres_state(**kw) -> FrameState:
    return FrameState(boxes=BOXES, spheres=SPHERES, selection="spheres", **kw)


def test_outline_on_the_view_axis_is_the_circle_of_the_angular_radius():
    view = view_of(FrameState(), (200, 200))
    proj = view.projection
    sphere = Sphere(proj.center, 12.0)  # at the scene centre: on the view axis
    px = sphere_outline(view, sphere)
    centre = view.world_to_pixel(np.array([proj.center]))[0]
    dist = float(np.linalg.norm(eye_position(view) - np.array(proj.center)))
    assert dist == pytest.approx(proj.distance)
    f = proj.camera.zoom / proj.tan_half
    expected = math.tan(math.asin(12.0 / dist)) * f * 100.0  # view units -> px (half height 100)
    assert np.linalg.norm(px - centre, axis=1) == pytest.approx(np.full(len(px), expected), rel=1e-9)


@pytest.mark.parametrize("sphere", SPHERES)
def test_every_outline_ray_touches_the_sphere(sphere):
    size = (200, 100)
    view = view_of(FrameState(), size, TURNED)
    px = sphere_outline(view, sphere)
    assert px is not None and len(px) == 64
    c = np.array(sphere.center)
    for x, y in px:
        u = (2.0 * x / size[0] - 1.0) * size[0] / size[1]
        v = 1.0 - 2.0 * y / size[1]
        origin, direction = view.projection.ray(u, v)
        w = c - np.array(origin)
        miss = np.linalg.norm(w - (w @ np.array(direction)) * np.array(direction))
        assert miss == pytest.approx(sphere.radius, abs=1e-7)


def test_eye_inside_or_behind_gives_no_outline():
    view = view_of(FrameState())
    eye = eye_position(view)
    assert sphere_outline(view, Sphere(tuple(eye), 5.0)) is None
    behind = eye + (eye - np.array(view.projection.center))
    assert sphere_outline(view, Sphere(tuple(behind), 5.0)) is None


def test_spheres_are_shown_only_when_they_select():
    assert not overlay_wanted(view_of(spheres_state()))  # not in selection mode
    shapes = overlay_shapes(view_of(spheres_state(selection_mode=True)))
    closed = [s for s in shapes.strokes if s.closed and len(s.points) == 64]
    assert len(closed) == 4  # two outlines, each with its white halo; the boxes are not drawn
    assert not any(len(s.points) == 2 for s in shapes.strokes)
    boxes = overlay_shapes(view_of(FrameState(boxes=BOXES, spheres=SPHERES, selection_mode=True)))
    assert not any(s.closed and len(s.points) == 64 for s in boxes.strokes)  # boxes select
    assert boxes.strokes


def test_the_grabbed_sphere_is_lit():
    state = spheres_state(overlay=Overlay("SphereDrag", BORDER, lit_sphere=1))
    shapes = overlay_shapes(view_of(state))
    (fill,) = shapes.fills
    assert fill.color == LIT and len(fill.triangles) == 3 * 64
    assert [s.color for s in shapes.strokes if s.color == ACCENT] == [ACCENT]


def test_the_machine_lights_the_sphere_it_drags():
    scene = Scene(aspect=ASPECT, selection_mode=True, selection="spheres")
    rig = Rig(scene)
    u, v, _ = scene.projection(rig.settings).world_to_view(scene.spheres[0].center)
    rig.down(1, (u / ASPECT + 1.0) / 2.0, (1.0 - v) / 2.0)
    assert rig.state is State.SphereDrag
    state = FrameState.from_scene(rig.scene, overlay=rig.machine.overlay())
    assert state.selection == "spheres" and state.spheres == rig.scene.spheres
    view = View.from_projection(rig.scene.projection(rig.settings), 320, 180, state=state)
    assert len(overlay_shapes(view).fills) == 1


# -- pixels ---------------------------------------------------------------------------------------

gl = pytest.fixture(scope="module", name="gl")(gl_context)


def paint(gl, state: FrameState, size=(200, 100), camera=None):
    ctx = gl.ctx
    fbo = ctx.simple_framebuffer(size)
    fbo.use()
    fbo.clear(1.0, 1.0, 1.0, 1.0)
    painter = OverlayPainter(gl)
    painter.draw(view_of(state, size, camera), fbo)
    data = np.frombuffer(fbo.read(components=3, alignment=1), np.uint8).reshape(size[1], size[0], 3)[::-1]
    painter.release()
    fbo.release()
    return data.copy()


@pytest.mark.gl
def test_sphere_outlines_are_inked_and_the_lit_one_tinted(gl):
    state = spheres_state(selection_mode=True)
    image = paint(gl, state, (200, 100), TURNED)
    view = view_of(state, (200, 100), TURNED)
    ink = image.min(axis=2) < 200
    for sphere in SPHERES:
        for x, y in sphere_outline(view, sphere)[::8]:
            i, j = int(y), int(x)
            assert ink[i - 1:i + 2, j - 1:j + 2].any(), (sphere, x, y)
        (centre,), _ = project(view, np.array([sphere.center]))
        assert not ink[int(centre[1]), int(centre[0])]  # the inside stays clean
    lit = paint(gl, spheres_state(selection_mode=True, overlay=Overlay("SphereResize", BORDER,
                                                                       lit_sphere=0)), (200, 100), TURNED)
    (centre,), _ = project(view, np.array([SPHERES[0].center]))
    r, _, b = lit[int(centre[1]), int(centre[0])].astype(int)
    assert b > r + 20  # tinted blue inside the grabbed sphere
    accent = lit[..., 2].astype(int) - lit[..., 0] > 60
    assert accent.any() and not (image[..., 2].astype(int) - image[..., 0] > 60).any()
