"""The trackball preview (``explorer.trackball``): an affine map fitted to the scene's points, which
is the exact similarity where one exists, follows a small turn better than the stale frame, and
is measured in ``bench app`` by ``trackball_measure`` against the real frame of the same state."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from touchframe import quaternion as qt
from touchframe.camera import Camera, Projection
from touchframe.commands.bench.trackball_measure import TrackballPairs
from touchframe.commands.explorer.loop import Snapshot
from touchframe.commands.explorer.preview import Affine, similarity
from touchframe.commands.explorer.trackball import fit, sample_points, scene_map, to_view, warp
from touchframe.commands.explorer.worker import Rendered
from touchframe.gestures.overlay import Overlay
from touchframe.scene import Bounds, Scene

BOUNDS = Bounds()
CENTER, RADIUS, FOV = BOUNDS.center, BOUNDS.radius, 30.0
START = Camera(qt.normalize((0.9, 0.2, -0.3, 0.1)), (12.0, -7.0), 1.3)
SIZE = (220, 180)
TURN = qt.from_axis_angle((0.0, 1.0, 0.0), np.radians(4.0))
"""A small trackball turn (about the view's vertical axis: off the view axis)."""


def _proj(camera: Camera) -> Projection:
    return Projection(camera, CENTER, RADIUS, SIZE[0] / SIZE[1], FOV)


def _cloud(n: int = 3000) -> np.ndarray:
    """Points in a ball of 60 mm about the centre (the shape of a brain's points, roughly)."""
    rng = np.random.default_rng(3)
    p = rng.normal(size=(n, 3))
    p *= (60.0 * rng.random(n) ** (1 / 3) / np.linalg.norm(p, axis=1))[:, None]
    return p + np.array(CENTER)


def _turned(camera: Camera) -> Camera:
    return dataclasses.replace(camera, rotation=qt.multiply(TURN, camera.rotation))


def test_to_view_is_world_to_view_for_many_points():
    points = _cloud(20)
    proj = _proj(START)
    u, depth = to_view(proj, points)
    for p, uv, d in zip(points, u, depth, strict=True):
        eu, ev, ed = proj.world_to_view(tuple(p))
        assert uv == pytest.approx((eu, ev), abs=1e-12) and d == pytest.approx(ed, abs=1e-9)


def test_where_a_similarity_is_exact_the_fit_is_that_similarity():
    """A zoom and a turn about the view axis move every point by one similarity: the fit finds it."""
    c, s = np.cos(0.3), np.sin(0.3)
    new = dataclasses.replace(START, rotation=qt.multiply(qt.from_axis_angle((0, 0, 1), 0.3), START.rotation),
                              zoom=1.7, pan=(12.0 * c + 7.0 * s, 12.0 * s - 7.0 * c))  # the pan turned along
    exact = similarity(_proj(START), _proj(new)).affine()
    fitted = fit(_proj(START), _proj(new), _cloud())
    assert np.allclose(fitted.m, exact.m, atol=1e-9) and np.allclose(fitted.t, exact.t, atol=1e-9)


def test_the_fit_moves_the_near_points_closer_than_the_stale_frame():
    points = _cloud()
    old, new = _proj(START), _proj(_turned(START))
    mapping = fit(old, new, points)
    u0, d0 = to_view(old, points)
    u1, _ = to_view(new, points)
    near = d0 <= np.median(d0)
    moved = u0 @ np.array(mapping.m).T + np.array(mapping.t)
    stale_err = np.linalg.norm(u1[near] - u0[near], axis=1).mean()
    preview_err = np.linalg.norm(u1[near] - moved[near], axis=1).mean()
    assert preview_err < 0.7 * stale_err, (preview_err, stale_err)  # a ball: parallax the map cannot follow


def test_no_fit_without_a_turn_off_the_view_axis_or_points():
    scene = Scene(bounds=BOUNDS, aspect=SIZE[0] / SIZE[1], camera=START)
    turned = dataclasses.replace(scene, camera=_turned(START))
    zoomed = dataclasses.replace(scene, camera=dataclasses.replace(START, zoom=2.0))
    points = sample_points(_cloud(), 500)
    assert len(points) == 500 and np.array_equal(points, sample_points(_cloud(), 500))  # fixed
    assert scene_map(scene, turned, FOV, points) is not None
    assert scene_map(scene, zoomed, FOV, points) is None  # the exact preview's
    assert scene_map(scene, dataclasses.replace(turned, selection_mode=True), FOV, points) is None
    assert scene_map(scene, turned, FOV, None) is None


def test_affine_pixels_is_the_map_about_the_window_centre():
    w, h = SIZE
    a = Affine(((1.1, -0.2), (0.15, 0.95)), (0.05, -0.1))
    m = a.pixels(w, h)
    u = np.array([0.3, -0.4])
    p = np.array([w / 2, h / 2]) + u * h / 2
    q = m @ np.array([*p, 1.0])
    expected = np.array([w / 2, h / 2]) + (np.array(a.m) @ u + np.array(a.t)) * h / 2
    assert q[:2] == pytest.approx(expected) and q[2] == 1.0


def _draw(camera: Camera, points: np.ndarray) -> np.ndarray:
    """Ink dots where ``camera`` puts the points, (H, W, 3) rows bottom first (the texture's)."""
    w, h = SIZE
    image = np.full((h, w, 3), 255, np.uint8)
    u, depth = to_view(_proj(camera), points)
    px = np.floor(np.array([w / 2, h / 2]) + u[depth > 0] * h / 2).astype(int)
    for dx in (-1, 0, 1):
        for dy in (-1, 0, 1):
            x, y = px[:, 0] + dx, px[:, 1] + dy
            ok = (x >= 0) & (x < w) & (y >= 0) & (y < h)
            image[y[ok], x[ok]] = 0
    return image


def _frame(seq: int, camera: Camera, image: np.ndarray) -> Rendered:
    scene = Scene(bounds=BOUNDS, aspect=SIZE[0] / SIZE[1], camera=camera)
    snap = Snapshot(0.0, seq, scene, Overlay("Trackball", (0.05, 0.05)), "Trackball", 0.0)
    return Rendered(snap, image, SIZE, "preview", 0.0, 0.1)


def test_bench_pairs_measure_the_preview_against_the_stale_frame():
    """Frames of a turn drawn as the scene's points: moved by the fit (``warp``, rows bottom first),
    the old frame is nearer the new one than as it is."""
    points = _cloud()
    front = points[to_view(_proj(START), points)[1] <= np.median(to_view(_proj(START), points)[1])]
    cameras = [START, _turned(START), _turned(_turned(START))]
    pairs = TrackballPairs(FOV)
    for seq, camera in enumerate(cameras):
        pairs.add(_frame(seq, camera, _draw(camera, front[:400])))
    zoomed = dataclasses.replace(cameras[-1], zoom=2.0)
    pairs.add(_frame(9, zoomed, _draw(zoomed, front[:400])))  # a zoom: the exact preview's, no pair
    assert len(pairs.pairs) == 2  # the two turns, not the zoom
    out = pairs.measure(sample_points(points))
    assert out["trackball_pairs"] == 2
    assert out["trackball_preview_iou"] > out["trackball_stale_iou"] + 0.1
    assert out["trackball_preview_mae"] < out["trackball_stale_mae"]


def test_warp_by_identity_is_a_stretch_and_a_shift_moves_pixels_up():
    image = np.zeros((4, 5, 3), np.uint8)
    image[1, 2] = 200
    assert np.array_equal(warp(image, Affine().pixels(5, 4), (5, 4)), image)
    assert warp(image, Affine().pixels(10, 8), (10, 8))[2:4, 4:6].min() == 200  # stretched 2x
    up = warp(image, Affine(t=(0.0, 0.5)).pixels(5, 4), (5, 4))  # half a view unit: 1 px of 4 rows up
    assert up[2, 2, 0] == 200 and up[1].max() == 0 and up[0].min() == 255  # paper where nothing lands
