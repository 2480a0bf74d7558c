"""The window's own overlay (``explorer.window_overlay``) and the "≈" beside the regions while the
selection is approximate: kivy-free, the vertices and shapes as numbers."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from render_rig import scene as render_scene

from renderers.base import FrameState
from renderers.overlay.shapes import APPROX_OFFSET_PX, box_corners, overlay_shapes, project, tessellate
from renderers.view import View
from touchframe.camera import Camera, Projection
from touchframe.commands.explorer import frames
from touchframe.commands.explorer.frames import FrameMaker
from touchframe.commands.explorer.loop import Snapshot
from touchframe.commands.explorer.window_overlay import WindowOverlay, overlay_view
from touchframe.gestures.overlay import Overlay
from touchframe.scene import Bounds, Box, Scene
from touchframe.settings import Settings

BOUNDS = Bounds()
C = BOUNDS.center
BOXES = (Box((C[0] - 20.0, C[1], C[2]), (20.0, 20.0, 20.0)),
         Box((C[0] + 25.0, C[1] + 10.0, C[2]), (16.0, 24.0, 12.0)))
SIZE = (400, 300)
FOV = Settings().fov_deg


def _snap(seq: int = 1, **scene: object) -> Snapshot:
    s = Scene(bounds=BOUNDS, aspect=SIZE[0] / SIZE[1], camera=Camera(zoom=1.2), boxes=BOXES,
              **scene)  # type: ignore[arg-type]
    hints = Overlay("Translate", (0.05, 0.05), edge_icon=("left", "translate", 0.0, 0.4))
    return Snapshot(0.0, seq, s, hints, "Translate", 0.0)


def test_the_vertices_are_the_renderers_and_come_only_when_the_shapes_change():
    overlay = WindowOverlay(BOUNDS, FOV)
    snap = _snap()
    first = overlay.vertices(snap, SIZE)
    projection = Projection(snap.scene.camera, BOUNDS.center, BOUNDS.radius, SIZE[0] / SIZE[1], FOV)
    state = FrameState.from_scene(snap.scene, overlay=snap.overlay)
    renderers = View.from_projection(projection, *SIZE, 1.0, state)
    assert first is not None and len(first) > 0
    assert np.array_equal(first, tessellate(overlay_shapes(renderers)))  # FrameMaker._frame's view
    assert overlay.vertices(dataclasses.replace(snap, seq=2, t=1.0), SIZE) is None  # same shapes
    icon = snap.overlay._replace(edge_icon=("left", "translate", 0.0, 0.6))
    moved = overlay.vertices(dataclasses.replace(snap, overlay=icon), SIZE)
    assert moved is not None and not np.array_equal(moved, first)  # the finger moved: new vertices
    assert overlay.vertices(dataclasses.replace(snap, overlay=icon), (800, 600)) is not None  # resized
    assert overlay.vertices(dataclasses.replace(snap, overlay=icon), (800, 600), approximate=True) is not None


def test_an_approximate_selection_marks_each_box_beside_its_top_right():
    state = FrameState(boxes=BOXES, selection_mode=True, approximate=True)
    view = overlay_view(_snap(selection_mode=True), SIZE, BOUNDS, FOV, approximate=True)
    plain = overlay_shapes(overlay_view(_snap(selection_mode=True), SIZE, BOUNDS, FOV))
    marked = overlay_shapes(view)
    assert state.approximate and view.state.approximate
    extra = len(marked.strokes) - len(plain.strokes)
    assert extra == 2 * 2 * 2  # per box two waves, each with its white halo
    waves = [s for s in marked.strokes if s.color == (0.0, 0.0, 0.0, 1.0) and len(s.points) == 13]
    assert len(waves) == 4
    for box, pair in zip(BOXES, (waves[0:2], waves[2:4]), strict=True):
        px, ok = project(view, box_corners(box))
        corner = np.array([px[ok, 0].max(), px[ok, 1].min()]) + APPROX_OFFSET_PX
        for wave in pair:
            assert wave.points[0, 0] == pytest.approx(corner[0])  # starts right of the box
            assert abs(wave.points[:, 1].mean() - corner[1]) < 4.0  # at its top
        assert pair[0].points[:, 1].mean() < pair[1].points[:, 1].mean()  # one wave above the other


def test_no_mark_while_exact_or_out_of_selection_mode():
    exact = overlay_shapes(overlay_view(_snap(selection_mode=True), SIZE, BOUNDS, FOV))
    assert not [s for s in exact.strokes if len(s.points) == 13]
    browsing = overlay_shapes(overlay_view(_snap(), SIZE, BOUNDS, FOV, approximate=True))
    assert not [s for s in browsing.strokes if len(s.points) == 13]  # boxes not shown: no mark


def test_the_frame_state_says_approximate_with_hints_only(monkeypatch):
    """``FrameMaker.state`` carries the display prefix's answer to the overlay; the print's state
    (no hints) never does."""
    def prefix(scene, render, indexes, moving=False, approximate=None):
        if moving and approximate is not None:
            approximate.append("cst")
        return {"cst": np.ones(3, bool)}

    monkeypatch.setattr(frames, "select_fibers", prefix)
    monkeypatch.setattr(frames, "clip_fibers", lambda *a: None)
    maker = FrameMaker(spec=None, bounds=BOUNDS)  # type: ignore[arg-type]
    maker.render_scene = render_scene()
    moving = _snap(selection_mode=True)
    assert maker.state(moving).approximate and maker.approximate == ("cst",)
    assert not maker.state(moving, hints=False).approximate  # the print path: no mark, no hints
    assert not maker.state(dataclasses.replace(moving, state="Idle")).approximate and maker.approximate == ()
