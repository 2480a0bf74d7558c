"""The explorer in a real kivy window (SDL's offscreen video driver, llvmpipe): a replay of the
tour, the window's own pixels read back at given replay times.

One app run in a subprocess serves every assertion (kivy's window and event loop are process
globals: a second App in one process is fragile), ~8 s. Times in the tour (see
``touchframe replay recordings/tour.jsonl``): idle until 0.50 s, a left-edge touch (Border ->
Translate at 0.80 s), the bottom edge + a second finger from 8.21 s (PlaneDrag of the z plane
at 8.91-9.59 s), a trackball from 10.67 s.
"""

from __future__ import annotations

import json

import numpy as np
import pytest
from conftest import RECORDINGS
from window_rig import run_offscreen

from renderers.png import read_png
from touchframe.data.from_toml import load_scene
from touchframe.settings import Settings
from touchframe.touchlog import read_touchlog
from touchframe.view_framing import start_camera

pytestmark = [pytest.mark.display, pytest.mark.gl]

W, H = 880, 720
TIMES = (0.3, 1.0, 8.0, 9.3, 10.3)
WATCH = """
import json, sys
from touchframe.commands.explorer.options import ExploreOptions
from touchframe.commands.explorer.window import run_window

from touchframe.commands.explorer.window import leaked_threads
from touchframe.instrument import START, EventLog


class Watch(EventLog):  # the app's observer: what the loop reports, and the app at its start
    def __init__(self, on_start):
        super().__init__()
        self.on_start = on_start

    def mark(self, name, **values):
        super().mark(name, **values)
        if name == START:
            self.on_start(values["app"])
"""
"""The child scripts' start: the window, and an observer that hands the running app to a script."""

CHILD = WATCH + """

def drag_the_mouse(app):  # a replay (like a HID device) is the input: the window's own is ignored
    from kivy.clock import Clock
    from kivy.core.window import Window

    steps = [("on_mouse_down", 440, 360, "left", {{}})]
    steps += [("on_mouse_move", x, 300, {{}}) for x in range(450, 700, 25)]
    steps += [("on_mouse_up", 700, 300, "left", {{}})]

    def drag(dt):  # one event per tick while the replay runs (held at its first snapshot)
        if steps and app.explorer.clock is not None and app.explorer.hold.held is not None:
            Window.dispatch(*steps.pop(0))
            app.mouse_events = getattr(app, "mouse_events", 0) + 1
    Clock.schedule_interval(drag, 0)
    apps.append(app)

apps = []

watch = Watch(drag_the_mouse)
rc = run_window(ExploreOptions(replay=sys.argv[1], size=(880, 720), speed=8.0, snapshots={times},
                               snapshot_dir=sys.argv[2], quit_after_replay=True, observer=watch))
reported = {{"spans": sorted(set(watch.names("span"))), "marks": sorted(set(watch.names("mark")))}}
print(json.dumps({{"rc": rc, "threads": leaked_threads(), "mouse_events": apps[0].mouse_events,
                  "reported": reported}}))
"""


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    folder = tmp_path_factory.mktemp("app")
    result = run_offscreen(["-c", CHILD.format(times=TIMES), str(RECORDINGS / "tour.jsonl"), str(folder)],
                           timeout=120)
    shots = {}
    for t in TIMES:
        image, _ = read_png((folder / f"snap-{t:06.2f}.png").read_bytes())
        scene = json.loads((folder / f"snap-{t:06.2f}.json").read_text())
        shots[t] = (image.astype(np.int16), scene)
    return json.loads(result.stdout.strip().splitlines()[-1]), shots


def test_clean_exit_and_no_leaked_threads(run):
    status, _ = run
    assert status["rc"] == 0 and status["threads"] == []


def test_the_loop_reports_its_stages_to_the_attached_observer(run):
    """Window thread (ticks, input, scene, blit, its own overlay, frames on screen) and render
    thread (the renderer's passes, read-back, waits; no hints: the window draws them) all report
    to the options' one observer."""
    from renderers.illustrative import PASSES
    from touchframe import instrument as i

    reported = run[0]["reported"]
    assert {i.INPUT, i.SCENE, i.BLIT, i.OVERLAY, i.READBACK, i.WAIT} <= set(reported["spans"])
    assert i.HINTS not in reported["spans"]  # the window's frames skip the overlay pass
    passes = {s for s in reported["spans"] if s.startswith(i.PASS_PREFIX)}
    planned = {i.pass_stage(p.name) for p in PASSES}
    assert {i.pass_stage("gbuffer"), i.pass_stage("hatching")} <= passes <= planned
    assert {i.START, i.TICK, i.FRAME} <= set(reported["marks"]) <= {i.START, i.TICK, i.FRAME, i.PREVIEW,
                                                                    i.TRACKBALL}


def test_the_windows_own_mouse_is_ignored_while_a_device_or_replay_is_the_input(run):
    status, shots = run
    assert status["mouse_events"] == 12  # dragged across the middle while the replay ran
    start = read_touchlog(RECORDINGS / "tour.jsonl").start_camera  # the tour's framed start
    for t in (0.3, 1.0):  # no trackball from it
        assert shots[t][1]["camera"]["rotation"] == pytest.approx(list(start.rotation), abs=1e-9)
    assert shots[0.3][1]["state"] == "Idle" and shots[1.0][1]["state"] == "Translate"  # the log's


def test_frame_border_is_drawn(run):
    image, _ = run[1][0.3]
    assert image.shape == (H, W, 3)
    # the tour's wall: a 50 mm band of 1150 x 650 mm, i.e. 38.3 px and 55.4 px of the window
    x, y = round(W * 50 / 1150), round(H * 50 / 650)
    dark = image.min(axis=2) < 220
    column = dark[150:600, x - 2:x + 3].any(axis=1).mean()
    row = dark[y - 2:y + 3, 100:780].any(axis=0).mean()
    assert column > 0.95 and row > 0.95, (column, row)
    assert dark[150:600, x + 8:x + 20].mean() < 0.05  # a line, not a band of ink


def test_hatching_in_the_brain_region(run):
    image, _ = run[1][0.3]
    brain = image[220:500, 320:560].min(axis=2)
    ink, paper = (brain < 100).mean(), (brain > 200).mean()
    assert 0.1 < ink < 0.7 and paper > 0.2, (ink, paper)  # strokes on paper, not a black blob


def _blue(image: np.ndarray) -> np.ndarray:
    r, g, b = image[..., 0], image[..., 1], image[..., 2]
    return (b - r > 60) & (b - g > 30)


def test_border_touch_shows_the_edge_icon(run):
    shots = run[1]
    before, after = shots[0.3][0], shots[1.0][0]
    assert shots[1.0][1]["state"] == "Translate"
    left = slice(0, 140)  # the finger is on the left edge
    assert _blue(before[:, left]).sum() == 0
    assert _blue(after[:, left]).sum() > 40


def test_plane_gesture_moves_the_plane_and_the_slice(run):
    shots = run[1]
    (before, s0), (during, s1), (after, s2) = shots[8.0], shots[9.3], shots[10.3]
    assert s0["state"] == s2["state"] == "Idle" and s1["state"] == "PlaneDrag"
    assert s2["planes"]["z"] > s0["planes"]["z"] + 10  # dragged ~+20 mm
    assert s2["planes"]["x"] == s0["planes"]["x"] and s2["planes"]["y"] == s0["planes"]["y"]
    assert s2["camera"] == s0["camera"]  # so every changed pixel is the slice's
    changed = np.abs(after - before).max(axis=2) > 60
    assert changed[80:660, 40:840].mean() > 0.005, changed.mean()
    assert not changed[:, :30].any()  # outside the frame band nothing moved
    assert _blue(during).sum() > 40 and _blue(after).sum() == 0  # hints while dragging only


# -- the mouse: kivy's own mouse provider, fed through the window's SDL-level events ----------

MOUSE_CHILD = WATCH + """

out = sys.argv[1]
plan = [("shot", "before"), ("down", 20), ("move", 60), ("move", 110), ("move", 160), ("move", 210),
        ("until", "Translate"), ("shot", "drag"), ("up", 210), ("until", "Idle"), ("shot", "after"),
        ("key", "h"), ("key", "s"), ("key", "0"), ("key", "r"), ("down", 300), ("move", 340), ("up", 340),
        ("key", "r"), ("key", "p"), ("wait_print", None), ("quit", None)]
seen = []
keys_seen = {}

def on_start(app):
    from kivy.clock import Clock
    from kivy.core.window import Window

    def shown(app):  # the newest state is on screen, at full detail
        ex = app.explorer
        return ex.worker.maker.done and app.shown_seq == ex.driver.snapshot(app.now()).seq

    def step(dt):
        if not plan or not shown(app):
            app._wait = 0
            return
        kind, arg = plan[0]
        if kind == "until" and app.explorer.driver.session.machine.state.value != arg:
            return  # e.g. the lift is held for retain_s before the machine sees it
        if kind == "shot":
            if getattr(app, "_wait", 0) < 3:  # kivy draws the canvas after the tick: 3 steps shown
                app._wait = getattr(app, "_wait", 0) + 1
                return
            app._wait = 0
            app.options.snapshot_dir = out
            app.save_snapshot({"before": 1.0, "drag": 2.0, "after": 3.0}[arg])
        elif kind == "down":
            Window.dispatch("on_mouse_down", arg, 360, "left", {})
        elif kind == "move":
            Window.dispatch("on_mouse_move", arg, 360, {})
        elif kind == "up":
            Window.dispatch("on_mouse_up", arg, 360, "left", {})
        elif kind == "key":
            Window.dispatch("on_key_down", ord(arg), 0, arg, [])
            scene = app.explorer.driver.session.scene
            keys_seen[arg] = {"help": app.help.opacity, "selection": scene.selection_mode,
                              "pan": list(scene.camera.pan), "recording": app.explorer.recorder.active}
        elif kind == "wait_print":
            import glob
            if not glob.glob(out + "/explore-*.png"):
                return
        elif kind == "quit":
            app.stop()
        seen.append(app.explorer.driver.session.machine.state.value)
        plan.pop(0)

    Clock.schedule_interval(step, 1 / 30)

rc = run_window(ExploreOptions(device="mouse", size=(880, 720), observer=Watch(on_start), out_dir=out))
from touchframe.commands.explorer import keys, kivy_app
actions = {"table": sorted(kivy_app.ACTIONS), "bound": sorted(b.action for b in keys.BINDINGS)}
print(json.dumps({"rc": rc, "threads": leaked_threads(), "states": seen, "keys": keys_seen,
                  "actions": actions}))
"""


@pytest.fixture(scope="module")
def mouse_run(tmp_path_factory):
    folder = tmp_path_factory.mktemp("mouse")
    result = run_offscreen(["-c", MOUSE_CHILD, str(folder)], timeout=120)
    shots = {}
    for t, name in ((1.0, "before"), (2.0, "drag"), (3.0, "after")):
        image, _ = read_png((folder / f"snap-{t:06.2f}.png").read_bytes())
        shots[name] = (image.astype(np.int16), json.loads((folder / f"snap-{t:06.2f}.json").read_text()))
    return json.loads(result.stdout.strip().splitlines()[-1]), shots, folder


def _ink_centre_x(image: np.ndarray) -> float:
    ink = image[80:640, 80:800].min(axis=2) < 100  # inside the frame band
    return float(np.nonzero(ink)[1].mean()) + 80


def test_mouse_drag_from_the_left_edge_pans_the_brain(mouse_run):
    status, shots, _ = mouse_run
    assert status["rc"] == 0 and status["threads"] == []
    assert "Translate" in status["states"]
    before, drag, after = shots["before"], shots["drag"], shots["after"]
    assert drag[1]["state"] == "Translate" and after[1]["state"] == "Idle"
    assert after[1]["camera"]["pan"][0] > 20  # mm, to the right (the finger moved 190 px)
    assert _blue(drag[0][:, :200]).sum() > 40  # the translate icon at the edge where the finger went down
    assert _blue(after[0]).sum() == 0
    assert _ink_centre_x(after[0]) > _ink_centre_x(before[0]) + 40


def test_the_action_table_covers_exactly_the_bound_actions(mouse_run):
    actions = mouse_run[0]["actions"]
    assert actions["table"] == actions["bound"]


def test_keys_help_selection_reset_record_and_print(mouse_run):
    status, _, folder = mouse_run
    k = status["keys"]
    assert k["h"]["help"] == 1  # the on-screen help is shown
    assert k["s"]["selection"] is True
    spec = load_scene("sample")
    first = start_camera(spec, spec.bounds(include_tractograms=False), W / H, Settings())
    assert k["0"]["pan"] == pytest.approx(list(first.pan), abs=1e-9)  # the drag's pan undone: the first view
    assert k["r"]["recording"] is False  # the second r stopped it (the first started it)
    logs = list(folder.glob("recording-*.jsonl"))
    assert len(logs) == 1
    log = read_touchlog(logs[0])
    assert log.contacts[0].type == "down" and log.contacts[-1].type == "up"
    assert log.contacts[0].t < 2.0  # time from the start of the recording
    (png,) = folder.glob("explore-*.png")
    image, dpi = read_png(png.read_bytes())
    assert image.shape == (720, 880, 3) and dpi == pytest.approx(300, abs=0.1)
    assert _blue(image.astype(np.int16)).sum() == 0  # a print image has no hints
    assert not list(folder.glob(".*.tmp"))
