"""A real kivy window (SDL offscreen, llvmpipe) driven by the mouse: during a drag (a pan) the
window shows the last finished frame moved in 2-D before any new frame exists.

The render thread's new frames are held back once the still frame is up (the worker's ``take``
answers nothing), so every picture during the drag is a preview: the screenshot must be the
still frame shifted by the preview's own map, and the scene's camera must have moved."""

from __future__ import annotations

import numpy as np
import pytest
from test_app_window import WATCH
from window_rig import last_json, run_offscreen

pytestmark = [pytest.mark.display, pytest.mark.gl]

CHILD = WATCH + """
import numpy as np
from kivy.clock import Clock
from kivy.core.window import Window
from kivy.graphics.opengl import GL_RGB, GL_UNSIGNED_BYTE, glReadPixels

from touchframe.commands.explorer.hold import FULL_DETAIL

out = {"shots": []}


def grab():
    w, h = Window.size
    data = glReadPixels(0, 0, w, h, GL_RGB, GL_UNSIGNED_BYTE)
    return np.frombuffer(data, dtype=np.uint8).reshape(h, w, 3)


def drive(app):
    steps = [("on_mouse_down", 20, 360, "left", {})]  # the left edge's band: a pan (Border -> Translate)
    steps += [("on_mouse_move", 20 + 14 * k, 360 - 5 * k, {}) for k in range(1, 11)]
    state = {"wait": 0, "still": None}

    def tick(dt):
        if state["still"] is None:
            if app.shown_detail == FULL_DETAIL and app.explorer.clock is not None:
                state["wait"] += 1
                if state["wait"] > 3:  # drawn: the still frame as it is on screen
                    state["still"] = app._frame
                    app.explorer.worker.take = lambda: None  # from here on: previews only
                    np.save(sys.argv[1] + "/still.npy", grab())
                    state["wait"] = 0
            return
        if state["wait"] > 0:
            state["wait"] -= 1
            if state["wait"] == 0 and not app.preview.identity:
                i = len(out["shots"])
                np.save(sys.argv[1] + f"/shot{i}.npy", grab())
                out["shots"].append({"pixels": list(app.preview.pixels(*Window.size)),
                                     "same_frame": app._frame is state["still"],
                                     "pan": list(app.explorer.driver.session.scene.camera.pan)})
            return
        if steps:
            Window.dispatch(*steps.pop(0))
            state["wait"] = 3  # the preview is drawn in the next tick; read it two later
        else:
            Window.dispatch("on_mouse_up", 160, 310, "left", {})
            app.stop()
    Clock.schedule_interval(tick, 0)


watch = Watch(drive)
rc = run_window(ExploreOptions(device="mouse", size=(880, 720), observer=watch))
print(json.dumps({"rc": rc, "marks": sorted(set(watch.names("mark"))), **out}))
"""


def test_a_mouse_drag_shows_the_last_frame_moved_before_a_new_frame(tmp_path):
    status = last_json(run_offscreen(["-c", CHILD, str(tmp_path)], timeout=180))
    assert status["rc"] == 0 and "preview" in status["marks"]
    assert len(status["shots"]) >= 3
    still = np.load(tmp_path / "still.npy").astype(np.int16)  # rows bottom first, as GL reads
    h, w = still.shape[:2]
    for i, shot in enumerate(status["shots"]):
        scale, angle, sx, sy = shot["pixels"]
        assert shot["same_frame"] and scale == pytest.approx(1.0) and angle == pytest.approx(0.0)
        assert abs(sx) > 5 and shot["pan"] != [0.0, 0.0]  # the camera moved, and the picture with it
        image = np.load(tmp_path / f"shot{i}.npy").astype(np.int16)
        assert np.abs(image - still).mean() > 1  # not the still frame as it was
        dx, dy = round(sx), round(sy)  # kivy's y (rows bottom first) is up, like the map's
        inner = (slice(80 + max(dy, 0), h - 80 + min(dy, 0)), slice(80 + max(dx, 0), w - 80 + min(dx, 0)))
        moved = still[inner[0].start - dy:inner[0].stop - dy, inner[1].start - dx:inner[1].stop - dx]
        close = (np.abs(image[inner] - moved).max(axis=2) <= 40).mean()
        assert close > 0.97, (i, close, shot)  # the still frame, shifted by the preview's own map
