"""The live loop: a device-driven session ends where a replay of the same samples ends, and a
lost device cancels the gesture once, with one line, while the loop keeps going."""

from __future__ import annotations

import pytest
from conftest import RECORDINGS
from fakes import ScriptedTransport

from devices.base import BACK, LOST, DeviceStatus
from devices.logreplay import LogReplay
from touchframe.events import Contact
from touchframe.live import run_live
from touchframe.replay import Session, replay
from touchframe.scene import Scene
from touchframe.settings import Settings
from touchframe.touch_surface import Surface


class FakeClock:
    """Time that only moves when the loop sleeps: a 17 s log runs in milliseconds."""

    def __init__(self) -> None:
        self.now = 100.0  # any origin: the loop counts from its start

    def __call__(self) -> float:
        return self.now

    def sleep(self, seconds: float) -> None:
        self.now += seconds


def _session(surface: Surface, max_contacts: int | None, states: list | None = None) -> Session:
    on_item = None
    if states is not None:
        def on_item(t, item):
            if hasattr(item, "target"):
                states.append(item.target.value)
    return Session(Settings(), surface, Scene(aspect=surface.aspect), max_contacts, on_item=on_item)


@pytest.mark.parametrize("idle_tick", [0.004, 0.25])
def test_live_replay_of_the_tour_ends_in_the_same_scene_as_replay(idle_tick):
    source = LogReplay.from_path(RECORDINGS / "tour.jsonl")
    _, expected, _ = replay(source.log.contacts, source.surface, max_contacts=source.max_contacts)
    session = _session(source.surface, source.max_contacts)
    clock = FakeClock()
    lines: list[str] = []
    result = run_live(source, session, on_status=lines.append, clock=clock, sleep=clock.sleep,
                      idle_tick=idle_tick)
    assert session.final() == expected
    assert expected["state"] == "Idle" and expected["selection_mode"] is False
    assert result.finished and result.samples == len(source.log.contacts)
    assert lines == [] and result.lost == 0
    assert not source._started  # the loop stopped its transport


class FlakyDevice(ScriptedTransport):
    """Two fingers down and moving, then unplugged mid-gesture (it says so three times),
    then back, then one finger taps; a surface of unknown size."""

    surface = None
    max_contacts = 2

    def __init__(self) -> None:
        self.script: list[Contact | DeviceStatus] = [
            Contact(0.00, 1, "down", 0.3, 0.5), Contact(0.10, 2, "down", 0.7, 0.5),
            *(Contact(0.10 + 0.01 * i, 2, "move", 0.7 + 0.005 * i, 0.5) for i in range(1, 20)),
            DeviceStatus(0.35, LOST, "read error: device disconnected"),
            DeviceStatus(0.40, LOST, "read error: device disconnected"),
            DeviceStatus(0.45, LOST, "still gone"),
            DeviceStatus(1.00, BACK, "reconnected"),
            Contact(1.10, 1, "down", 0.5, 0.5), Contact(1.50, 1, "up", 0.5, 0.5),
        ]
        super().__init__()


def test_a_lost_device_cancels_the_gesture_once_and_the_loop_carries_on():
    device = FlakyDevice()
    states: list[str] = []
    session = _session(Surface(), device.max_contacts, states)
    clock = FakeClock()
    lines: list[str] = []
    seen: list[str] = []

    def watch(t: float) -> None:  # the state right after the loss, before anything else
        clock.sleep(t)
        if 0.36 < clock.now - 100.0 < 0.9:
            seen.append(session.machine.state.value)

    result = run_live(device, session, until=3.0, on_status=lines.append, clock=clock,
                      sleep=watch, idle_tick=0.01)
    assert device.started and device.stopped
    assert result.lost == 1 and result.back == 1 and result.samples == 23
    assert len(lines) == 2
    assert lines[0].startswith("touchframe: device lost at 0.35 s") and "\n" not in lines[0]
    assert "cancelled" in lines[0] and lines[1].startswith("touchframe: device back at 1.00 s")
    assert "RST" in states[: states.index("Idle")]  # the gesture was under way when it went
    assert seen and set(seen) == {"Idle"}
    assert session.machine.state.value == "Idle"  # and after the tap too
    assert result.elapsed == 3.0 and not result.finished


def test_the_default_report_is_one_line_on_stderr(capsys):
    device = FlakyDevice()
    clock = FakeClock()
    run_live(device, _session(Surface(), 2), until=2.0, clock=clock, sleep=clock.sleep)
    err = capsys.readouterr().err.splitlines()
    assert sum("device lost" in line for line in err) == 1
    assert sum("device back" in line for line in err) == 1


def test_the_transport_is_stopped_when_the_loop_is_interrupted():
    device = FlakyDevice()
    clock = FakeClock()

    def interrupt(seconds: float) -> None:
        raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        run_live(device, _session(Surface(), 2), until=2.0, clock=clock, sleep=interrupt)
    assert device.stopped


def test_live_does_not_import_devices():
    import ast
    import inspect

    import touchframe.live as live

    tree = ast.parse(inspect.getsource(live))
    names = [n.module or "" for n in ast.walk(tree) if isinstance(n, ast.ImportFrom)]
    names += [a.name for n in ast.walk(tree) if isinstance(n, ast.Import) for a in n.names]
    assert not [n for n in names if n.split(".")[0] == "devices"]
