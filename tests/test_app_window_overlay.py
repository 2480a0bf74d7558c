"""A real kivy window (SDL offscreen, llvmpipe) draws the overlay of the newest snapshot itself, at
input rate, over a frame rendered without it, and previews trackball turns by an affine map.

One child process runs three scenes in turn: boxes in selection mode at rest (the window's
overlay against the renderer's ``OverlayPainter`` drawn on the same frame), a mouse pan from the
left edge's band with the render thread's new frames held back (the edge icon follows the mouse
on top of the old frame moved in 2-D), and a trackball drag the same way (the old frame moved by
``trackball``'s map, exactly as ``trackball.warp`` moves it)."""

from __future__ import annotations

import pickle

import numpy as np
import pytest
from render_rig import gl_context
from test_app_window import WATCH
from window_rig import last_json, run_offscreen

pytestmark = [pytest.mark.display, pytest.mark.gl]

CHILD = WATCH + """
import dataclasses, pickle
import numpy as np
from kivy.clock import Clock
from kivy.core.window import Window
from kivy.graphics.opengl import GL_RGB, GL_UNSIGNED_BYTE, glReadPixels

from touchframe.commands.explorer.hold import FULL_DETAIL
from touchframe.scene import Box

out = {"pan": [], "turn": []}
folder = sys.argv[1]


def grab():
    w, h = Window.size
    data = glReadPixels(0, 0, w, h, GL_RGB, GL_UNSIGNED_BYTE)
    return np.frombuffer(data, dtype=np.uint8).reshape(h, w, 3)


def script(app):
    ex = app.explorer
    take = ex.worker.take

    def settled():  # the newest snapshot's full-detail frame is on screen
        snap = ex.driver.snapshot(app.now())
        return app.shown_detail == FULL_DETAIL and ex.clock is not None and app.shown_seq == snap.seq

    def still():
        while not settled():
            yield
        for _ in range(4):
            yield

    session = ex.driver.session
    c = session.scene.bounds.center
    boxes = (Box((c[0] - 20.0, c[1], c[2]), (30.0, 30.0, 30.0)),
             Box((c[0] + 25.0, c[1] + 10.0, c[2]), (20.0, 25.0, 30.0)))
    session.scene = dataclasses.replace(session.scene, boxes=boxes, selection_mode=True)
    yield from still()
    np.save(folder + "/boxes_window.npy", grab())
    app.save_snapshot(0.0)  # the hold's snapshot: the window's pixels, overlay and all
    np.save(folder + "/boxes_frame.npy", app._frame.image)
    pickle.dump(app._frame.snapshot, open(folder + "/boxes_snap.pkl", "wb"))
    out["boxes_vertices"] = app.overlay_canvas.vertices
    out["boxes_approximate"] = list(app._frame.approximate)
    ex.worker.take = lambda: None  # the frame stays; it says its selection was a display prefix's
    app._frame = dataclasses.replace(app._frame, approximate=("cst_r",))
    for _ in range(3):
        yield
    np.save(folder + "/approximate_window.npy", grab())
    ex.worker.take = take
    session.scene = dataclasses.replace(session.scene, selection_mode=False)

    for name, x0, y0, dx, dy in (("pan", 20, 360, 14, -5), ("turn", 440, 360, 9, 4)):
        yield from still()
        np.save(folder + f"/{name}_still.npy", grab())
        frame = app._frame
        ex.worker.take = lambda: None  # from here on: previews only
        Window.dispatch("on_mouse_down", x0, y0, "left", {})
        for k in range(1, 11):
            Window.dispatch("on_mouse_move", x0 + dx * k, y0 + dy * k, {})
            # The app's own tick (60 Hz) takes the sample and sets the preview (a held touch may
            # decide in a later tick); the window draws it at the next redraw, after this
            # callback, and a read may see the buffer of the redraw before (double buffering).
            # So read once two of the app's ticks have run and what the window draws with
            # (preview, trackball map, overlay) stood still over the last two redraws.
            def drawn_with():
                m = app.trackball
                return (app.preview, None if m is None else m.pixels(*Window.size).tolist(),
                        tuple(id(mesh) for mesh in app.overlay_canvas.meshes))
            ticked, seen = watch.names("mark").count("tick") + 2, []
            for _ in range(120):
                seen = [*seen[-2:], drawn_with()]
                if watch.names("mark").count("tick") >= ticked and len(seen) == 3 \
                        and seen[0] == seen[1] == seen[2]:
                    break
                yield
            i = len(out[name])
            np.save(folder + f"/{name}{i}.npy", grab())
            snap = ex.driver.snapshot(app.now())
            out[name].append({"mouse": [x0 + dx * k, y0 + dy * k], "same_frame": app._frame is frame,
                              "similarity": list(app.preview.pixels(*Window.size)),
                              "trackball": None if app.trackball is None
                              else app.trackball.pixels(*Window.size).tolist(),
                              "edge_icon": list(snap.overlay.edge_icon) if snap.overlay.edge_icon else None,
                              "state": snap.state,
                              "turned": snap.scene.camera != frame.snapshot.scene.camera})
        Window.dispatch("on_mouse_up", x0 + dx * 10, y0 + dy * 10, "left", {})
        ex.worker.take = take


def drive(app):
    steps = script(app)

    def tick(dt):
        try:
            next(steps)
        except StopIteration:
            app.stop()
            return False
    Clock.schedule_interval(tick, 0)


watch = Watch(drive)
rc = run_window(ExploreOptions(device="mouse", size=(880, 720), observer=watch, snapshot_dir=folder))
print(json.dumps({"rc": rc, "marks": sorted(set(watch.names("mark"))), **out}))
"""

gl = pytest.fixture(scope="module", name="gl")(gl_context)

ACCENT_BLUE = (0, 84, 217)
"""``shapes.ACCENT`` in 8 bits: only the overlay draws it (the picture is black on white)."""


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    folder = tmp_path_factory.mktemp("overlay")
    status = last_json(run_offscreen(["-c", CHILD, str(folder)], timeout=240))
    assert status["rc"] == 0
    return folder, status


def accent(image: np.ndarray) -> np.ndarray:
    """Pixels in the accent colour (the decided edge icon), within a tolerance."""
    return (np.abs(image.astype(np.int16) - np.array(ACCENT_BLUE)).max(axis=2) <= 40)


def test_the_window_overlay_is_the_renderers_on_a_still_scene(run, gl):
    """The boxes the window draws over a frame rendered without them are the ones the renderer's
    painter draws over that same frame."""
    from renderers.overlay import OverlayPainter
    from touchframe.commands.explorer.window_overlay import overlay_view
    from touchframe.settings import Settings

    folder, status = run
    window = np.load(folder / "boxes_window.npy").astype(np.int16)  # rows bottom first
    frame = np.load(folder / "boxes_frame.npy")
    snap = pickle.loads((folder / "boxes_snap.pkl").read_bytes())
    h, w = window.shape[:2]
    assert frame.shape == window.shape and status["boxes_vertices"] > 0
    ctx = gl.ctx
    texture = ctx.texture((w, h), 3, np.ascontiguousarray(frame).tobytes())
    fbo = ctx.framebuffer(color_attachments=[texture])
    painter = OverlayPainter(gl)
    painter.draw(overlay_view(snap, (w, h), snap.scene.bounds, Settings().fov_deg), fbo)
    ctx.finish()
    painted = np.frombuffer(fbo.read(components=3, alignment=1), np.uint8).reshape(h, w, 3).astype(np.int16)
    painter.release()
    fbo.release()
    texture.release()
    assert painter.last_vertices == status["boxes_vertices"]
    drawn = np.abs(painted - frame).max(axis=2) > 30  # where the renderer's overlay inks the frame
    assert drawn.sum() > 500  # the two boxes' edges
    diff = np.abs(window - painted).max(axis=2)
    assert (diff[drawn] <= 40).mean() > 0.97, (diff[drawn] <= 40).mean()
    assert (diff <= 40).mean() > 0.995
    assert (np.abs(window - frame).max(axis=2)[drawn] > 30).mean() > 0.9  # the window drew them too
    from renderers.png import read_png

    saved, _ = read_png((folder / "snap-000.00.png").read_bytes())  # top row first
    assert np.array_equal(saved[..., :3], window[::-1].astype(np.uint8))  # a window snapshot shows them


def test_an_approximate_frame_gets_the_mark_beside_each_box(run):
    """While the frame on screen selected on a display prefix (``Rendered.approximate``), the
    window's overlay draws "≈" right of each box's top-right corner, and nothing else changes."""
    from renderers.overlay.shapes import APPROX_OFFSET_PX, APPROX_PX, region_outlines
    from touchframe.commands.explorer.window_overlay import overlay_view
    from touchframe.settings import Settings

    folder, status = run
    assert status["boxes_approximate"] == []  # the sample's selection is exact
    exact = np.load(folder / "boxes_window.npy").astype(np.int16)
    marked = np.load(folder / "approximate_window.npy").astype(np.int16)
    snap = pickle.loads((folder / "boxes_snap.pkl").read_bytes())
    h, w = exact.shape[:2]
    changed = np.abs(marked - exact).max(axis=2) > 60
    view = overlay_view(snap, (w, h), snap.scene.bounds, Settings().fov_deg, approximate=True)
    expected = np.zeros_like(changed)
    for px in region_outlines(view):
        x0, y0 = px[:, 0].max() + APPROX_OFFSET_PX, px[:, 1].min() + APPROX_OFFSET_PX
        rows = slice(int(h - y0 - 9), int(h - y0 + 9))  # image y down -> rows bottom first
        expected[rows, int(x0 - 5):int(x0 + 2 * APPROX_PX[0] + 5)] = True
        assert changed[rows, int(x0 - 3):int(x0 + 2 * APPROX_PX[0] + 3)].sum() > 10  # the mark is there
    assert changed.sum() > 20 and not changed[~expected].any()  # and nothing else changed


def test_the_overlay_follows_the_mouse_before_a_new_frame(run):
    """During a pan (no new frame arrives), the decided edge icon stands at the mouse's newest
    height, over the old frame moved by the preview."""
    folder, status = run
    shots = status["pan"]
    assert "preview" in status["marks"] and len(shots) == 10
    rows = []
    for i, shot in enumerate(shots):
        assert shot["same_frame"], shot
        if shot["state"] != "Translate":  # the first steps, before the band decides
            assert shot["state"] == "Border" and not rows, shot
            continue
        image = np.load(folder / f"pan{i}.npy")
        h = image.shape[0]
        blue = accent(image)
        assert blue.sum() > 50, i  # the translate arrow, in the accent colour
        ys = np.nonzero(blue)[0]
        mouse_y = shot["mouse"][1]  # a mouse event's y counts down from the top, as SDL's
        edge, kind, _x, y = shot["edge_icon"]
        assert edge == "left" and kind == "translate"
        assert abs(y * h - mouse_y) <= 1.5  # the hint is at the mouse (to the pixel)
        row = 0.5 * (ys.min() + ys.max())  # rows bottom first
        assert abs(row - (h - mouse_y)) < 3.0, (i, ys.min(), ys.max(), mouse_y)
        rows.append(row)
    assert len(rows) >= 7 and rows[-1] - rows[0] > 30  # up with the mouse, frame after frame not rendered


def test_a_trackball_drag_shows_the_frame_moved_by_the_fitted_map(run):
    """A trackball turn has no exact 2-D map: the window draws the old frame with the fitted
    affine map (``trackball``), exactly as ``trackball.warp`` moves the still frame's pixels."""
    from touchframe.commands.explorer.trackball import warp

    folder, status = run
    shots = status["turn"]
    assert "trackball" in status["marks"] and len(shots) == 10
    still = np.load(folder / "turn_still.npy")
    h, w = still.shape[:2]
    moved, fitted = 0.0, 0
    for i, shot in enumerate(shots):
        assert shot["same_frame"] and shot["state"] == "Trackball", shot
        if not shot["turned"]:  # the first step may not turn yet: the frame as it is
            assert shot["trackball"] is None
            continue
        assert shot["trackball"] is not None and shot["similarity"] == [1.0, 0.0, 0.0, 0.0], shot
        fitted += 1
        m = np.array(shot["trackball"])
        image = np.load(folder / f"turn{i}.npy").astype(np.int16)
        expected = warp(still, m, (w, h)).astype(np.int16)
        inner = (slice(100, h - 100), slice(100, w - 100))  # clear of the band's overlay
        close = (np.abs(image[inner] - expected[inner]).max(axis=2) <= 40).mean()
        assert close > 0.97, (i, close)
        moved = max(moved, float(np.abs(image[inner] - still[inner]).mean()))
    assert fitted >= 8 and moved > 1  # not the still frame as it was
