"""``touchframe record``: what it writes reads back as the same samples and replays to the same
scene; however it ends (time, Ctrl-C, unplug) the file is a valid log; bad specs leave nothing."""

from __future__ import annotations

import json
import math

import pytest
from conftest import RECORDINGS, ROOT
from fakes import ScriptedTransport

from devices.base import LOST, DeviceError, DeviceStatus
from devices.open import open_device
from touchframe.commands.record import device_header, record_transport
from touchframe.events import Contact
from touchframe.replay import replay
from touchframe.touchlog import read_touchlog

SOURCE = "zoom_top_left.jsonl"  # 1.25 s in real time: short, and it changes the scene


def _same_contacts(a, b) -> None:
    assert len(a) == len(b)
    for p, q in zip(a, b, strict=True):
        assert (p.id, p.type) == (q.id, q.type)
        assert max(abs(p.t - q.t), abs(p.x - q.x), abs(p.y - q.y)) <= 1e-6


def test_recording_a_replayed_log_gives_the_same_log_and_scene(cli, tmp_path):
    out = tmp_path / "rec.jsonl"
    result = cli("record", "--device", f"replay:recordings/{SOURCE}", "--out", str(out))
    assert result.returncode == 0, result.stderr
    source, copy = read_touchlog(RECORDINGS / SOURCE), read_touchlog(out)
    _same_contacts(copy.contacts, source.contacts)
    assert copy.surface == source.surface and copy.max_contacts == source.max_contacts
    assert copy.warnings == ()
    assert copy.header["device"]["spec"] == f"replay:recordings/{SOURCE}"
    final = replay(copy.contacts, copy.surface, max_contacts=copy.max_contacts)[1]
    expected = replay(source.contacts, source.surface, max_contacts=source.max_contacts)[1]
    assert final == expected and final["camera"]["zoom"] > 1.0
    line = result.stdout.strip()
    assert "\n" not in line and line.startswith(f"Recorded {len(source.contacts)} samples over ")
    assert 1.25 <= float(line.split(" over ")[1].split()[0]) < 5.0  # real time: the log's 1.25 s
    assert line.endswith(f"to {out}.")


def test_seconds_stops_early_and_closes_the_touch_that_is_down(cli, tmp_path):
    out = tmp_path / "short.jsonl"
    result = cli("record", "--device", "replay:recordings/tour.jsonl", "--out", str(out),
                 "--seconds", "0.8")
    assert result.returncode == 0, result.stderr
    log = read_touchlog(out)
    assert log.contacts and all(c.t <= 0.8 + 1e-9 for c in log.contacts)
    assert log.contacts[-1].type == "up"  # the finger on the top edge was still down
    assert "closed with an up" in result.stdout and "over 0.80 s" in result.stdout


@pytest.mark.parametrize("spec", ["usb:1234", "nonsense", "hid:", "replay:", "serial:/dev/x",
                                  "recordings/tour.jsonl"])
def test_a_bad_device_spec_is_one_line_exit_2_and_no_file(cli, tmp_path, spec):
    out = tmp_path / "never.jsonl"
    result = cli("record", "--device", spec, "--out", str(out))
    assert result.returncode == 2
    assert result.stderr.count("\n") == 1 and "Traceback" not in result.stderr
    assert result.stderr.startswith("touchframe: error: ")
    assert not out.exists() and list(tmp_path.iterdir()) == []


def test_missing_replay_log_and_raw_from_a_non_hid_device_are_one_line(cli, tmp_path):
    missing = cli("record", "--device", "replay:nope.jsonl", "--out", str(tmp_path / "a.jsonl"))
    raw = cli("record", "--device", f"replay:recordings/{SOURCE}", "--raw", str(tmp_path / "a.hid"))
    bad_dir = cli("record", "--device", f"replay:recordings/{SOURCE}",
                  "--out", str(tmp_path / "no" / "such" / "dir.jsonl"))
    zero = cli("record", "--device", f"replay:recordings/{SOURCE}", "--out",
               str(tmp_path / "z.jsonl"), "--seconds", "0")
    for result in (missing, raw, bad_dir, zero):
        assert result.returncode == 2, result.stderr
        assert result.stderr.count("\n") == 1 and "Traceback" not in result.stderr
    assert "hid:" in raw.stderr and "nope.jsonl" in missing.stderr
    assert list(tmp_path.iterdir()) == []


def test_unknown_spec_lists_the_accepted_forms():
    with pytest.raises(DeviceError) as info:
        open_device("usb:0b8c:0092")
    message = str(info.value)
    assert "\n" not in message
    for form in ("hid:VID:PID", "hid:PATH", "serial://", "replay:LOG.jsonl"):
        assert form in message


# --------------------------------------------------------------- endings, in fake time


class Device(ScriptedTransport):
    """Two touches, then either unplugged (``lost``) or still going when interrupted."""

    surface = None
    max_contacts = 4

    def __init__(self, lose: bool) -> None:
        self.script: list[Contact | DeviceStatus] = [
            Contact(0.00, 7, "down", 0.2, 0.5), Contact(0.05, 8, "down", 0.6, 0.5),
            Contact(0.10, 7, "move", 0.25, 0.5), Contact(0.15, 8, "up", 0.6, 0.5),
            Contact(0.20, 7, "move", 0.3, 0.5)]
        if lose:
            self.script.append(DeviceStatus(0.30, LOST, "unplugged"))
            self.script.append(Contact(0.40, 9, "down", 0.5, 0.5))  # never recorded
        super().__init__()


class Clock:
    def __init__(self, interrupt_at: float = math.inf) -> None:
        self.now = 0.0
        self.interrupt_at = interrupt_at

    def __call__(self) -> float:
        return self.now

    def sleep(self, seconds: float) -> None:
        self.now += seconds
        if self.now >= self.interrupt_at:
            raise KeyboardInterrupt


@pytest.mark.parametrize("lose", [True, False])
def test_unplug_or_ctrl_c_leaves_a_valid_log_with_every_touch_closed(tmp_path, capsys, lose):
    out = tmp_path / "end.jsonl"
    device = Device(lose)
    clock = Clock(interrupt_at=math.inf if lose else 0.5)
    recorder, ended = record_transport(device, "test:device", out, until=5.0, clock=clock,
                                       sleep=clock.sleep, idle_tick=0.01)
    assert ended == ("lost" if lose else "interrupted") and device.stopped
    log = read_touchlog(out)
    assert log.warnings == () and log.max_contacts == 4
    assert (log.surface.width_px, log.surface.height_px, log.surface.has_mm) == (1920, 1080, False)
    assert [(c.id, c.type) for c in log.contacts] == [
        (7, "down"), (8, "down"), (7, "move"), (8, "up"), (7, "move"), (7, "up")]
    last = log.contacts[-1]
    assert (last.x, last.y) == (0.3, 0.5)
    assert last.t == pytest.approx(0.30 if lose else 0.5, abs=0.011)
    assert recorder.samples == 6 and recorder.closed_touches == 1
    err = capsys.readouterr().err
    assert err.count("device lost") == (1 if lose else 0)
    assert replay(log.contacts, log.surface)[1]["state"] == "Idle"


def test_the_file_is_flushed_per_sample_while_recording(tmp_path):
    out = tmp_path / "live.jsonl"
    device = Device(lose=False)
    clock = Clock()
    seen: list[int] = []

    def sleep(seconds: float) -> None:
        clock.sleep(seconds)
        seen.append(len(out.read_text().splitlines()))  # another process reading it now

    record_transport(device, "test:device", out, until=0.5, clock=clock, sleep=sleep)
    assert seen[0] == 2 and max(seen) == 6  # header + first sample at once; all 5 by 0.2 s
    assert json.loads(out.read_text().splitlines()[0])["recorded_by"] == "touchframe record"


def test_the_header_keeps_what_a_replayed_log_said_about_its_device():
    source = open_device(f"replay:{ROOT / 'recordings' / SOURCE}")
    header = device_header("replay:x", source)
    assert header["device"]["kind"] == "smartboard" and header["device"]["max_contacts"] == 2
    assert header["surface"]["width_mm"] == 1150.0


def test_a_scheme_registered_as_an_entry_point_is_opened_by_its_factory(monkeypatch):
    import devices.open as opening

    made: list[str] = []

    class EntryPoint:
        name, value = "fake", "somewhere:factory"

        def load(self):
            return lambda spec: made.append(spec) or Device(lose=False)

    monkeypatch.setattr(opening, "entry_points", lambda group: [EntryPoint()] if group == opening.GROUP
                        else [])
    assert isinstance(open_device("fake:thing?x=1"), Device) and made == ["fake:thing?x=1"]
    assert open_device(f"replay:{ROOT / 'recordings' / SOURCE}").max_contacts == 2  # built-in fallback


class TinyBoard:
    """Just enough of a hidapi device: the SMART descriptor and a few reports, then silence."""

    def __init__(self) -> None:
        from devices.hid.digitizer import make_stream
        from touchframe.commands.bench.devices import fixture

        self.rdesc = fixture("smart_0b8c_0092.rdesc.hex")
        self.reports = make_stream(self.rdesc, 30, 2)

    def open(self, vid: int, pid: int) -> None:
        pass

    def open_path(self, path: bytes) -> None:
        pass

    def get_report_descriptor(self) -> list[int]:
        return list(self.rdesc)

    def send_feature_report(self, data: list[int]) -> int:
        return len(data)

    def get_manufacturer_string(self) -> str:
        return "SMART Technologies"

    def get_product_string(self) -> str:
        return "Board"

    def read(self, size: int, timeout_ms: int = 0) -> list[int]:
        if self.reports:
            return list(self.reports.pop(0))
        import time

        time.sleep(0.002)
        return []

    def close(self) -> None:
        pass


def test_raw_records_a_hid_device_as_a_hid_recorder_file(tmp_path, monkeypatch, capsys):
    import argparse

    import devices.open as opening
    from devices.hid.recorder import HidRecording
    from devices.hid.transport import HidTransport
    from touchframe.commands.record import run as run_record

    board = TinyBoard()
    sent = list(board.reports)
    monkeypatch.setattr(opening, "open_hid",
                        lambda spec: HidTransport(0x0B8C, 0x0092, opener=lambda: board))
    out = tmp_path / "board.hid"
    args = argparse.Namespace(device="hid:0b8c:0092", out=None, raw=str(out), seconds=0.3)
    assert run_record(args) == 0
    recording = HidRecording.from_path(out)
    assert recording.rdesc == board.rdesc and [e.data for e in recording.events] == sent
    line = capsys.readouterr().out
    assert line.startswith(f"Recorded {len(sent)} HID reports over 0.3") and line.count("\n") == 1


def test_specs_make_the_transport_they_name_without_opening_anything():
    from devices.hid.transport import HidTransport
    from devices.serial import SerialTransport

    by_ids = open_device("hid:0b8c:0092")
    assert isinstance(by_ids, HidTransport) and (by_ids.vid, by_ids.pid, by_ids.path) == (0x0B8C, 0x92, None)
    by_path = open_device("hid:/dev/hidraw3")
    assert isinstance(by_path, HidTransport) and by_path.path == "/dev/hidraw3"
    assert isinstance(open_device("serial:///dev/ttyUSB0?protocol=w8001"), SerialTransport)
    with pytest.raises(DeviceError) as info:
        open_device("serial:///dev/ttyUSB0?protocol=nope")
    assert "\n" not in str(info.value)
