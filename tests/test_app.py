"""The explorer's logic without a window: clock, frame-accurate driving, key moments, keys,
recording, the bundled tour, the display check."""

from __future__ import annotations

import pytest
from conftest import RECORDINGS, ROOT

from devices.logreplay import LogReplay
from touchframe.commands.explorer import keys
from touchframe.commands.explorer.headless import _transitions, bundled_tour
from touchframe.commands.explorer.loop import Driver, ReplayClock, key_moments
from touchframe.commands.explorer.recording import Recording
from touchframe.events import DOWN, MOVE, UP, Contact
from touchframe.replay import Session, replay
from touchframe.scene import Bounds, Scene
from touchframe.settings import Settings
from touchframe.touchlog import read_touchlog

TOUR = RECORDINGS / "tour.jsonl"


def _session(source: LogReplay) -> Session:
    return Session(Settings(), source.surface, Scene(bounds=Bounds(), aspect=source.surface.aspect),
                   source.max_contacts)


def test_replay_clock_speed_pause_and_resume():
    clock = ReplayClock(speed=4.0, start=10.0)
    assert clock.now(10.5) == pytest.approx(2.0)
    clock.pause(11.0)
    assert clock.now(20.0) == pytest.approx(4.0)  # paused: the source time stands still
    clock.resume(30.0)
    assert clock.now(30.25) == pytest.approx(5.0)  # and goes on from where it stood
    with pytest.raises(ValueError):
        ReplayClock(speed=0.0)


def test_driver_in_frame_steps_ends_where_the_whole_replay_ends():
    _, final, _ = replay(LogReplay.from_path(TOUR).log.contacts, LogReplay.from_path(TOUR).surface,
                         max_contacts=2)
    source = LogReplay.from_path(TOUR)
    driver = Driver(_session(source), source)
    driver.start()
    t, seqs = 0.0, []
    while not driver.finished:
        t += 1 / 60 * 3  # 60 fps at --speed 3
        driver.advance(t)
        seqs.append(driver.snapshot(t).seq)
    driver.settle()
    assert driver.session.final() == final
    assert driver.samples == len(source.log.contacts)
    assert seqs == sorted(seqs) and seqs[-1] > 100  # the scene changed in many frames, never backwards


@pytest.mark.parametrize("t", [0.95, 3.0, 6.5, 10.2, 15.5])
def test_a_snapshot_is_the_scene_at_exactly_its_time(t):
    """Frame-accurate: the frame at t shows what a session fed every sample <= t shows."""
    source = LogReplay.from_path(TOUR)
    driver = Driver(_session(source), source)
    driver.start()
    for step in (0.4 * t, 0.9 * t, t):  # any frame times before
        driver.advance(step)
    snap = driver.snapshot(t)
    reference = _session(source)
    for c in source.log.contacts:
        if c.t <= t:
            reference.push(c)
    reference.tick(t)
    assert snap.scene == reference.scene
    assert snap.overlay == reference.machine.overlay()
    assert snap.input_t == max(c.t for c in source.log.contacts if c.t <= t)


def test_key_moments_of_the_tour_fall_inside_their_gestures():
    source = LogReplay.from_path(TOUR)
    transitions = _transitions(source, Settings(), Scene(aspect=source.surface.aspect))
    moments = key_moments(transitions, source.duration, 5)
    assert [s for _, s in moments] == ["Translate", "Zoom", "BoxPlace", "BoxDrag", "PlaneDrag"]
    for t, state in moments:
        entered = [s for tt, s in transitions if tt <= t][-1]
        assert entered == state, (t, state)


def test_snapshot_seq_stays_when_nothing_changes():
    source = LogReplay.from_path(TOUR)
    driver = Driver(_session(source), source)
    driver.start()
    driver.advance(0.1)  # before the first touch (0.5 s)
    a = driver.snapshot(0.1).seq
    driver.advance(0.3)
    assert driver.snapshot(0.3).seq == a


def test_keys_table_and_help():
    assert keys.action_for("H") == "help" and keys.action_for("f1") == "help"
    assert keys.action_for("escape") == "quit" and keys.action_for("x") is None
    text = keys.help_text(mouse=True)
    assert len(text.splitlines()) == len(keys.BINDINGS) + 1
    assert all(b.help in text for b in keys.BINDINGS)
    assert len({k for b in keys.BINDINGS for k in b.keys}) == sum(len(b.keys) for b in keys.BINDINGS)


def test_recording_shifts_time_skips_half_touches_and_closes_open_ones(tmp_path):
    source = LogReplay.from_path(TOUR)
    rec = Recording(tmp_path / "r.jsonl", source.surface, t0=10.0, device={"spec": "mouse"})
    rec.write(Contact(10.1, 7, MOVE, 0.2, 0.2))  # a touch begun before the recording: skipped
    rec.write(Contact(10.5, 1, DOWN, 0.5, 0.5))
    rec.write(Contact(10.6, 1, MOVE, 0.6, 0.5))
    rec.write(Contact(10.7, 7, UP, 0.2, 0.2))
    line = rec.close(11.0)
    log = read_touchlog(tmp_path / "r.jsonl")
    assert [(c.t, c.id, c.type) for c in log.contacts] == [
        (pytest.approx(0.5), 1, DOWN), (pytest.approx(0.6), 1, MOVE), (pytest.approx(1.0), 1, UP)]
    assert log.surface == source.surface
    assert "3 samples" in line and "r.jsonl" in line


def test_bundled_tour_is_the_recordings_tour():
    assert bundled_tour().read_bytes() == (ROOT / "recordings" / "tour.jsonl").read_bytes()


def test_display_check(tmp_path):
    import socket

    from touchframe.commands.explorer.window_system import no_display_reason

    unset = no_display_reason({}, "linux", str(tmp_path))
    assert unset == "no display (DISPLAY and WAYLAND_DISPLAY are not set)"
    assert no_display_reason({"SDL_VIDEODRIVER": "offscreen"}, "linux") is None
    assert no_display_reason({}, "darwin") is None
    # a DISPLAY nobody answers (a stopped Xvfb): headless, and it says why
    stale = no_display_reason({"DISPLAY": ":7"}, "linux", str(tmp_path))
    assert stale == "no display (DISPLAY=:7: nothing answers there)"
    with socket.socket(socket.AF_UNIX, socket.SOCK_STREAM) as server:  # an X server's socket
        server.bind(str(tmp_path / "X7"))
        server.listen(1)
        assert no_display_reason({"DISPLAY": ":7.0"}, "linux", str(tmp_path)) is None
        assert no_display_reason({"WAYLAND_DISPLAY": str(tmp_path / "X7")}, "linux", str(tmp_path)) is None
    assert no_display_reason({"DISPLAY": "garbage"}, "linux", str(tmp_path)) is not None


def test_explore_rejects_bad_arguments_in_one_line(cli):
    result = cli("explore", "--headless", "--speed", "-1")
    assert result.returncode == 2
    assert result.stderr.strip() == "touchframe: error: --speed must be a positive number, got -1.0"
    result = cli("explore", "--headless", "--replay", "no/such.jsonl")
    assert result.returncode == 2 and result.stderr.count("\n") == 1 and "no such file" in result.stderr
    result = cli("explore", "--headless", "--renderer", "nope")
    assert result.returncode == 2 and result.stderr.startswith("touchframe: error: unknown renderer 'nope'")
    assert result.stderr.count("\n") == 1
    a_file = ROOT / "pyproject.toml"
    result = cli("explore", "--headless", "--out", str(a_file / "frames"))  # checked before any work
    assert result.returncode == 2 and result.stderr.count("\n") == 1 and "is not a folder" in result.stderr


def test_pointer_events_become_contacts():
    from devices.mouse import MouseEmulator
    from touchframe.commands.explorer.pointer import pointer_contacts
    from touchframe.touch_surface import Surface

    emu = MouseEmulator(Surface(880, 720))
    down = pointer_contacts(emu, True, "left", 0, DOWN, 0.02, 0.5, 1.0)
    move = pointer_contacts(emu, True, "left", 0, MOVE, 0.2, 0.5, 1.1)
    up = pointer_contacts(emu, True, "left", 0, UP, 0.2, 0.5, 1.2)
    assert [(c.type, c.x) for c in down + move + up] == [(DOWN, 0.02), (MOVE, 0.2), (UP, 0.2)]
    assert len({c.id for c in down + move + up}) == 1
    assert pointer_contacts(emu, True, "scrollup", 0, DOWN, 0.5, 0.5, 1.3) == []
    touch = pointer_contacts(None, False, "", 42, MOVE, 1.2, -0.1, 2.0)
    assert touch == [Contact(2.0, 42, MOVE, 1.0, 0.0)]  # clamped to the surface
