"""Touch logs, format v1: a strict reader, a flushing recorder, an atomic writer, the CLI errors.

Every malformed line must be a ``TouchLogError`` whose ``str`` is ``file:LINE: message`` with
the right line number (line 1 is the header).  The only tolerated defect is a truncated *last*
line with no newline (the recorder was killed mid-write): dropped with a warning.
"""

from __future__ import annotations

import contextlib
import io
import json
import math
import subprocess
import sys

import pytest
from hypothesis import given
from hypothesis import settings as hsettings
from hypothesis import strategies as st

from touchframe.events import Contact
from touchframe.touch_surface import Surface
from touchframe.touchlog import (
    TouchLogError,
    TouchLogWriter,
    make_header,
    parse_touchlog,
    read_touchlog,
    write_touchlog,
)

SRC = "log.jsonl"
SURFACE = Surface(1920, 1080, 1150.0, 650.0)
HEADER = {"format": "touchframe-touchlog", "version": 1,
          "surface": {"width_px": 1920, "height_px": 1080, "width_mm": 1150.0, "height_mm": 650.0}}
H = json.dumps(HEADER)


def ev(t: float, ident: object = 1, kind: object = "down", x: object = 0.5, y: object = 0.5,
       **extra: object) -> str:
    return json.dumps({"t": t, "id": ident, "type": kind, "x": x, "y": y, **extra})


def header_with(**changes: object) -> str:
    header = dict(HEADER)
    for key, value in changes.items():
        if value is _DROP:
            del header[key]
        else:
            header[key] = value
    return json.dumps(header)


def surface_with(**changes: object) -> str:
    surface = dict(HEADER["surface"])
    for key, value in changes.items():
        if value is _DROP:
            del surface[key]
        else:
            surface[key] = value
    return header_with(surface=surface)


_DROP = object()

# three good event lines, used as the body around a bad one
E2 = ev(0.00, 1, "down", 0.5, 0.5)
E3 = ev(0.01, 1, "move", 0.6, 0.5)
E4 = ev(0.02, 1, "up", 0.6, 0.5)


def parse(text: str):
    return parse_touchlog(io.StringIO(text), SRC)


def assert_error(text: str, line: int, fragment: str) -> TouchLogError:
    with pytest.raises(TouchLogError) as info:
        parse(text)
    err = info.value
    assert err.source == SRC
    assert err.line == line, str(err)
    assert str(err) == f"{SRC}:{line}: {err.message}"
    assert "\n" not in str(err)
    assert fragment in err.message, str(err)
    return err


# --------------------------------------------------------------------------- header errors

HEADER_CASES = {
    "empty file": ("", "empty"),
    "only a newline": ("\n", "empty"),
    "blank first line": ("   \n" + E2 + "\n", "empty"),
    "first line is an event": (E2 + "\n" + E3 + "\n", "missing header"),
    "header not JSON": ('{"format": "touchframe-touchlog", \n' + E2 + "\n", "header is not JSON"),
    "header is an array": ("[1, 2]\n" + E2 + "\n", "missing header"),
    "no format key": (header_with(format=_DROP) + "\n", "missing header"),
    "wrong format": (header_with(format="touchframe-other") + "\n", "missing header"),
    "version 2": (header_with(version=2) + "\n", "version 2"),
    "version missing": (header_with(version=_DROP) + "\n", "version None"),
    "version as string": (header_with(version="1") + "\n", "version '1'"),
    "version true": (header_with(version=True) + "\n", "version True"),
    "surface missing": (header_with(surface=_DROP) + "\n", "'surface' must be an object"),
    "surface not an object": (header_with(surface=[1920, 1080]) + "\n",
                              "'surface' must be an object"),
    "width_px missing": (surface_with(width_px=_DROP) + "\n", "missing 'width_px'"),
    "height_px missing": (surface_with(height_px=_DROP) + "\n", "missing 'height_px'"),
    "width_px zero": (surface_with(width_px=0) + "\n", "'width_px' must be a positive"),
    "height_px negative": (surface_with(height_px=-1080) + "\n", "'height_px' must be a positive"),
    "width_px string": (surface_with(width_px="1920") + "\n", "'width_px' must be a positive"),
    "width_px bool": (surface_with(width_px=True) + "\n", "'width_px' must be a positive"),
    "width_mm NaN": (surface_with(width_mm=math.nan) + "\n", "'width_mm' must be a positive"),
    "height_mm Infinity": (surface_with(height_mm=math.inf) + "\n",
                           "'height_mm' must be a positive"),
    "only width_mm": (surface_with(height_mm=_DROP) + "\n", "both width_mm and height_mm"),
}


@pytest.mark.parametrize("text,fragment", list(HEADER_CASES.values()), ids=list(HEADER_CASES))
def test_header_defects_are_errors_on_line_1(text, fragment):
    assert_error(text, 1, fragment)


@pytest.mark.parametrize("value", [True, False, 0, -1, "3", 1.5, 2.0, [2]])
def test_header_max_contacts_must_be_a_positive_integer(value):
    text = header_with(device={"kind": "hid", "max_contacts": value}) + "\n" + E2 + "\n"
    err = assert_error(text, 1, "device.max_contacts must be a positive integer")
    assert err.message.endswith(f"got {value!r}")


@pytest.mark.parametrize("value,expected", [(1, 1), (10, 10), (None, None)])
def test_header_max_contacts_positive_or_null_is_read(value, expected):
    log = parse(header_with(device={"kind": "hid", "max_contacts": value}) + "\n")
    assert log.max_contacts == expected


@pytest.mark.parametrize("value", [1, True, 1.0, "2", ["1"]])
def test_header_users_must_be_the_string_1_or_auto(value):
    assert_error(header_with(users=value) + "\n", 1, f"'users' must be \"1\" or \"auto\", got {value!r}")


@pytest.mark.parametrize("value", ["1", "auto", None])
def test_header_users_1_auto_or_null_is_read(value):
    assert parse(header_with(users=value) + "\n").header.get("users") == value


BOOL_AS_NUMBER = {  # Python counts booleans as ints: each of these must still be refused
    "height_px true": (surface_with(height_px=True), "'height_px' must be a positive"),
    "width_mm true": (surface_with(width_mm=True, height_mm=True), "'width_mm' must be a positive"),
    "camera zoom true": (header_with(camera={"rotation": [1, 0, 0, 0], "zoom": True}), "camera.zoom"),
    "camera rotation true": (header_with(camera={"rotation": [True, 0, 0, 0]}), "camera.rotation"),
    "camera pan false": (header_with(camera={"rotation": [1, 0, 0, 0], "pan": [False, 0]}), "camera.pan"),
}


@pytest.mark.parametrize("text,fragment", list(BOOL_AS_NUMBER.values()), ids=list(BOOL_AS_NUMBER))
def test_header_booleans_are_not_numbers(text, fragment):
    assert_error(text + "\n", 1, fragment)


def test_header_device_must_be_an_object():
    assert_error(header_with(device=[10]) + "\n", 1, "'device' must be an object, got [10]")


def test_json_dumps_really_writes_nan_literals():
    """The NaN/Infinity cases above rely on json writing (and json.loads accepting) literals."""
    assert "NaN" in surface_with(width_mm=math.nan)
    assert "Infinity" in ev(math.inf)


# --------------------------------------------------------------------------- event errors

EVENT_CASES = {
    # name: (bad line, fragment); the bad line is placed at line 3 between good ones
    "not JSON": ('{"t": 0.01, "id": 1, "type": "move", "x": 0.5 "y": 0.5}', "not JSON"),
    "truncated (not last)": ('{"t": 0.01, "id": 1, "type": "mo', "not JSON"),
    "an array": ("[0.01, 1, \"move\", 0.5, 0.5]", "must be a JSON object"),
    "a number": ("42", "must be a JSON object"),
    "unknown type": (ev(0.01, 1, "hover"), "unknown event type 'hover'"),
    "type null": (ev(0.01, 1, None), "unknown event type None"),
    "type in capitals": (ev(0.01, 1, "MOVE"), "unknown event type 'MOVE'"),
    "id float": (ev(0.01, 1.0, "move"), "'id' must be an integer, got 1.0"),
    "id string": (ev(0.01, "1", "move"), "'id' must be an integer, got '1'"),
    "id bool": (ev(0.01, True, "move"), "'id' must be an integer, got True"),
    "id null": (ev(0.01, None, "move"), "'id' must be an integer, got None"),
    "t string": (ev("0.01", 1, "move"), "'t' must be a number"),
    "x null": (ev(0.01, 1, "move", None), "'x' must be a number"),
    "y bool": (ev(0.01, 1, "move", 0.5, False), "'y' must be a number"),
    "t NaN": (ev(math.nan, 1, "move"), "'t' is not finite"),
    "t Infinity": (ev(math.inf, 1, "move"), "'t' is not finite"),
    "x NaN": (ev(0.01, 1, "move", math.nan), "'x' is not finite"),
    "y -Infinity": (ev(0.01, 1, "move", 0.5, -math.inf), "'y' is not finite"),
    "t 1e400 (overflows to inf)": ('{"t": 1e400, "id": 1, "type": "move", "x": 0.5, "y": 0.5}',
                                   "'t' is not finite"),
    "x below 0": (ev(0.01, 1, "move", -0.001), "outside the surface"),
    "x above 1": (ev(0.01, 1, "move", 1.0001), "outside the surface"),
    "y below 0": (ev(0.01, 1, "move", 0.5, -1e-9), "outside the surface"),
    "y above 1": (ev(0.01, 1, "move", 0.5, 2), "outside the surface"),
    "t backwards": (ev(-0.001, 1, "move"), "time goes backwards"),
    "empty line": ("", "empty line"),
    "whitespace-only line": ("  \t ", "empty line"),
}


@pytest.mark.parametrize("bad,fragment", list(EVENT_CASES.values()), ids=list(EVENT_CASES))
def test_event_defects_name_their_line(bad, fragment):
    text = "\n".join([H, E2, bad, E3, E4]) + "\n"
    assert_error(text, 3, fragment)


@pytest.mark.parametrize("key", ["t", "id", "type", "x", "y"])
def test_missing_key_is_an_error(key):
    obj = {"t": 0.01, "id": 1, "type": "move", "x": 0.5, "y": 0.5}
    del obj[key]
    text = "\n".join([H, E2, E3, json.dumps(obj), E4]) + "\n"
    assert_error(text, 4, f"event is missing '{key}'")


def test_time_backwards_names_the_later_line_and_both_times():
    text = "\n".join([H, ev(0.0), ev(0.5, kind="move"), ev(0.7, kind="move"),
                      ev(0.6, kind="move"), ev(0.8, kind="up")]) + "\n"
    err = assert_error(text, 5, "time goes backwards")
    assert "0.6" in err.message and "0.7" in err.message


def test_equal_timestamps_are_allowed_and_keep_file_order():
    text = "\n".join([H, ev(0.1, 1, "down"), ev(0.1, 2, "down", 0.2), ev(0.1, 1, "move", 0.6),
                      ev(0.1, 1, "up", 0.6)]) + "\n"
    log = parse(text)
    assert [(c.id, c.type) for c in log.contacts] == [(1, "down"), (2, "down"), (1, "move"),
                                                      (1, "up")]
    assert log.warnings == ()


def test_exact_0_and_1_coordinates_are_inside():
    text = "\n".join([H, ev(0, 1, "down", 0, 0), ev(0.1, 1, "move", 1, 1),
                      ev(0.2, 1, "up", 1.0, 0.0)]) + "\n"
    contacts = parse(text).contacts
    assert contacts == (Contact(0.0, 1, "down", 0.0, 0.0), Contact(0.1, 1, "move", 1.0, 1.0),
                        Contact(0.2, 1, "up", 1.0, 0.0))
    assert all(isinstance(v, float) for c in contacts for v in (c.t, c.x, c.y))


def test_an_error_late_in_a_long_log_names_its_line():
    lines = [H] + [ev(i * 0.01, 1, "move", 0.5, 0.5) for i in range(200)]
    lines[150] = ev(1.495, 1, "move", 0.5, math.nan)
    assert_error("\n".join(lines) + "\n", 151, "'y' is not finite")


def test_trailing_blank_line_is_an_error():
    assert_error("\n".join([H, E2, E3]) + "\n\n", 4, "empty line")


@pytest.mark.parametrize("key,big", [("t", "1" * 400), ("x", "1" * 5000)],
                         ids=["t 400 digits", "x 5000 digits"])
def test_huge_integer_is_a_touchlog_error_not_a_crash(key, big):
    """An integer too big for a float (or for Python's digit limit) is a bad value, not a crash.

    JSON integers become Python ints of any size; ``math.isfinite`` / ``float`` on them raise
    OverflowError, and json.loads itself raises a plain ValueError past 4300 digits.
    """
    fields = {"t": "0.01", "id": "1", "type": '"move"', "x": "0.5", "y": "0.5"}
    fields[key] = big
    bad = "{" + ", ".join(f'"{k}": {v}' for k, v in fields.items()) + "}"
    text = "\n".join([H, E2, bad, E4]) + "\n"
    with pytest.raises(TouchLogError) as info:
        parse(text)
    assert info.value.line == 3


def test_huge_integer_in_header_surface_is_a_touchlog_error():
    text = surface_with(width_mm=10 ** 400, height_mm=650.0) + "\n" + E2 + "\n"
    with pytest.raises(TouchLogError) as info:
        parse(text)
    assert info.value.line == 1


def test_invalid_utf8_names_the_line_it_is_on(tmp_path):
    path = tmp_path / "latin1.jsonl"
    body = "\n".join([H, E2, E3]).encode() + b'\n{"t": 0.015, "note": "caf\xe9"}\n'
    path.write_bytes(body)
    with pytest.raises(TouchLogError) as info:
        read_touchlog(path)
    assert str(info.value).startswith(f"{path}:4: ")


# --------------------------------------------------------------------------- truncation

def test_truncated_last_line_is_dropped_with_a_warning():
    text = "\n".join([H, E2, E3, '{"t": 0.02, "id": 1, "ty'])
    log = parse(text)
    assert log.contacts == (Contact(0.0, 1, "down", 0.5, 0.5), Contact(0.01, 1, "move", 0.6, 0.5))
    assert len(log.warnings) == 1
    assert log.warnings[0].startswith(f"{SRC}:4: ")
    assert "truncated" in log.warnings[0]


def test_truncated_line_right_after_the_header_leaves_no_contacts():
    log = parse(H + '\n{"t": 0.0, "i')
    assert log.contacts == ()
    assert len(log.warnings) == 1 and log.warnings[0].startswith(f"{SRC}:2: ")


def test_valid_last_line_without_newline_is_kept_without_warning():
    log = parse("\n".join([H, E2, E3, E4]))
    assert len(log.contacts) == 3
    assert log.contacts[-1] == Contact(0.02, 1, "up", 0.6, 0.5)
    assert log.warnings == ()


def test_truncated_line_not_at_the_end_is_an_error():
    assert_error("\n".join([H, E2, '{"t": 0.01, "id": 1, "ty', E4]), 3, "not JSON")


def test_truncated_last_line_that_ends_with_newline_is_an_error():
    """With its newline the line was written completely: it is malformed, not truncated."""
    assert_error("\n".join([H, E2, '{"t": 0.01, "id": 1, "ty']) + "\n", 3, "not JSON")


def test_last_line_without_newline_but_semantically_bad_is_still_an_error():
    """Only a JSON syntax break can be a truncation; valid JSON with a bad value is a defect."""
    assert_error("\n".join([H, E2, ev(0.01, 1, "hover")]), 3, "unknown event type")
    assert_error("\n".join([H, E3, ev(0.001, 1, "up")]), 3, "time goes backwards")


def test_truncated_header_is_an_error():
    assert_error('{"format": "touchframe-touchlog", "vers', 1, "header is not JSON")


# --------------------------------------------------------------------------- forward compat.

def test_unknown_header_and_event_keys_are_ignored():
    header = dict(HEADER, device={"kind": "smartboard", "name": "x", "max_contacts": 2,
                                  "firmware": "9"},
                  scene="sample", note="free text", recorded_by={"who": "me"})
    header["surface"] = dict(HEADER["surface"], dpi=96)
    text = "\n".join([json.dumps(header), ev(0.0, 1, "down", pressure=0.3),
                      ev(0.01, 1, "up", 0.5, 0.5, pressure=None, extra={"a": [1]})]) + "\n"
    log = parse(text)
    assert log.contacts == (Contact(0.0, 1, "down", 0.5, 0.5), Contact(0.01, 1, "up", 0.5, 0.5))
    assert log.surface == SURFACE
    assert log.header["note"] == "free text"
    assert log.max_contacts == 2
    assert log.warnings == ()


def test_surface_without_mm_and_max_contacts_absent():
    text = json.dumps({"format": "touchframe-touchlog", "version": 1,
                       "surface": {"width_px": 800, "height_px": 600, "width_mm": None}}) + "\n"
    log = parse(text)
    assert log.surface == Surface(800, 600)
    assert not log.surface.has_mm
    assert log.max_contacts is None
    assert log.contacts == ()


def test_crlf_line_endings_are_read(tmp_path):
    path = tmp_path / "crlf.jsonl"
    path.write_bytes("\r\n".join([H, E2, E3, E4]).encode() + b"\r\n")
    log = read_touchlog(path)
    assert [c.type for c in log.contacts] == ["down", "move", "up"]
    assert log.warnings == ()


def test_read_touchlog_names_the_path(tmp_path):
    path = tmp_path / "bad.jsonl"
    path.write_text("\n".join([H, E2, ev(0.01, 1, "hover")]) + "\n", encoding="utf-8")
    with pytest.raises(TouchLogError) as info:
        read_touchlog(path)
    assert str(info.value).startswith(f"{path}:3: unknown event type")


def test_read_touchlog_missing_file_is_a_touchlog_error(tmp_path):
    path = tmp_path / "nope.jsonl"
    with pytest.raises(TouchLogError) as info:
        read_touchlog(path)
    assert str(path) in str(info.value)
    assert "\n" not in str(info.value)


# --------------------------------------------------------------------------- writer

CONTACTS = [Contact(0.0, 1, "down", 0.0, 0.02), Contact(0.016, 1, "move", 0.5, 0.06),
            Contact(0.016, 2, "down", 0.25, 1.0), Contact(0.032, 2, "move", 0.125, 0.999999),
            Contact(0.4, 1, "up", 1.0, 0.3), Contact(0.41, 2, "up", 0.125, 0.999999)]


def test_writer_round_trip(tmp_path):
    path = tmp_path / "rec.jsonl"
    header = make_header(SURFACE, device={"kind": "smartboard", "max_contacts": 2}, note="n")
    with TouchLogWriter(path, header) as writer:
        for c in CONTACTS:
            writer.write(c)
    log = read_touchlog(path)
    assert log.contacts == tuple(CONTACTS)
    assert log.header == header
    assert log.surface == SURFACE
    assert log.max_contacts == 2
    assert log.warnings == ()
    assert path.read_text(encoding="utf-8").endswith("\n")


def test_write_touchlog_round_trip_without_mm(tmp_path):
    path = tmp_path / "whole.jsonl"
    write_touchlog(path, make_header(Surface(800, 600)), CONTACTS)
    log = read_touchlog(path)
    assert log.contacts == tuple(CONTACTS)
    assert log.surface == Surface(800, 600)
    assert [p.name for p in tmp_path.iterdir()] == ["whole.jsonl"]


def test_writer_flushes_every_line(tmp_path):
    """A reader (or a crash) sees each sample as soon as write() returns."""
    path = tmp_path / "live.jsonl"
    with TouchLogWriter(path, make_header(SURFACE)) as writer:
        assert read_touchlog(path).contacts == ()
        for n, c in enumerate(CONTACTS, start=1):
            writer.write(c)
            text = path.read_text(encoding="utf-8")
            assert text.count("\n") == n + 1
            assert read_touchlog(path).contacts == tuple(CONTACTS[:n])


def test_writer_refuses_out_of_order_samples_and_keeps_the_file_readable(tmp_path):
    path = tmp_path / "order.jsonl"
    with TouchLogWriter(path, make_header(SURFACE)) as writer:
        writer.write(Contact(1.0, 1, "down", 0.5, 0.5))
        writer.write(Contact(1.0, 1, "move", 0.6, 0.5))  # equal t is fine
        with pytest.raises(ValueError, match="order"):
            writer.write(Contact(0.999, 1, "move", 0.6, 0.5))
        writer.write(Contact(1.5, 1, "up", 0.6, 0.5))
    assert [c.t for c in read_touchlog(path).contacts] == [1.0, 1.0, 1.5]


@pytest.mark.parametrize("bad", [Contact(math.nan, 1, "down", 0.5, 0.5),
                                 Contact(0.1, 1, "down", math.inf, 0.5),
                                 Contact(0.1, 1, "down", 0.5, -math.inf),
                                 Contact(0.1, 1, "down", 0.5, math.nan)],
                         ids=["t nan", "x inf", "y -inf", "y nan"])
def test_writer_refuses_non_finite_samples(tmp_path, bad):
    path = tmp_path / "nan.jsonl"
    with TouchLogWriter(path, make_header(SURFACE)) as writer:
        writer.write(Contact(0.0, 1, "down", 0.5, 0.5))
        with pytest.raises(ValueError, match="non-finite"):
            writer.write(bad)
    assert read_touchlog(path).contacts == (Contact(0.0, 1, "down", 0.5, 0.5),)


@pytest.mark.parametrize("bad", [Contact(0.1, 1, "move", 1.5, 0.5),
                                 Contact(0.1, 1, "hover", 0.5, 0.5),
                                 Contact(0.1, 1.5, "move", 0.5, 0.5)],
                         ids=["x 1.5", "type hover", "id 1.5"])
def test_writer_only_writes_what_the_reader_reads(tmp_path, bad):
    """TouchLogWriter's docstring: 'the writer checks so that what it writes is always readable'.

    So a sample the reader would refuse must be refused by write() (ValueError), not recorded.
    """
    path = tmp_path / "readable.jsonl"
    with TouchLogWriter(path, make_header(SURFACE)) as writer:
        writer.write(Contact(0.0, 1, "down", 0.5, 0.5))
        with contextlib.suppress(ValueError):
            writer.write(bad)
    read_touchlog(path)  # must not raise


def test_write_touchlog_is_atomic_on_success(tmp_path):
    path = tmp_path / "a.jsonl"
    path.write_text("old content\n", encoding="utf-8")
    write_touchlog(path, make_header(SURFACE), CONTACTS)
    assert read_touchlog(path).contacts == tuple(CONTACTS)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.jsonl"]


def test_write_touchlog_bad_sample_leaves_target_untouched_and_no_temp_file(tmp_path):
    path = tmp_path / "a.jsonl"
    path.write_text("old content\n", encoding="utf-8")
    bad = [*CONTACTS[:3], Contact(0.05, 1, "move", math.nan, 0.5), *CONTACTS[3:]]
    with pytest.raises(ValueError):
        write_touchlog(path, make_header(SURFACE), bad)
    assert path.read_text(encoding="utf-8") == "old content\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.jsonl"]


def test_write_touchlog_bad_sample_creates_nothing(tmp_path):
    path = tmp_path / "new.jsonl"
    with pytest.raises(ValueError):
        write_touchlog(path, make_header(SURFACE), [Contact(1.0, 1, "down", 0.5, 0.5),
                                                    Contact(0.5, 1, "up", 0.5, 0.5)])
    assert list(tmp_path.iterdir()) == []


_coord = st.floats(0.0, 1.0).map(lambda v: round(v, 6))
_sample = st.tuples(st.floats(0.0, 1.0).map(lambda v: round(v, 6)), st.integers(0, 2 ** 31),
                    st.sampled_from(["down", "move", "up"]), _coord, _coord)


@hsettings(max_examples=60, deadline=None)
@given(st.lists(_sample, max_size=20))
def test_round_trip_property(tmp_path_factory, samples):
    """Any valid sample list (6-decimal values, the writer's precision) survives write + read."""
    contacts = [Contact(t, i, k, x, y) for t, i, k, x, y in samples]
    contacts.sort(key=lambda c: c.t)
    path = tmp_path_factory.mktemp("rt") / "p.jsonl"
    write_touchlog(path, make_header(SURFACE), contacts)
    assert read_touchlog(path).contacts == tuple(contacts)


# --------------------------------------------------------------------------- CLI

def run_replay(path, *args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "touchframe.commands.main", "replay", str(path), *args],
                          capture_output=True, text=True, timeout=60)


def assert_one_line_error(proc: subprocess.CompletedProcess, must_contain: str) -> None:
    assert proc.returncode == 2, proc.stderr
    assert "Traceback" not in proc.stderr
    lines = proc.stderr.splitlines()
    assert len(lines) == 1, proc.stderr
    assert must_contain in lines[0], lines[0]
    assert lines[0].startswith("touchframe: error: ")


CLI_BAD = {
    "bad JSON on line 3": ("\n".join([H, E2, '{"t": 0.01,, "id": 1}', E4]) + "\n", 3),
    "NaN on line 2": ("\n".join([H, ev(0.0, x=math.nan), E4]) + "\n", 2),
    "time backwards on line 4": ("\n".join([H, E2, E4, E3]) + "\n", 4),
    "missing header": ("\n".join([E2, E3]) + "\n", 1),
    "huge integer on line 3": ("\n".join([H, E2, '{"t": 1' + "0" * 400 + ', "id": 1, '
                                          '"type": "move", "x": 0.5, "y": 0.5}']) + "\n", 3),
}


@pytest.mark.parametrize("text,line", list(CLI_BAD.values()), ids=list(CLI_BAD))
def test_cli_bad_log_exits_2_with_one_line(tmp_path, text, line):
    path = tmp_path / "bad.jsonl"
    path.write_text(text, encoding="utf-8")
    proc = run_replay(path)
    assert_one_line_error(proc, f"{path}:{line}: ")
    assert proc.stdout == ""


def test_cli_max_contacts_zero_exits_2_with_one_line(tmp_path):
    path = tmp_path / "zero.jsonl"
    path.write_text(header_with(device={"max_contacts": 0}) + "\n" + E2 + "\n")
    proc = run_replay(path)
    assert_one_line_error(proc, f"{path}:1: header device.max_contacts must be a positive integer, got 0")


def test_cli_missing_file_exits_2_with_one_line(tmp_path):
    path = tmp_path / "missing.jsonl"
    assert_one_line_error(run_replay(path), str(path))


def test_cli_truncated_last_line_warns_and_exits_0(tmp_path):
    path = tmp_path / "cut.jsonl"
    path.write_text("\n".join([H, E2, E3, E4, '{"t": 0.5, "id": 1, "type": "do']),
                    encoding="utf-8")
    proc = run_replay(path, "--final")
    assert proc.returncode == 0, proc.stderr
    assert "Traceback" not in proc.stderr
    lines = proc.stderr.splitlines()
    assert len(lines) == 1, proc.stderr
    assert "warning" in lines[0] and f"{path}:5:" in lines[0] and "truncated" in lines[0]
    assert json.loads(proc.stdout.splitlines()[-1])["state"] == "Idle"
