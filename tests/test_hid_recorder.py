"""hid-recorder files: the reader, the writer, and ``touchframe devices decode`` on real bytes.

The fixture ``devices/hid/fixtures/smart_two_fingers.hid`` is a SMART board session whose
``R:`` line is the board's real descriptor and whose reports were packed by hand from its
layout (``tools/make_hid_recording.py``).  Decoding it through the CLI and replaying the log
must give the gestures it was drawn as: the whole path from raw bytes to gesture states.
"""

from __future__ import annotations

import importlib.util
import io
import json
import math
from pathlib import Path

import pytest
from conftest import ROOT

from devices.hid.recorder import (
    HidRecording,
    HidRecordingError,
    HidRecordingWriter,
    decode_recording,
    format_event,
    read_recordings,
    read_recordings_bytes,
    read_recordings_path,
)
from touchframe.replay import replay
from touchframe.touchlog import parse_touchlog

FIXTURE = ROOT / "devices" / "hid" / "fixtures" / "smart_two_fingers.hid"
RDESC = ROOT / "devices" / "hid" / "fixtures" / "smart_0b8c_0092.rdesc.hex"
GENERATOR = ROOT / "tools" / "make_hid_recording.py"
LOGICAL_MAX = 4095
BOARD_MM = (1428.0, 804.0)  # physical X/Y extents declared by the descriptor (cm, exponent -2)


def fixture() -> HidRecording:
    return HidRecording.from_path(FIXTURE)


def load_generator():
    spec = importlib.util.spec_from_file_location("make_hid_recording", GENERATOR)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def hid_text(*events: str, rdesc: bytes | None = None) -> str:
    rdesc = fixture().rdesc if rdesc is None else rdesc
    return "\n".join([f"R: {len(rdesc)} {rdesc.hex(' ')}", "N: test board", "I: 3 0b8c 0092",
                      *events]) + "\n"


# --------------------------------------------------------------------------------- reader


def test_fixture_is_the_smart_board_with_its_real_descriptor():
    rec = fixture()
    assert (rec.name, rec.bus, rec.vendor, rec.product) == ("SMART Technologies Inc. SMART Board",
                                                            3, 0x0B8C, 0x0092)
    assert len(rec.events) == 212 and rec.events[0].t == 0.0
    assert all(len(e.data) == 50 and e.data[0] == 3 for e in rec.events)
    assert all(a.t < b.t for a, b in zip(rec.events, rec.events[1:], strict=False))
    assert rec.rdesc == bytes.fromhex(RDESC.read_text())


def test_fixture_is_what_the_generator_writes():
    assert load_generator().generate() == FIXTURE.read_text(encoding="utf-8")


def test_writer_and_reader_round_trip(tmp_path):
    rec = fixture()
    path = tmp_path / "copy.hid"
    with HidRecordingWriter.create(path) as writer:
        writer.write_header(rec.rdesc, "SMART\nBoard", 3, 0x0B8C, 0x0092, "usb-0000:00:14.0-2/input0",
                            comments=["a comment"])
        for event in rec.events:
            writer.write(event.t, event.data)
    again = HidRecording.from_path(path)
    assert [(e.t, e.data) for e in again.events] == [(e.t, e.data) for e in rec.events]
    assert (again.name, again.phys, again.vendor, again.product, again.rdesc) == (
        "SMART Board", "usb-0000:00:14.0-2/input0", 0x0B8C, 0x0092, rec.rdesc)
    text = path.read_text()
    assert text.startswith("# a comment\nR: 1334 05 01 09 02 ")
    assert "\nI: 3 0b8c 0092\n" in text


def test_writer_flushes_every_report_and_refuses_what_it_could_not_read_back(tmp_path):
    path = tmp_path / "live.hid"
    writer = HidRecordingWriter.create(path)
    with pytest.raises(RuntimeError):
        writer.write(0.0, b"\x03")
    writer.write_header(b"\x05\x0d", "x", 3, 1, 2)
    writer.write(1.5, b"\x03\x01")
    # still open: what a crash would leave is already a readable file
    assert [(e.t, e.data) for e in HidRecording.from_path(path).events] == [(1.5, b"\x03\x01")]
    with pytest.raises(ValueError, match="out of time order"):
        writer.write(1.0, b"\x03")
    with pytest.raises(ValueError, match="empty"):
        writer.write(2.0, b"")
    writer.close()
    writer.close()  # twice is fine
    assert format_event(61.0000004, b"\xab") == "E: 000061.000000 1 ab"
    with pytest.raises(ValueError):
        format_event(math.nan, b"\x01")


@pytest.mark.parametrize(("text", "line", "says"), [
    ("", 0, "no device"),
    ("# only a comment\n", 0, "no device"),
    ("hello\n", 1, "not a hid-recorder line"),
    ("E: 000000.000000 1 03\n", 1, "before the R:"),
    ("R: 3 05 0d\n", 1, "says 3 bytes but has 2"),
    ("R: two 05\n", 1, "length first"),
    ("R: 0\n", 1, "empty"),
    ("R: 2 05 0x\n", 1, "two-digit hex, got '0x'"),
    ("R: 1 05\nR: 1 05\n", 2, "second R: line"),
    ("R: 1 05\nI: 3 0b8c\n", 2, "bus vendor product"),
    ("R: 1 05\nI: 3 10000 1\n", 2, "16-bit"),
    ("R: 1 05\nE: 0.5 1 03\n", 2, "6 digits of microseconds"),
    ("R: 1 05\nE: 000000.000000 2 03\n", 2, "says 2 bytes but has 1"),
    ("R: 1 05\nE: 000000.000000 0\n", 2, "empty report"),
    ("R: 1 05\nE: 000000.000000 1 3\n", 2, "two-digit hex"),
    ("R: 1 05\nD: x\n", 2, "device index"),
    ("D: 1\nN: no descriptor\n", 1, "device 1 has no R:"),
])
def test_bad_files_are_one_error_naming_file_and_line(text, line, says):
    with pytest.raises(HidRecordingError) as info:
        read_recordings(io.StringIO(text), "bad.hid")
    error = info.value
    assert says in error.message and error.line == line and "\n" not in str(error)
    assert str(error).startswith(f"bad.hid:{line}: " if line else "bad.hid: ")


def test_invalid_utf8_and_missing_files_name_the_place(tmp_path):
    with pytest.raises(HidRecordingError, match=r"^x\.hid:2: not UTF-8"):
        read_recordings_bytes(b"R: 1 05\nN: \xff\xfe\n", "x.hid")
    with pytest.raises(HidRecordingError, match=r"nope\.hid"):
        read_recordings_path(tmp_path / "nope.hid")


def test_comments_blank_lines_crlf_and_unknown_tags():
    recs = read_recordings(io.StringIO("# hi\r\n\r\nR: 1 05\r\nZ: from the future\r\n"
                                       "E: 000001.000002 2 03 04\r\n"), "f.hid")
    assert recs[0].events[0][:2] == (1.000002, b"\x03\x04")
    assert recs[0].warnings == ("f.hid:4: unknown line type 'Z:' skipped",)


def test_several_devices_are_read_by_index_and_from_stream_wants_one():
    text = ("D: 0\nR: 1 05\nN: mouse\nI: 3 046d c077\nD: 1\nR: 2 05 0d\nN: board\n"
            "E: 000000.000000 1 01\nD: 0\nE: 000000.000100 1 02\n")
    recs = read_recordings(io.StringIO(text), "two.hid")
    assert [(r.index, r.name, [e.data for e in r.events]) for r in recs] == [
        (0, "mouse", [b"\x02"]), (1, "board", [b"\x01"])]
    with pytest.raises(HidRecordingError, match="2 devices"):
        HidRecording.from_stream(io.StringIO(text), "two.hid")


# --------------------------------------------------------------------------------- decode


def test_decode_gives_the_drawn_contacts_with_times_from_the_recording():
    rec = fixture()
    decoded = decode_recording(rec)
    gen = load_generator()
    assert decoded.header["surface"] == {"width_px": 1920, "height_px": 1080,
                                         "width_mm": BOARD_MM[0], "height_mm": BOARD_MM[1]}
    assert decoded.header["device"] == {"kind": "hid", "name": rec.name, "vendor": 0x0B8C,
                                        "product": 0x0092, "max_contacts": 10}
    assert decoded.warnings == [] and decoded.skipped == 0
    contacts = decoded.contacts
    by_id: dict[int, list] = {}
    for c in contacts:
        by_id.setdefault(c.id, []).append(c)
    assert sorted(by_id) == [0, 1, 2]
    for cid, finger in zip((0, 1, 2), gen.SESSION, strict=True):
        samples = by_id[cid]
        assert samples[0].type == "down" and samples[-1].type == "up"
        assert {c.type for c in samples[1:-1]} == {"move"}
        assert samples[0].t == pytest.approx(finger.t_down, abs=0.001)
        assert samples[-1].t == pytest.approx(finger.t_up, abs=0.001)
        x_mm, y_mm = finger.at(finger.t_down)
        raw_x = round(x_mm * LOGICAL_MAX / BOARD_MM[0])
        raw_y = round(y_mm * LOGICAL_MAX / BOARD_MM[1])
        assert (samples[0].x, samples[0].y) == pytest.approx((raw_x / LOGICAL_MAX, raw_y / LOGICAL_MAX))
    assert [c.t for c in contacts] == sorted(c.t for c in contacts)
    assert contacts[-1].t == rec.events[-1].t


def test_decode_cli_then_replay_gives_the_gestures(cli):
    result = cli("devices", "decode", str(FIXTURE))
    assert result.returncode == 0, result.stderr
    assert result.stderr == ""
    log = parse_touchlog(io.StringIO(result.stdout), "decoded")
    assert len(log.contacts) == 283 and log.max_contacts == 10
    assert log.surface.has_mm and log.surface.size_mm() == BOARD_MM
    trace, final, _ = replay(log.contacts, log.surface, max_contacts=2)
    path = [item["to"] for item in trace if "to" in item]
    assert path == ["Border", "Translate", "Idle", "Border", "PlaneChoose", "PlaneDrag", "Border", "Idle"]
    commands = {(item["command"], item.get("axis")) for item in trace if "command" in item}
    assert commands == {("pan", None), ("move_plane", "x")}
    # 1 mm of finger on this 804 mm high board moves the scene mpu / 402 mm (recordings/README.md)
    radius = 0.5 * math.sqrt(180.0**2 + 216.0**2 + 180.0**2)  # default MNI bounds
    k = radius / math.cos(math.radians(15.0)) / (BOARD_MM[1] / 2)
    tol = 2.5 * k
    assert final["camera"]["pan"] == pytest.approx([160.0 * k, 12.0 * k], abs=tol)
    assert final["planes"]["x"] == pytest.approx(120.0 * k, abs=tol)
    assert final["state"] == "Idle"


def test_decode_surface_option(cli, tmp_path):
    ok = cli("devices", "decode", str(FIXTURE), "--surface", "3840x2160")
    assert ok.returncode == 0
    assert json.loads(ok.stdout.splitlines()[0])["surface"]["width_px"] == 3840
    for bad in ("1920", "0x1080", "axb", "1920x1080x3", "-5x3"):
        result = cli("devices", "decode", str(FIXTURE), f"--surface={bad}")
        assert result.returncode == 2 and result.stdout == ""
        assert result.stderr.count("\n") == 1 and "--surface must be WIDTHxHEIGHT" in result.stderr


def test_bad_reports_are_warned_about_skipped_and_the_log_stays_valid(cli, tmp_path):
    good = [e for e in fixture().events[:30]]
    lines = [format_event(e.t, e.data) for e in good]
    lines[5] = format_event(good[5].t, good[5].data[:20])          # truncated
    lines[6] = format_event(good[6].t, b"\x42" + good[6].data[1:])   # an id the descriptor lacks
    lines[7] = format_event(good[7].t, good[7].data + b"\0" * 40)   # longer than any report
    lines[9] = format_event(good[4].t - 0.5 if good[4].t >= 0.5 else 0.0, good[9].data)  # time back
    lines[12] = format_event(good[12].t, b"\x01" + bytes(6))         # the mouse report: ignored
    path = tmp_path / "bad.hid"
    path.write_text(hid_text(*lines))
    result = cli("devices", "decode", str(path))
    assert result.returncode == 0, result.stderr
    log = parse_touchlog(io.StringIO(result.stdout), "decoded")  # valid: times never go back
    assert log.contacts[0].type == "down" and log.contacts[-1].type == "up"
    warnings = result.stderr.splitlines()
    assert any("bad.hid:9: report skipped" in w and "truncated" in w for w in warnings)
    assert any("bad.hid:10: report skipped" in w and "66" in w for w in warnings)
    assert any("bad.hid:11: report skipped" in w and "too long" in w for w in warnings)
    assert any("bad.hid:13: E: time goes backwards" in w and "clamped" in w for w in warnings)
    assert any("3 of 30 reports skipped" in w for w in warnings)
    assert not any("bad.hid:16" in w for w in warnings)
    assert all(w.startswith("touchframe: warning: ") for w in warnings)


def test_warnings_are_capped(tmp_path):
    from devices.hid.recorder import MAX_WARNINGS
    from touchframe.commands.devices.decode import print_warnings

    rec = fixture()
    events = "\n".join(format_event(e.t, e.data[:10]) for e in rec.events)
    decoded = decode_recording(read_recordings(io.StringIO(hid_text(events)), "many.hid")[0])
    out = io.StringIO()
    print_warnings(decoded, "many.hid", out)
    lines = out.getvalue().splitlines()
    assert len(lines) == MAX_WARNINGS + 2
    assert f"{len(rec.events) - MAX_WARNINGS} more warnings not shown" in lines[-2]
    assert f"{len(rec.events)} of {len(rec.events)} reports skipped" in lines[-1]


def test_decode_errors_are_one_line(cli, tmp_path):
    mouse_only = bytes.fromhex("05 01 09 02 a1 01 09 01 a1 00 05 09 19 01 29 03 15 00 25 01 95 03 75 01"
                               " 81 02 95 01 75 05 81 03 05 01 09 30 09 31 15 81 25 7f 75 08 95 02 81 06"
                               " c0 c0")
    cases = {
        "nope.hid": None,
        "garbage.hid": "this is not a recording\n",
        "mouse.hid": f"# a mouse\nR: {len(mouse_only)} {mouse_only.hex(' ')}\n",
        "cut.hid": hid_text("E: 000000.000000 50 03 03"),
    }
    for name, text in cases.items():
        path = tmp_path / name
        if text is not None:
            path.write_text(text)
        result = cli("devices", "decode", str(path))
        assert result.returncode == 2, (name, result.stderr)
        assert result.stdout == "" and result.stderr.count("\n") == 1, (name, result.stderr)
        assert result.stderr.startswith(f"touchframe: error: {path}"), result.stderr
    assert ":2: report descriptor:" in cli("devices", "decode", str(tmp_path / "mouse.hid")).stderr


def test_several_devices_decode_the_first_digitizer(cli, tmp_path):
    rec = fixture()
    mouse = bytes.fromhex("05 01 09 02 a1 01 09 01 a1 00 05 09 19 01 29 03 15 00 25 01 95 03 75 01 81 02"
                          " 95 01 75 05 81 03 05 01 09 30 09 31 15 81 25 7f 75 08 95 02 81 06 c0 c0")
    events = "\n".join(format_event(e.t, e.data) for e in rec.events[:20])
    text = (f"D: 0\nR: {len(mouse)} {mouse.hex(' ')}\nN: a mouse\nI: 3 046d c077\n"
            f"D: 1\n{hid_text(events)}D: 0\nE: 000000.000500 3 01 02 03\n")
    path = Path(tmp_path / "two.hid")
    path.write_text(text)
    result = cli("devices", "decode", str(path))
    assert result.returncode == 0, result.stderr
    assert "2 devices recorded; decoding D: 1 (test board)" in result.stderr
    log = parse_touchlog(io.StringIO(result.stdout), "decoded")
    assert log.header["device"]["name"] == "test board" and log.contacts[-1].type == "up"


def test_a_recording_cut_mid_line_keeps_everything_before_the_cut(tmp_path):
    text = FIXTURE.read_text()
    cut = text[: text.rindex("E: ") + 40]  # killed while writing the last report
    recs = read_recordings(io.StringIO(cut), "cut.hid")
    assert len(recs[0].events) == len(fixture().events) - 1
    assert recs[0].warnings[-1].endswith(":434: truncated last line ignored")
    raw = FIXTURE.read_bytes().replace(b"N: SMART", "N: SMÄRT".encode())
    cut_in_char = raw[: raw.index("Ä".encode()) + 1]
    assert read_recordings_bytes(cut_in_char, "x.hid")[0].warnings[-1].endswith("truncated last line ignored")
    with pytest.raises(HidRecordingError, match=r"x\.hid:4: E: says 50"):  # not the last line: an error
        read_recordings(io.StringIO(hid_text("E: 000000.000000 50 03", "E: 000000.000000 1 03")), "x.hid")
