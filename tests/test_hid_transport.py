"""The hidapi transport, with a stand-in for ``hid.device`` that plays the real SMART bytes.

No board is attached here, so ``FakeBoard`` plays the reports of the hid-recorder fixture
through the same methods hidapi's device object has (open, read with a timeout,
get_report_descriptor, send_feature_report, close), and can be unplugged mid-stream (read
raises OSError, opening fails) and plugged back.  Its clock is the recording's: each report
is read "at" its recorded time, so the contacts are exactly what ``devices decode`` gives
and the gesture machine sees the recorded session.
"""

from __future__ import annotations

import threading
import time
from pathlib import Path

import pytest
from conftest import ROOT

from devices.base import BACK, LOST, DeviceError, DeviceStatus, Transport
from devices.hid import transport as transport_module
from devices.hid.digitizer import DigitizerDecoder
from devices.hid.recorder import HidRecording, decode_recording, record_hid
from devices.hid.transport import HidTransport, enumerate_digitizers, hid_module
from touchframe.commands.devices.list import run as run_list
from touchframe.console import UserError
from touchframe.events import Contact
from touchframe.replay import Session, trace_json
from touchframe.scene import Scene
from touchframe.settings import Settings

FIXTURE = ROOT / "devices" / "hid" / "fixtures" / "smart_two_fingers.hid"
RECORDING = HidRecording.from_path(FIXTURE)
PLANE_DRAG_T = 1.95  # both fingers down, the second one dragging the x plane


class FakeBoard:
    """The SMART board as hidapi shows it; ``unplug_at`` (a time) makes a read fail there,
    after which ``replug_after`` open attempts fail before the board is back.
    ``contact_max`` is what it answers to the Contact Count Maximum feature request (None:
    the request fails).  The real SMART board's answer is not documented anywhere we could
    find, so the default stand-in fails the request and the descriptor's range (10) stays."""

    def __init__(self, unplug_at: float | None = None, replug_after: int = 2,
                 rdesc: bytes = RECORDING.rdesc, contact_max: int | None = None) -> None:
        self.rdesc = rdesc
        self.contact_max = contact_max
        self.asked: list[tuple[int, int]] = []
        self.script = [(e.t, e.data) for e in RECORDING.events]
        self.pos = 0
        self.now = 0.0
        self.offset = 0.0
        self.unplug_at = unplug_at
        self.replug_after = replug_after
        self.plugged = True
        self.failed_opens = 0
        self.opened: list[tuple] = []
        self.features: list[bytes] = []
        self.done = threading.Event()

    def clock(self) -> float:
        return self.now

    def device(self) -> FakeDevice:
        return FakeDevice(self)

    def attempt(self, how: tuple) -> None:
        if not self.plugged:
            self.now += 1.0  # the transport waits a second between tries
            self.failed_opens += 1
            if self.failed_opens <= self.replug_after:
                raise OSError("open failed")
            self.plugged = True
            self.offset = self.now + 0.5 - self.script[self.pos][0]
        self.opened.append(how)

    def read(self) -> list[int]:
        if self.pos >= len(self.script):
            self.done.set()
            time.sleep(0.001)
            return []  # a read timeout: nobody touches the board
        t, data = self.script[self.pos]
        if self.unplug_at is not None and t >= self.unplug_at:
            self.unplug_at = None
            self.plugged = False
            raise OSError("read error")
        self.pos += 1
        self.now = t + self.offset
        return list(data)


class FakeDevice:
    """``hid.device``'s methods, as the transport uses them."""

    def __init__(self, board: FakeBoard) -> None:
        self.board = board
        self.is_open = False

    def open(self, vid: int, pid: int) -> None:
        self.board.attempt(("open", vid, pid))
        self.is_open = True

    def open_path(self, path: bytes) -> None:
        self.board.attempt(("open_path", path))
        self.is_open = True

    def get_report_descriptor(self) -> list[int]:
        return list(self.board.rdesc)

    def send_feature_report(self, data: list[int]) -> int:
        self.board.features.append(bytes(data))
        return len(data)

    def get_feature_report(self, report_id: int, size: int) -> list[int]:
        self.board.asked.append((report_id, size))
        if self.board.contact_max is None:
            raise OSError("get_feature_report failed")
        return [report_id, self.board.contact_max][:size]

    def get_manufacturer_string(self) -> str:
        return "SMART Technologies Inc."

    def get_product_string(self) -> str:
        return "SMART Board"

    def read(self, size: int, timeout_ms: int = 0) -> list[int]:
        if not self.is_open:
            raise ValueError("not open")
        return self.board.read()

    def close(self) -> None:
        self.is_open = False


def reader_threads() -> list[threading.Thread]:
    return [t for t in threading.enumerate() if t.name.startswith("hid-reader")]


def run_board(board: FakeBoard, **kwargs) -> tuple[HidTransport, list[Contact | DeviceStatus]]:
    transport = HidTransport(0x0B8C, 0x0092, opener=board.device, clock=board.clock,
                             reconnect_s=0.001, **kwargs)
    transport.start()
    try:
        assert board.done.wait(5.0), "the fake board was not read to the end"
        items = transport.poll()
    finally:
        transport.stop()
    return transport, items


def session_path(items: list[Contact | DeviceStatus], surface) -> tuple[list[str], Session]:
    trace: list[dict] = []
    session = Session(Settings(), surface, Scene(aspect=surface.aspect), 2,
                      on_item=lambda t, item: trace.append(trace_json(t, item)))
    for item in items:
        if isinstance(item, DeviceStatus):
            if item.kind == LOST:
                session.cancel(item.t)
                assert session.machine.state.value == "Idle"
            continue
        session.push(item)
    session.tick(items[-1].t + 10.0)
    return [x["to"] for x in trace if "to" in x], session


def test_plays_the_real_reports_into_the_contacts_devices_decode_gives():
    before = set(threading.enumerate())
    board = FakeBoard()
    transport, items = run_board(board)
    assert isinstance(transport, Transport)
    assert items == decode_recording(RECORDING).contacts
    assert board.opened == [("open", 0x0B8C, 0x0092)]
    assert transport.surface is not None and transport.surface.size_mm() == (1428.0, 804.0)
    assert transport.max_contacts == 10
    assert transport.device_info == {"kind": "hid", "name": "SMART Technologies Inc. SMART Board",
                                     "vendor": 0x0B8C, "product": 0x0092, "path": ""}
    path, _ = session_path(items, transport.surface)
    assert path == ["Border", "Translate", "Idle", "Border", "PlaneChoose", "PlaneDrag", "Border", "Idle"]
    assert not reader_threads() and set(threading.enumerate()) <= before


@pytest.mark.parametrize(("answer", "expected"), [(2, 2), (None, 10), (0, 10), (11, 10)])
def test_contact_count_maximum_is_asked_of_the_device(answer, expected):
    """The descriptor only says 0..10; a sensible answer from the device wins (two for a
    two-camera board, which arms the pipeline's extra-contact ghost rule); a failed request
    or an answer outside 1..10 keeps the descriptor's maximum."""
    board = FakeBoard(contact_max=answer)
    transport, _ = run_board(board)
    assert board.asked == [(3, 2)]  # feature report 3: id byte + one 8-bit Contact Max
    assert transport.max_contacts == expected


def test_input_mode_is_the_decoders_feature_report_sent_on_every_open():
    decoder = DigitizerDecoder.from_descriptor(RECORDING.rdesc)
    assert decoder.input_mode is not None
    report_id, feature = decoder.input_mode
    assert feature[0] == report_id == 4  # the SMART descriptor's Device Configuration report
    board = FakeBoard(unplug_at=PLANE_DRAG_T)
    transport, _ = run_board(board)
    assert board.features == [feature, feature]  # on start, and again when it came back
    assert transport.input_mode_sent == feature


def test_unplug_ends_the_touches_says_lost_then_back_and_the_machine_goes_idle():
    board = FakeBoard(unplug_at=PLANE_DRAG_T, replug_after=3)
    transport, items = run_board(board)
    statuses = [(i.kind, i.t) for i in items if isinstance(i, DeviceStatus)]
    assert [kind for kind, _ in statuses] == [LOST, BACK]
    lost_at = statuses[0][1]
    assert lost_at < PLANE_DRAG_T
    assert statuses[1][1] == pytest.approx(lost_at + 4.0)  # three failed opens, then it is back
    lost = next(i for i, item in enumerate(items) if isinstance(item, DeviceStatus))
    before = items[:lost]
    ups = [c for c in before if c.t == lost_at and c.type == "up"]
    assert sorted(c.id for c in ups) == [1, 2]  # both fingers ended, at the loss
    down = {}
    for c in before:
        down[c.id] = c.type != "up"
    assert not any(down.values())
    message = items[lost].message
    assert "\n" not in message and "0b8c:0092" in message and "read error" in message
    assert [i.t for i in items] == sorted(i.t for i in items)
    path, session = session_path(items, transport.surface)
    # the loss cancels PlaneDrag (-> Idle); the fingers still on the board come back as new ones
    assert path == ["Border", "Translate", "Idle", "Border", "PlaneChoose", "PlaneDrag", "Idle",
                    "Border", "PlaneChoose", "PlaneDrag", "Border", "Idle"]
    assert session.machine.state.value == "Idle"
    assert not reader_threads()


def test_on_report_sees_every_raw_report_with_its_time():
    seen: list[tuple[float, bytes]] = []
    run_board(FakeBoard(), on_report=lambda t, data: seen.append((t, data)))
    assert seen == [(e.t, e.data) for e in RECORDING.events]


def test_a_failing_report_hook_is_dropped_and_the_touches_go_on():
    def hook(t: float, data: bytes) -> None:
        raise OSError("disk full")

    transport, items = run_board(FakeBoard(), on_report=hook)
    assert isinstance(transport.hook_error, OSError) and transport.on_report is None
    assert items == decode_recording(RECORDING).contacts


def test_poll_keeps_what_is_later_than_until():
    transport, _ = run_board(FakeBoard())
    transport._held = []
    for c in decode_recording(RECORDING).contacts[:5]:
        transport._queue.put(c)
    first = transport.poll(0.02)
    assert [c.t for c in first] == [c.t for c in decode_recording(RECORDING).contacts[:5] if c.t <= 0.02]
    assert len(first) + len(transport.poll()) == 5


def test_record_hid_writes_a_recording_that_reads_back(tmp_path):
    board = FakeBoard()
    transport = HidTransport(path="/dev/hidraw7", opener=board.device, clock=board.clock)
    out = tmp_path / "raw.hid"
    count, seconds, ended = record_hid(transport, out, until=0.3)
    assert ended == "done" and count == len(RECORDING.events) and seconds >= 0.3
    again = HidRecording.from_path(out)
    assert again.rdesc == RECORDING.rdesc and again.phys == "/dev/hidraw7"
    assert [(e.t, e.data) for e in again.events] == [(e.t, e.data) for e in RECORDING.events]
    assert board.opened == [("open_path", b"/dev/hidraw7")]
    assert not reader_threads()


def test_record_hid_stops_at_a_lost_device(tmp_path, capsys):
    board = FakeBoard(unplug_at=1.0, replug_after=10**6)
    transport = HidTransport(0x0B8C, 0x0092, opener=board.device, clock=board.clock, reconnect_s=0.01)
    count, _, ended = record_hid(transport, tmp_path / "raw.hid", until=5.0)
    assert ended == "lost" and 0 < count < len(RECORDING.events)
    assert len(HidRecording.from_path(tmp_path / "raw.hid").events) == count
    err = capsys.readouterr().err.splitlines()
    assert len(err) == 1 and "device lost" in err[0] and "read error" in err[0]
    assert not reader_threads()


def test_record_hid_says_when_the_disk_is_full(tmp_path, monkeypatch):
    from devices.hid.recorder import HidRecordingWriter

    def full(self, t, data):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(HidRecordingWriter, "write", full)
    board = FakeBoard()
    transport = HidTransport(0x0B8C, 0x0092, opener=board.device, clock=board.clock)
    with pytest.raises(UserError, match="No space left on device"):
        record_hid(transport, tmp_path / "raw.hid", until=5.0)
    assert not reader_threads()


# ------------------------------------------------------------------------- opening fails


def test_a_device_that_cannot_be_opened_is_one_line(monkeypatch):
    class Absent(FakeDevice):
        def open(self, *how):
            raise OSError("open failed")

        open_path = open

    board = FakeBoard()
    with pytest.raises(DeviceError) as info:
        HidTransport(0x0B8C, 0x0092, opener=lambda: Absent(board)).start()
    assert "0b8c:0092" in str(info.value) and "not found" in str(info.value)
    with pytest.raises(DeviceError, match="no such device node"):
        HidTransport(path="/dev/hidraw-none", opener=lambda: Absent(board)).start()
    monkeypatch.setattr(transport_module.os, "access", lambda path, mode: False)
    with pytest.raises(DeviceError) as info:
        HidTransport(path="/dev/null", opener=lambda: Absent(board)).start()
    assert "permission denied" in str(info.value) and "udev" in str(info.value)
    assert "\n" not in str(info.value)
    assert not reader_threads()


def test_a_descriptor_without_a_digitizer_is_one_line_and_closes_the_device():
    mouse = bytes.fromhex("05 01 09 02 a1 01 09 01 a1 00 05 09 19 01 29 03 15 00 25 01 95 03 75 01 81 02"
                          " 95 01 75 05 81 03 05 01 09 30 09 31 15 81 25 7f 75 08 95 02 81 06 c0 c0")
    board = FakeBoard(rdesc=mouse)
    devices: list[FakeDevice] = []

    def opener() -> FakeDevice:
        devices.append(FakeDevice(board))
        return devices[-1]

    with pytest.raises(DeviceError, match="report descriptor") as info:
        HidTransport(0x0B8C, 0x0092, opener=opener).start()
    assert "\n" not in str(info.value) and not devices[0].is_open


def test_an_old_hidapi_without_get_report_descriptor_reads_sysfs_or_says_so(monkeypatch, tmp_path):
    class Old(FakeDevice):
        get_report_descriptor = None  # hidapi < 0.14

    board = FakeBoard()
    with pytest.raises(DeviceError, match=r"hidapi >= 0\.14"):
        HidTransport(0x0B8C, 0x0092, opener=lambda: Old(board)).start()
    monkeypatch.setattr(transport_module, "read_sysfs_descriptor",
                        lambda path: RECORDING.rdesc if path == "/dev/hidraw3" else None)
    transport = HidTransport(path="/dev/hidraw3", opener=lambda: Old(board), clock=board.clock)
    transport.start()
    transport.stop()
    assert transport.max_contacts == 10 and not reader_threads()


def test_needs_ids_or_a_path():
    with pytest.raises(DeviceError):
        HidTransport(vid=0x0B8C)


# ---------------------------------------------------------------------------- listing


def test_the_real_hidapi_module_imports():
    import hid

    module = hid_module()
    assert callable(hid.device) and callable(hid.enumerate)
    assert callable(module.device) and hasattr(module.device(), "get_report_descriptor")


def test_devices_list_runs_here(cli):
    result = cli("devices", "list")
    assert result.returncode == 0, result.stderr
    if not enumerate_digitizers():
        assert result.stdout.splitlines()[0] == "no HID digitizers found"
        assert "udev" in result.stdout


def test_list_shows_digitizers_only_one_line_each(capsys):
    class Module:
        @staticmethod
        def enumerate():
            board = {"path": b"/dev/hidraw3", "vendor_id": 0x0B8C, "product_id": 0x0092,
                     "product_string": "SMART Board", "manufacturer_string": "SMART Technologies Inc.",
                     "usage_page": 0x0D, "usage": 0x04, "bus_type": 1}
            return [board, {**board, "usage": 0x0E}, {**board, "usage": 0x04},
                    {**board, "path": b"/dev/hidraw2", "usage_page": 0x01, "usage": 0x02},
                    {"path": b"/dev/hidraw0", "vendor_id": 0x046D, "product_id": 0xC077,
                     "usage_page": 0x01, "usage": 0x02}]

    digitizers = enumerate_digitizers(Module)
    assert [(d.path, d.usages, d.bus) for d in digitizers] == [("/dev/hidraw3", (0x04, 0x0E), 3)]
    assert run_list(None, Module) == 0
    out = capsys.readouterr().out.splitlines()
    assert out[0].split() == ["DEVICE", "USAGE", "PATH", "PRODUCT"]
    assert out[1].startswith("hid:0b8c:0092") and "Touch Screen, Device Configuration" in out[1]
    assert "/dev/hidraw3" in out[1] and out[1].endswith("SMART Technologies Inc. SMART Board")
    assert len(out) == 3
    assert Path(FIXTURE).exists()
