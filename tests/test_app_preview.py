"""The 2-D preview of the last frame (``explorer.preview``): for a pan, a zoom and a turn about
the view axis, the moved frame puts each point where the new camera's projection puts it."""

from __future__ import annotations

import dataclasses
import math

import pytest

from touchframe import quaternion as qt
from touchframe.camera import Camera, Projection
from touchframe.commands.explorer.preview import Similarity, scene_similarity, similarity
from touchframe.scene import Bounds, Scene

CENTER, RADIUS, FOV = (1.0, -2.0, 3.0), 90.0, 30.0
START = Camera(qt.normalize((0.9, 0.2, -0.3, 0.1)), (12.0, -7.0), 1.3)


def _proj(camera: Camera) -> Projection:
    return Projection(camera, CENTER, RADIUS, 880 / 720, FOV)


def _centre_plane_points(camera: Camera) -> list[tuple[float, float, float]]:
    """World points in the plane through the centre, parallel to the view (depth D)."""
    inv = qt.conjugate(camera.rotation)
    points = []
    for a, b in ((0, 0), (40, 0), (0, -55), (-30, 25)):
        x, y, z = qt.rotate(inv, (a, b, 0.0))
        points.append((x + CENTER[0], y + CENTER[1], z + CENTER[2]))
    return points


def _off_plane_points(camera: Camera) -> list[tuple[float, float, float]]:
    inv = qt.conjugate(camera.rotation)
    out = []
    for a, b, d in ((20, 10, 60), (-35, 5, -70), (5, -40, 30)):
        x, y, z = qt.rotate(inv, (a, b, d))
        out.append((x + CENTER[0], y + CENTER[1], z + CENTER[2]))
    return out


def _check(old: Camera, new: Camera, points) -> None:
    sim = similarity(_proj(old), _proj(new))
    assert sim is not None
    for p in points:
        u0, v0, _ = _proj(old).world_to_view(p)
        u1, v1, _ = _proj(new).world_to_view(p)
        assert sim.apply(u0, v0) == pytest.approx((u1, v1), abs=1e-9)


def test_a_pan_is_exact_in_the_centre_plane():
    new = dataclasses.replace(START, pan=(30.0, 4.0))
    _check(START, new, _centre_plane_points(START))


def test_a_zoom_is_exact_at_every_depth():
    new = dataclasses.replace(START, zoom=2.1)
    _check(START, new, _centre_plane_points(START) + _off_plane_points(START))


def test_a_turn_about_the_view_axis_is_exact_at_every_depth_without_pan():
    old = dataclasses.replace(START, pan=(0.0, 0.0))
    turn = qt.from_axis_angle((0.0, 0.0, 1.0), 0.4)
    new = dataclasses.replace(old, rotation=qt.normalize(qt.multiply(turn, old.rotation)), zoom=1.7)
    _check(old, new, _centre_plane_points(old) + _off_plane_points(old))
    sim = similarity(_proj(old), _proj(new))
    assert sim.angle == pytest.approx(0.4) and sim.scale == pytest.approx(1.7 / 1.3)


def test_pan_zoom_and_turn_together_are_exact_in_the_centre_plane():
    turn = qt.from_axis_angle((0.0, 0.0, 1.0), -0.7)
    new = Camera(qt.normalize(qt.multiply(turn, START.rotation)), (-20.0, 15.0), 0.8)
    _check(START, new, _centre_plane_points(START))


def test_a_trackball_turn_or_a_moved_plane_has_no_2d_preview():
    tilt = qt.from_axis_angle((1.0, 0.0, 0.0), 0.2)
    assert similarity(_proj(START), _proj(dataclasses.replace(
        START, rotation=qt.normalize(qt.multiply(tilt, START.rotation))))) is None
    scene = Scene(bounds=Bounds(), camera=START, planes=(0.0, 0.0, 0.0))
    assert scene_similarity(scene, dataclasses.replace(scene, planes=(5.0, 0.0, 0.0)), FOV) is None
    assert scene_similarity(scene, scene, FOV) == Similarity()


def test_the_pixel_map_is_about_the_window_centre():
    scale, angle, sx, sy = Similarity(2.0, math.pi / 2, 0.5, -0.25).pixels(880, 720)
    assert (scale, angle, sx, sy) == pytest.approx((2.0, 90.0, 180.0, -90.0))
