"""The explorer window's parts that need no kivy: the snapshot hold the window tests stand on,
the record switch, the collaborators and actions (``explorer``), and that none of it loads kivy."""

from __future__ import annotations

import dataclasses
import json
import subprocess
import sys

import numpy as np
import pytest
from conftest import RECORDINGS, ROOT

from devices.logreplay import LogReplay
from renderers.png import read_png
from touchframe.camera import Camera
from touchframe.commands.explorer.explorer import STATUS_S, Explorer, build, write_print
from touchframe.commands.explorer.hold import DRAW_TICKS, FULL_DETAIL, SnapshotHold
from touchframe.commands.explorer.loop import ReplayClock
from touchframe.commands.explorer.options import ExploreOptions
from touchframe.commands.explorer.recording import Recorder
from touchframe.data.from_toml import load_scene
from touchframe.events import DOWN, MOVE, UP, Contact
from touchframe.touch_surface import Surface
from touchframe.touchlog import read_touchlog
from touchframe.view_framing import view_rotation

TOUR = RECORDINGS / "tour.jsonl"
PREVIEW = "preview (voxel stride 2)"


# -- the snapshot hold --------------------------------------------------------------------------

def test_hold_stops_at_each_time_until_its_frame_is_up_at_full_detail_then_waits_for_the_draw():
    hold = SnapshotHold((2.0, 1.0))
    assert hold.times == [1.0, 2.0] and hold.pending
    assert hold.source_time(0.5) == 0.5 and hold.held is None
    assert hold.after_frame(1, FULL_DETAIL, 1) is None  # nothing is held: nothing to save
    assert hold.source_time(1.3) == 1.0 and hold.held == 1.0  # the clock passed 1.0: held there
    assert hold.source_time(1.3) == 1.0  # every tick while held shows the held time
    assert hold.after_frame(4, FULL_DETAIL, 5) is None  # on screen: an older snapshot
    assert hold.after_frame(5, PREVIEW, 5) is None  # the right one, but not at full detail
    assert hold.after_frame(5, FULL_DETAIL, 5) is None  # up now; kivy draws it after this tick
    for _ in range(DRAW_TICKS - 1):
        assert hold.after_frame(5, FULL_DETAIL, 5) is None
    assert hold.after_frame(5, FULL_DETAIL, 5) == 1.0  # DRAW_TICKS ticks later: save the pixels
    assert hold.held is None and hold.times == [2.0] and hold.pending
    assert hold.source_time(1.6) == 1.6  # resumed: the source time goes on
    assert hold.source_time(2.0) == 2.0 and hold.held == 2.0
    assert [hold.after_frame(6, FULL_DETAIL, 6) for _ in range(DRAW_TICKS + 1)][-1] == 2.0
    assert not hold.pending and hold.source_time(9.0) == 9.0


def test_hold_with_the_replay_clock_as_the_window_ticks():
    """The window's tick at 60 Hz, a replay at x8, frames that take 3 ticks: every snapshot is
    saved at exactly its time, and the clock resumes where it was held."""
    hold, clock = SnapshotHold((0.3, 1.0, 1.05)), ReplayClock(8.0, 0.0)
    saved, shown_seq, seq, rendering, last_t = [], -1, 0, None, None
    for tick in range(400):
        wall = tick / 60.0
        t = hold.source_time(clock.now(wall))
        if hold.held is not None:
            clock.pause(wall)
        if t != last_t:
            seq += 1  # the scene changes with time (a replay in motion)
            rendering, last_t = (seq, tick + 3), t
        if rendering is not None and tick >= rendering[1]:
            shown_seq, rendering = rendering[0], None
        shot = hold.after_frame(shown_seq, FULL_DETAIL, seq)
        if shot is not None:
            saved.append((shot, t))
            clock.resume(wall)
    assert saved == [(0.3, 0.3), (1.0, 1.0), (1.05, 1.05)]
    assert clock.paused_at is None and clock.now(400 / 60) > 1.05


# -- the record switch --------------------------------------------------------------------------

def test_recorder_toggles_and_says_every_outcome_in_one_line(tmp_path):
    said: list[str] = []
    recorder = Recorder("mouse", said.append)
    surface = Surface(880, 720)
    recorder.write(Contact(0.5, 1, DOWN, 0.5, 0.5))  # not recording: dropped
    recorder.toggle(tmp_path / "out", surface, 1.0)
    assert recorder.active and said[-1].startswith("touchframe: recording to ")
    recorder.write(Contact(1.5, 1, DOWN, 0.5, 0.5))
    recorder.write(Contact(1.6, 1, MOVE, 0.6, 0.5))
    path = recorder.recording.path
    recorder.toggle(tmp_path / "out", surface, 2.0)
    assert not recorder.active and said[-1] == f"touchframe: recorded 3 samples over 1.0 s to {path}"
    log = read_touchlog(path)
    assert [(c.id, c.type) for c in log.contacts] == [(1, DOWN), (1, MOVE), (1, UP)]  # up at stop: 3 samples
    assert log.header["device"] == {"spec": "mouse"}
    a_file = tmp_path / "a-file"
    a_file.write_text("")
    recorder.toggle(a_file / "sub", surface, 3.0)
    assert not recorder.active and said[-1].startswith(f"touchframe: cannot record into {a_file / 'sub'}: ")
    recorder.start(a_file / "r.jsonl", surface, 3.0)
    assert not recorder.active and said[-1].startswith("touchframe: cannot record to ")
    assert all("\n" not in line for line in said)
    recorder.stop(4.0)  # not recording: nothing happens
    assert len(said) == 4


# -- the collaborators and the actions ------------------------------------------------------------

@pytest.fixture(scope="module")
def sample():
    spec = load_scene("sample")
    return spec, spec.bounds(include_tractograms=False)


def _mouse_explorer(sample, tmp_path) -> Explorer:
    spec, bounds = sample
    ex = build(ExploreOptions(out_dir=str(tmp_path)), spec, bounds, None, "mouse", None, (880, 720))
    assert ex.emulator is not None and ex.worker.size == (880, 720) and not ex.worker.alive
    return ex


def test_the_mouse_is_the_input_once_the_clock_runs_and_is_recorded(sample, tmp_path, capsys):
    ex = _mouse_explorer(sample, tmp_path)
    assert ex.driver.session.surface == Surface(880, 720)  # the window is the mouse's surface
    ex.pointer(True, "left", 0, DOWN, 0.5, 0.5, 0.0)
    assert ex.driver.samples == 0  # before the clock starts: nothing
    ex.clock = ReplayClock(1.0, 100.0)
    ex.toggle_record(100.0)
    assert ex.recorder.active and "● recording to" in ex.info_text(100.0)
    ex.pointer(True, "left", 0, DOWN, 0.02, 0.5, 100.1)  # the left edge: Border
    for i, x in enumerate((0.05, 0.1, 0.15, 0.2)):
        ex.pointer(True, "left", 0, MOVE, x, 0.5, 100.2 + 0.05 * i)
    ex.driver.advance(ex.now(100.4))
    assert ex.driver.session.machine.state.value == "Translate"
    ex.pointer(True, "left", 0, UP, 0.2, 0.5, 100.5)
    ex.toggle_record(101.0)
    assert not ex.recorder.active
    (log_path,) = tmp_path.glob("recording-*.jsonl")
    assert [c.type for c in read_touchlog(log_path).contacts] == [DOWN, MOVE, MOVE, MOVE, MOVE, UP]
    assert "touchframe: recording to" in capsys.readouterr().err  # a status line goes to stderr too


def test_view_actions_resize_and_status_line(sample, tmp_path, capsys):
    ex = _mouse_explorer(sample, tmp_path)
    session = ex.driver.session
    start = session.scene.camera
    assert start == ex.start_camera  # the sample's first view: framed, oblique
    assert start.rotation == pytest.approx(view_rotation("oblique"))
    session.scene = dataclasses.replace(session.scene, camera=Camera(pan=(5.0, 0.0), zoom=2.0))
    ex.reset_view()
    assert ex.driver.session.scene.camera == start
    ex.toggle_selection()
    assert ex.driver.session.scene.selection_mode is True
    ex.toggle_pause(0.0)  # not a replay: no pause
    assert ex.clock is None
    before = ex.driver.session.scene
    ex.resize_mouse(440, 720, 1.0)
    assert ex.driver.session.surface == Surface(440, 720)
    assert ex.driver.session.scene.aspect == pytest.approx(440 / 720) != before.aspect
    assert ex.driver.session.scene.selection_mode is True  # the scene goes on, resized
    ex.resize_mouse(0, 0, 1.0)  # a minimised window: kept as it was
    assert ex.driver.session.surface == Surface(440, 720)
    ex.status.say("touchframe: saved something")
    now = ex.status.until - STATUS_S
    assert ex.info_text(now).endswith("saved something")
    assert "saved something" not in ex.info_text(now + STATUS_S + 0.1)
    assert capsys.readouterr().err == "touchframe: saved something\n"


def test_replay_explorer_ignores_the_window_and_pauses(sample, tmp_path):
    spec, bounds = sample
    options = ExploreOptions(replay=str(TOUR), speed=2.0, snapshots=(1.0,), snapshot_dir=str(tmp_path))
    ex = build(options, spec, bounds, LogReplay.from_path(TOUR), f"replay:{TOUR}", None, (880, 720))
    assert ex.is_replay and ex.emulator is None and ex.driver.session.surface.width_px == 1920
    ex.start_replay(10.0)
    assert ex.clock is not None and ex.now(10.5) == pytest.approx(1.0)
    ex.pointer(True, "left", 0, DOWN, 0.5, 0.5, 10.5)
    assert ex.driver.samples == 0  # the log is the input, not the window's mouse
    ex.toggle_pause(10.25)
    assert ex.info_text(20.0).endswith("replay 0.5 s x2 (paused)")
    ex.toggle_pause(11.0)
    assert ex.clock.paused_at is None and ex.now(11.0) == pytest.approx(0.5)
    assert ex.info_text(11.4).endswith("replay 1 s x2")  # running: whole seconds (fewer redraws)
    ex.hold.source_time(1.2)
    ex.clock.pause(11.3)
    assert ex.info_text(11.3).endswith("replay 1.0 s x2")  # held for a snapshot: its time, no "paused"


def test_the_info_line_says_what_each_person_at_a_shared_wall_does(sample, tmp_path):
    """A multi-user log: the window's line names both people busy at once, not only the last
    one to act; a one-person replay (the tour) has no such line."""
    spec, bounds = sample
    log = RECORDINGS / "people_pan_and_plane.jsonl"
    ex = build(ExploreOptions(replay=str(log), out_dir=str(tmp_path)), spec, bounds, LogReplay.from_path(log),
               f"replay:{log}", None, (880, 720))
    ex.driver.start()
    ex.driver.advance(1.5)
    assert "1: pan · 2: plane x" in ex.info_text(0.0).splitlines()
    ex.driver.advance(3.0)
    assert not any(": pan" in line or ": edge" in line for line in ex.info_text(0.0).splitlines())
    tour = build(ExploreOptions(replay=str(TOUR), out_dir=str(tmp_path)), spec, bounds,
                 LogReplay.from_path(TOUR), f"replay:{TOUR}", None, (880, 720))
    tour.driver.start()
    tour.driver.advance(1.5)
    assert tour.driver.session.crowd is None and "1: " not in tour.info_text(0.0)


def test_snapshot_and_print_files(sample, tmp_path):
    ex = _mouse_explorer(sample, tmp_path)
    ex.options.snapshot_dir = str(tmp_path / "snaps")
    image = np.zeros((4, 6, 3), np.uint8)
    image[0, 0] = 255
    ex.write_snapshot(1.5, image)
    got, _ = read_png((tmp_path / "snaps" / "snap-001.50.png").read_bytes())
    assert np.array_equal(got, image)
    scene = json.loads((tmp_path / "snaps" / "snap-001.50.json").read_text())
    assert scene["state"] == "Idle"
    line = write_print(tmp_path / "prints" / "p.png", image, None)
    assert line == f"touchframe: saved the print image {tmp_path / 'prints' / 'p.png'} (6x4)"
    assert read_png((tmp_path / "prints" / "p.png").read_bytes())[1] == pytest.approx(300, abs=0.1)
    failed = write_print(tmp_path / "x.png", None, "out of memory")
    assert failed == "touchframe: print image failed: out of memory"
    (tmp_path / "a-file").write_text("")
    assert write_print(tmp_path / "a-file" / "p.png", image, None).startswith(
        f"touchframe: cannot write {tmp_path / 'a-file' / 'p.png'}: ")


# -- no thread outlives the frame maker ---------------------------------------------------------

@pytest.mark.gl
def test_a_short_multi_user_replay_leaves_no_index_thread_behind(tmp_path):
    """``explore --headless --replay`` of a short people log ends before the sample's selection
    indexes are built: releasing the frame maker stops their builds and joins the threads, so
    none (daemon or not) outlives it, and the grid that was being built is not half saved."""
    code = f"""
import threading
from touchframe.commands.explorer.headless import run_headless
run_headless("sample", {str(RECORDINGS / "people_camera_conflict.jsonl")!r}, {str(tmp_path / "out")!r},
             say=lambda line: None)
print([(t.name, t.daemon) for t in threading.enumerate() if t is not threading.main_thread()])
"""
    result = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True,
                            timeout=300)
    assert result.returncode == 0, result.stderr[-2000:]
    assert result.stdout.strip().splitlines()[-1] == "[]"
    assert (tmp_path / "out" / "final.png").exists()


# -- device flags beside the mouse ---------------------------------------------------------------

def test_a_device_flag_beside_the_mouse_is_one_line_exit_2_before_any_window():
    """The one check of device flags (``devices.open.given_options``) refuses --tuio-allow for
    the mouse in the words it uses for a device kind, exit 2, and kivy is never loaded. The
    display probe says "a display" so ``explore`` takes the window path even where there is none."""
    code = """
import sys
import touchframe.commands.explorer.window_system as ws
ws.no_display_reason = lambda: None
from touchframe.commands.main import main
rc = main(["explore", "--device", "mouse", "--tuio-allow", "10.0.0.1"])
print(rc, sorted(m for m in sys.modules if m.split(".")[0] == "kivy"))
"""
    result = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True,
                            timeout=120)
    assert result.stdout.strip().splitlines()[-1] == "2 []", (result.stdout, result.stderr[-2000:])
    assert result.stderr.splitlines() == ["touchframe: error: --tuio-allow does not apply to the mouse"]


def test_device_flags_are_checked_in_one_place_with_the_same_words():
    from devices.base import DeviceError
    from devices.open import given_options, open_device

    assert given_options({"allow": None, "surface": None}, lambda name: False, "the mouse") == {}
    with pytest.raises(DeviceError, match=r"^--tuio-allow does not apply to the mouse$"):
        given_options({"surface": (1.0, 2.0), "allow": "10.0.0.1"}, lambda name: False, "the mouse")
    with pytest.raises(DeviceError, match=r"^--tuio-allow does not apply to replay devices$"):
        open_device(f"replay:{TOUR}", allow="10.0.0.1")


# -- kivy stays out until a window opens -------------------------------------------------------

def test_help_and_the_app_modules_do_not_load_kivy():
    code = """
import sys
from touchframe.commands.main import main
for argv in (["--help"], ["explore", "--help"], ["bench", "app", "--help"]):
    try:
        main(argv)
    except SystemExit:
        pass
import touchframe.commands.bench.app, touchframe.commands.explore
import touchframe.commands.explorer.explorer, touchframe.commands.explorer.headless
import touchframe.commands.explorer.hold, touchframe.commands.explorer.window
print(sorted(m for m in sys.modules if m.split(".")[0] == "kivy"))
"""
    result = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True,
                            timeout=120)
    assert result.returncode == 0, result.stderr[-2000:]
    assert result.stdout.strip().splitlines()[-1] == "[]"
