"""The explorer's offscreen frames and its render thread (EGL, llvmpipe): progressive detail,
hints drawn over the picture, newest snapshot only, errors in one line, a clean stop."""

from __future__ import annotations

import dataclasses
import threading

import numpy as np
import pytest
from conftest import RECORDINGS

from devices.logreplay import LogReplay
from touchframe.commands.explorer.frames import FrameMaker
from touchframe.commands.explorer.loop import Driver
from touchframe.commands.explorer.worker import RenderWorker
from touchframe.data.from_toml import load_scene
from touchframe.replay import Session
from touchframe.scene import Scene
from touchframe.settings import Settings

pytestmark = pytest.mark.gl
SIZE = (320, 240)


def _driver():
    spec = load_scene("sample")
    bounds = spec.bounds(include_tractograms=False)
    source = LogReplay.from_path(RECORDINGS / "tour.jsonl")
    session = Session(Settings(), source.surface, Scene(bounds=bounds, aspect=source.surface.aspect), 2)
    driver = Driver(session, source)
    driver.start()
    return spec, bounds, driver


def _mesh_bytes(maker) -> int:
    """Of the full level's renderer (the preview's, while it is the only one)."""
    return sum(e.bytes for e in maker.renderer.memory() if e.name.startswith("mesh:"))


@pytest.fixture(scope="module")
def maker(tmp_path_factory):
    # an empty mesh cache (renderers.isosurface.mesh_cache): the stages extract, so their times
    # compare the two strides, not two reads of meshes an earlier test left on disk
    import os

    previous = os.environ.get("TOUCHFRAME_CACHE_DIR")
    os.environ["TOUCHFRAME_CACHE_DIR"] = str(tmp_path_factory.mktemp("mesh_cache"))
    spec, bounds, _ = _driver()
    maker = FrameMaker(spec, bounds, keep_preview=True)
    maker.open()
    yield maker
    maker.release()
    if previous is None:
        os.environ.pop("TOUCHFRAME_CACHE_DIR")
    else:
        os.environ["TOUCHFRAME_CACHE_DIR"] = previous


def test_preview_first_then_full_detail(maker):
    _, _, driver = _driver()
    snap = driver.snapshot(0.0)
    assert maker.detail == "loading" and not maker.done
    maker.prepare_next()
    assert maker.detail == "preview (voxel stride 2)"
    preview = maker.frame(snap, SIZE)
    coarse = _mesh_bytes(maker)
    maker.prepare_next()
    assert maker.detail == "full detail" and maker.done
    full = maker.frame(snap, SIZE)
    assert preview.shape == full.shape == (240, 320, 3)
    for image in (preview, full):
        centre = image[60:180, 110:210].min(axis=2)
        assert 0.05 < (centre < 100).mean() < 0.8  # hatched brain in the middle
    assert (np.abs(preview.astype(int) - full.astype(int)).max(axis=2) > 100).mean() > 0.002
    assert _mesh_bytes(maker) > 2.5 * coarse  # ~4x the triangles at full detail
    # during a gesture the preview level draws again: the very same picture as before
    assert maker.preview is not None
    assert np.array_equal(maker.frame(snap, SIZE, coarse=True), preview)
    assert maker.timings["prepare:stride2"] < maker.timings["prepare:stride1"]


def test_gesture_hints_are_drawn_over_the_picture(maker):
    if not maker.done:
        while not maker.done:
            maker.prepare_next()
    _, _, driver = _driver()
    driver.advance(0.3)
    idle = maker.frame(driver.snapshot(0.3), SIZE)
    driver.advance(1.0)  # the left edge is touched: Translate, with its icon
    touched = driver.snapshot(1.0)
    assert touched.state == "Translate"
    image = maker.frame(touched, SIZE).astype(int)
    blue = (image[..., 2] - image[..., 0] > 60)
    assert blue[:, :60].sum() > 10 and (idle[..., 2].astype(int) - idle[..., 0] > 60).sum() == 0
    top_first, gl_order = maker.frame(touched, SIZE), maker.frame(touched, SIZE, top_first=False)
    assert np.array_equal(top_first, gl_order[::-1])
    assert maker.print_image(touched, SIZE, 2).shape == (240, 320, 3)


def test_print_image_is_red_cyan_when_the_scene_asks_for_an_anaglyph(maker):
    """The print key follows the scene's ``[style] anaglyph`` as ``touchframe render`` does:
    the same ``OffscreenFrame.render(anaglyph=...)`` path, so red (left eye) and cyan (right
    eye) differ where the eyes see the brain at different places, and a mono print is gray."""
    from dataclasses import replace

    while not maker.done:
        maker.prepare_next()
    _, _, driver = _driver()
    snap = driver.snapshot(0.0)
    mono = maker.print_image(snap, SIZE, 1).astype(int)
    assert np.array_equal(mono[..., 0], mono[..., 1]) and np.array_equal(mono[..., 1], mono[..., 2])
    scene = maker.render_scene
    maker.render_scene = replace(scene, style=replace(scene.style, anaglyph=True))
    try:
        stereo = maker.print_image(snap, SIZE, 1).astype(int)
    finally:
        maker.render_scene = scene
    assert np.array_equal(stereo[..., 1], stereo[..., 2])  # cyan: green = blue, the right eye
    differs = np.abs(stereo[..., 0] - stereo[..., 1]) > 100
    assert 0.005 < differs.mean() < 0.5


def test_worker_draws_the_newest_snapshot_and_stops_cleanly():
    spec, bounds, driver = _driver()
    worker = RenderWorker(FrameMaker(spec, bounds, stages=(2,)), SIZE)
    worker.start()
    try:
        snaps = []
        for t in (0.3, 1.0, 2.0):
            driver.advance(t)
            snaps.append(driver.snapshot(t))
            worker.submit(snaps[-1])
        assert worker.wait_idle(snaps[-1].seq, timeout=60)
        got = worker.take()
        assert got is not None and got.snapshot is snaps[-1] and got.image.shape == (240, 320, 3)
        assert worker.take() is None  # taken once
        frames = worker.frames
        worker.submit(snaps[-1])  # the same snapshot again: nothing new to draw, idle at once
        assert worker.wait_idle(snaps[-1].seq, timeout=5) and worker.frames == frames
        assert worker.frames <= 2  # the first may have been drawn; 1.0 s was replaced before its turn
        printed = threading.Event()
        result = {}

        def done(image, error):
            result.update(image=image, error=error)
            printed.set()

        worker.request_print(snaps[-1], done)
        assert printed.wait(60) and result["error"] is None and result["image"].shape == (240, 320, 3)
    finally:
        worker.close()
    assert not worker.alive
    assert "touchframe-render" not in [t.name for t in threading.enumerate()]


def test_worker_reports_an_unknown_renderer_in_one_line():
    spec, bounds, driver = _driver()
    worker = RenderWorker(FrameMaker(spec, bounds, renderer_name="nope"), SIZE)
    worker.start()
    worker.submit(driver.snapshot(0.0))
    assert not worker.wait_idle(1, timeout=30)
    worker.close()
    assert worker.error is not None and "\n" not in worker.error and "unknown renderer 'nope'" in worker.error
    assert not worker.alive


def test_a_gesture_start_abandons_the_full_detail_frame_between_passes(maker):
    """The gate asks before every pass: a frame still wanted is drawn whole, one given up stops
    at the next pass and returns nothing; the next frame draws as before."""
    from touchframe.instrument import EventLog

    while not maker.done:
        maker.prepare_next()
    _, _, driver = _driver()
    driver.advance(0.3)
    snap = driver.snapshot(0.3)
    before, maker.observer = maker.observer, EventLog()
    asked = []

    def gesture_after_two_passes() -> bool:
        asked.append(1)
        return len(asked) > 2

    try:
        assert maker.frame(snap, SIZE, abandon=gesture_after_two_passes) is None
        passes = [n for n in maker.observer.names("span") if n.startswith("pass:")]
        assert len(passes) == 2 and len(asked) == 3  # stopped before the third pass
        whole = maker.frame(snap, SIZE, abandon=lambda: False)
        again = maker.frame(snap, SIZE)
        assert whole is not None and np.array_equal(whole, again)  # the gate changes no pixel
    finally:
        maker.observer = before


def test_the_worker_gives_up_a_still_frame_when_a_gesture_snapshot_waits():
    spec, bounds, driver = _driver()
    worker = RenderWorker(FrameMaker(spec, bounds, stages=(1,)), SIZE, moving_scale=0.5)
    driver.advance(0.3)
    still = driver.snapshot(0.3)
    driver.advance(1.0)
    moving = driver.snapshot(1.0)
    assert still.state == "Idle" and moving.state != "Idle"
    assert not worker._gesture_pending()
    worker._pending = moving
    assert worker._gesture_pending()  # the question the full frame's gate asks before each pass
    worker._pending = still
    assert not worker._gesture_pending()


def test_the_windows_worker_draws_no_overlay_and_reuses_a_frame_for_a_hints_only_change():
    """The window draws the overlay itself (``window_overlay``): its frames carry none, and a
    snapshot whose scene and look are the last frame's (an undecided touch on the band moves its
    icon only) gets that frame again, rendered no second time."""
    spec, bounds, driver = _driver()
    worker = RenderWorker(FrameMaker(spec, bounds, stages=(2,), overlay_in_frames=False), SIZE)
    worker.start()
    try:
        driver.advance(0.55)  # the left edge touched at 0.5 s, undecided until the pan at 0.88 s
        snap = driver.snapshot(0.55)
        edge, kind, x, y = snap.overlay.edge_icon
        slid = dataclasses.replace(snap, seq=snap.seq + 1,
                                   overlay=snap.overlay._replace(edge_icon=(edge, kind, x, y + 0.1)))
        shots = []
        for each in (snap, slid):  # the second: its icon moved, nothing else
            worker.submit(each)
            assert worker.wait_idle(each.seq, timeout=60), worker.error
            shots.append(worker.take())
        first, second = shots
        assert first.snapshot.state == second.snapshot.state == "Border"
        assert first.snapshot.overlay != second.snapshot.overlay
        assert first.snapshot.scene == second.snapshot.scene
        image = first.image.astype(int)
        assert not (image[..., 2] - image[..., 0] > 60).any()  # no hints drawn into the frame
        assert not first.reused and second.reused and second.image is first.image
        assert worker.frames == 1 and second.snapshot.seq > first.snapshot.seq
    finally:
        worker.close()


def test_a_moving_frame_waits_for_each_pass_without_the_gil_a_still_frame_as_before(maker, monkeypatch):
    """``FrameMaker.settle``: on llvmpipe a moving frame waits for each pass and before its
    read-back through the C ``glFinish`` (the GIL let go: the window thread ticks meanwhile); a
    still frame (and a print) never does, and the pictures are the same either way."""
    import renderers.gl as gl_module
    from touchframe.instrument import EventLog

    while not maker.done:
        maker.prepare_next()
    _, _, driver = _driver()
    driver.advance(0.3)
    snap = driver.snapshot(0.3)
    assert maker.software  # llvmpipe here
    plain = maker.frame(snap, SIZE, coarse=True)
    waits: list[int] = []
    monkeypatch.setattr(maker.gl, "finish_released", lambda: waits.append(1))
    before, maker.observer = maker.observer, EventLog()
    try:
        moving = maker.frame(snap, SIZE, coarse=True)
        passes = [n for n in maker.observer.names("span") if n.startswith("pass:")]
        assert len(waits) == len(passes) + 1 > 2  # each pass and the read-back
        waits.clear()
        maker.frame(snap, SIZE)
        maker.print_image(snap, SIZE, 1)
        assert waits == []
    finally:
        maker.observer = before
    assert np.array_equal(moving, plain)
    gl_module.finish_without_gil(maker.gl.ctx)  # the real one: the C glFinish is found here
    assert gl_module._GL_FINISH and gl_module._GL_FINISH[0] is not None
