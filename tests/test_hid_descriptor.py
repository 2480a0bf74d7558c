"""The report-descriptor parser, checked against a real SMART board's descriptor read by hand.

Expected values below come from reading ``devices/hid/fixtures/smart_0b8c_0092.rdesc.hex``
item by item (the comments quote the items), not from the parser's own output.
"""

from __future__ import annotations

import hashlib
import io
from pathlib import Path

import pytest
from conftest import ROOT

from devices.hid import FIXTURES, fixture
from devices.hid.descriptor import (
    MAX_REPORT_COUNT,
    DescriptorError,
    ReportDescriptor,
    iter_items,
    parse_hex,
)
from devices.hid.usages import (
    APPLICATION,
    DG_CONFIDENCE,
    DG_CONTACT_COUNT,
    DG_CONTACT_ID,
    DG_CONTACT_MAX,
    DG_DEVICE_CONFIGURATION,
    DG_DEVICE_INDEX,
    DG_FINGER,
    DG_INPUT_MODE,
    DG_TIP_SWITCH,
    DG_TOUCH_SCREEN,
    GD_X,
    GD_Y,
    LOGICAL,
    usage_name,
)

SMART_HEX = ROOT / "devices" / "hid" / "fixtures" / "smart_0b8c_0092.rdesc.hex"
SMART_SHA256 = "edbcee0766ab11e164c14cdc1913143657c0e8b17ebabe6655734384d6b2962e"
"""Of the descriptor's 1334 bytes as hid-tools publishes them (``SmartTechDigitizer``)."""


def parse(hex_text: str) -> ReportDescriptor:
    return ReportDescriptor.from_hex(hex_text)


@pytest.fixture(scope="module")
def smart() -> ReportDescriptor:
    return ReportDescriptor.from_bytes(fixture("smart"))


# ----------------------------------------------------------------------------- the SMART board


def test_packaged_smart_fixture_is_the_published_descriptor():
    assert parse_hex(SMART_HEX.read_text()) == fixture("smart")
    assert len(fixture("smart")) == 1334
    assert hashlib.sha256(fixture("smart")).hexdigest() == SMART_SHA256


def test_smart_report_sizes(smart):
    # report 3: 4 fingers x 96 bits + Contact Count (8 bits) = 392 bits = 49 bytes + id byte
    r3 = smart.report("input", 3)
    assert (r3.bits, r3.data_bytes, r3.length) == (392, 49, 50)
    # report 1 (mouse): 3 buttons + 5 padding bits + X, Y of 16 bits = 40 bits
    assert smart.report("input", 1).length == 6
    # report 2 (vendor): Report Count 0x3f of 8 bits
    assert smart.report("input", 2).length == 64
    # feature 4: Input Mode + Device Index, 8 bits each
    assert smart.report("feature", 4).length == 3
    assert smart.numbered and smart.warnings == ()
    assert smart.max_length("input") == 64


def test_smart_report_3_field_layout(smart):
    r3 = smart.report("input", 3)
    data = [f for f in r3.fields if not f.is_constant]
    # per finger: 75 01 95 02 09 42 09 47 81 02 / 75 04 25 0f 09 30 81 02 / 75 08 09 51 81 02 /
    # 75 10 ... 09 3f 81 02 / 09 48 81 02 / 09 49 81 02 / 05 01 09 30 81 02 / 09 31 81 02
    for k in range(4):
        base = 96 * k
        tip, pressure, cid, azimuth, width, height, x, y = data[8 * k : 8 * k + 8]
        assert (tip.bit_offset, tip.size, tip.count) == (base, 1, 2)
        assert (tip.usage(0), tip.usage(1)) == (DG_TIP_SWITCH, DG_CONFIDENCE)
        assert (pressure.bit_offset, pressure.size, pressure.logical_max) == (base + 4, 4, 15)
        assert (cid.usage(0), cid.bit_offset, cid.size, cid.logical_max) == (DG_CONTACT_ID, base + 8, 8, 255)
        assert (azimuth.bit_offset, azimuth.size, azimuth.logical_max) == (base + 16, 16, 36000)
        assert azimuth.unit == 0x14 and azimuth.physical_range == (0, 36000)
        assert (width.bit_offset, height.bit_offset) == (base + 32, base + 48)
        assert (x.usage(0), x.bit_offset, x.size) == (GD_X, base + 64, 16)
        assert (y.usage(0), y.bit_offset, y.size) == (GD_Y, base + 80, 16)
        # 26 ff 0f: logical 0..4095; 46 c8 37 / 46 68 1f: physical 14280 / 8040;
        # 65 11 (SI linear cm), 55 0e (exponent -2); Physical Minimum 35 00 from the mouse
        # collection (globals persist across collections)
        assert (x.logical_min, x.logical_max, x.physical_range) == (0, 4095, (0, 14280))
        assert (y.logical_min, y.logical_max, y.physical_range) == (0, 4095, (0, 8040))
        assert (x.unit, x.unit_exponent) == (0x11, -2)
        assert x.in_collection(DG_FINGER).kind == LOGICAL
        assert x.application.usage == DG_TOUCH_SCREEN
        assert not x.signed and x.is_variable and not x.is_relative
    count = data[-1]
    assert (count.usage(0), count.bit_offset, count.size, count.logical_max) == (DG_CONTACT_COUNT, 384, 8, 10)
    padding = [f for f in r3.fields if f.is_constant]
    assert [(f.bit_offset, f.size, f.count) for f in padding] == [(96 * k + 2, 1, 2) for k in range(4)]


def test_smart_collections_and_features(smart):
    apps = [c for c in smart.collections if c.kind == APPLICATION]
    # 05 01 09 02 (Mouse), 05 0d 09 06 (White Board), 09 04 x3 Touch Screen, 09 0e, 09 02 x4 Pen
    assert [usage_name(c.usage) for c in apps] == [
        "Mouse", "White Board", "Touch Screen", "Device Configuration", "Touch Screen",
        "Touch Screen", "Pen", "Pen", "Pen", "Pen"]
    fingers = [c for c in smart.collections if c.usage == DG_FINGER]
    assert len(fingers) == 5  # 4 in report 3, 1 in report 6
    mode = smart.report("feature", 4).fields[0]
    assert (mode.usage(0), mode.usage(1), mode.size, mode.count) == (DG_INPUT_MODE, DG_DEVICE_INDEX, 8, 2)
    assert (mode.logical_min, mode.logical_max) == (0, 2)  # 15 00 25 02
    assert mode.application.usage == DG_DEVICE_CONFIGURATION
    assert mode.collection.usage == 0x0D0023 and mode.collection.kind == LOGICAL  # 09 23 a1 02
    cmax = smart.report("feature", 3).fields[0]
    assert (cmax.usage(0), cmax.logical_max) == (DG_CONTACT_MAX, 10)


def test_smart_mouse_usage_range_and_buffered_vendor_flags(smart):
    buttons = smart.report("input", 1).fields[0]
    # 05 09 19 01 29 03 ... 95 03 75 01 81 02
    assert buttons.usage_ranges == ((0x090001, 0x090003),)
    assert [buttons.usage(i) for i in range(3)] == [0x090001, 0x090002, 0x090003]
    vendor = smart.report("input", 2).fields[0]
    assert vendor.flags == 0x0102 and vendor.count == 63  # 82 02 01: Data,Var,Abs,Buffered Bytes


# ------------------------------------------------------------------------------ item layer


def test_items_sizes_and_long_item_skipped():
    warnings: list[str] = []
    data = bytes.fromhex("05 0d fe 02 10 aa bb 27 ff ff 00 00 c0")
    items = list(iter_items(data, warnings))
    assert [(i.offset, i.name, i.data) for i in items] == [
        (0, "Usage Page", b"\x0d"), (7, "Logical Maximum", b"\xff\xff\x00\x00"), (12, "End Collection", b"")]
    assert len(warnings) == 1 and "long item" in warnings[0]


@pytest.mark.parametrize(("hex_text", "lo", "hi"), [
    ("15 81 25 7f", -127, 127),       # negative minimum: the maximum is signed too
    ("15 00 25 ff", 0, 255),          # kernel rule: minimum >= 0 -> maximum unsigned
    ("15 00 26 ff 00", 0, 255),
    ("16 00 80 26 ff 7f", -32768, 32767),
    ("17 00 00 00 80 27 ff ff ff 7f", -(2**31), 2**31 - 1),
    ("15 ff 25 01", -1, 1),
    ("25 ff 15 80", -128, -1),        # minimum after maximum: maximum re-read signed
])
def test_logical_range_signs(hex_text, lo, hi):
    d = parse(f"{hex_text} 75 08 95 01 81 02")
    f = d.fields[0]
    assert (f.logical_min, f.logical_max) == (lo, hi)
    assert f.signed == (lo < 0)


@pytest.mark.parametrize(("item", "exponent"), [("55 0e", -2), ("55 0f", -1), ("55 07", 7),
                                                 ("55 08", -8), ("55 00", 0), ("55 fd", -3)])
def test_unit_exponent_nibble(item, exponent):
    assert parse(f"{item} 75 08 95 01 81 02").fields[0].unit_exponent == exponent


def test_push_pop_restores_globals():
    # Usage Page GD, Log Max 100, Push, Log Max 5 + Unit, Input, Pop, Input
    d = parse("05 01 25 64 75 08 95 01 a4 25 05 65 11 09 30 81 02 b4 09 31 81 02")
    x, y = d.fields
    assert (x.logical_max, x.unit, x.usage(0)) == (5, 0x11, GD_X)
    assert (y.logical_max, y.unit, y.usage(0)) == (100, 0, GD_Y)


def test_push_pop_in_real_ntrig_descriptor():
    d = ReportDescriptor.from_bytes(fixture("ntrig"))
    fingers = [f for f in d.report("input", 3).fields if f.usage(0) == GD_X]
    assert len(fingers) == 2 and all(f.count == 2 and f.unit == 0x11 and f.unit_exponent == -2
                                     for f in fingers)
    # after b4 (Pop) the unit is back to none for the vendor bytes that follow
    vendor = [f for f in d.report("input", 3).fields if f.usage(0) == 0xFF000002]
    assert vendor and all(f.unit == 0 and f.unit_exponent == 0 for f in vendor)


def test_extended_usage_and_page_at_main_item():
    # 0b 30 00 01 00: a 4-byte usage carries its own page (X) under Usage Page Digitizers
    d = parse("05 0d 0b 30 00 01 00 75 08 95 01 81 02")
    assert d.fields[0].usage(0) == GD_X
    # a short usage takes the page in effect at the main item (HID 6.2.2.8, Windows and Linux)
    d = parse("05 0d 09 30 05 01 75 08 95 01 81 02")
    assert d.fields[0].usage(0) == GD_X


def test_last_usage_repeats_and_huge_range_is_cheap():
    d = parse("05 01 09 30 75 08 95 03 81 02")
    assert [d.fields[0].usage(i) for i in range(3)] == [GD_X] * 3
    d = parse("05 01 19 00 2a ff ff 75 01 96 00 30 81 00")  # array of 12288 with 65536 usages
    f = d.fields[0]
    assert f.is_array and f.usage_count == 65536 and f.usage(70000) == 0x01FFFF


def test_report_ids_split_reports():
    d = parse("85 01 75 08 95 02 81 02 85 02 95 03 81 02 85 01 95 01 81 02")
    assert d.report("input", 1).length == 1 + 3 and d.report("input", 2).length == 1 + 3
    assert [f.bit_offset for f in d.report("input", 1).fields] == [0, 16]


def test_unnumbered_report_has_no_id_byte():
    d = parse("75 08 95 04 81 02")
    assert not d.numbered and d.report("input", 0).length == 4


def test_nested_collections_path():
    d = parse("05 0d 09 04 a1 01 09 22 a1 02 09 20 a1 00 09 42 75 01 95 01 81 02 c0 c0 c0")
    path = d.fields[0].collection.path()
    assert [(c.kind, c.usage) for c in path] == [(1, DG_TOUCH_SCREEN), (2, DG_FINGER), (0, 0x0D0020)]


def test_from_stream_and_from_path(tmp_path: Path):
    raw = fixture("parallel10")
    assert ReportDescriptor.from_stream(io.BytesIO(raw)).data == raw
    binary = tmp_path / "ilitek.bin"
    binary.write_bytes(raw)
    assert ReportDescriptor.from_path(binary).data == raw
    assert ReportDescriptor.from_path(FIXTURES / "ilitek_222a_0015.rdesc.hex").data == raw


def test_parse_hex_comments_and_errors():
    assert parse_hex("# header\n05 0d  # usage page\n0x09 04\n") == bytes.fromhex("05 0d 09 04")
    with pytest.raises(DescriptorError, match=r"byte 2 .*not a hex byte: 'zz'"):
        parse_hex("05 0d zz")


@pytest.mark.parametrize(("name", "count", "slots_report", "length"), [
    ("ilitek_222a_0015", 10, 4, 56), ("3m_0596_051c", 6, 19, 64), ("ntrig_1b96_0c03", 2, 3, 46)])
def test_other_real_fixtures_parse(name, count, slots_report, length):
    d = ReportDescriptor.from_bytes(fixture(name))
    assert d.warnings == ()
    assert d.report("input", slots_report).length == length
    fingers = {f.in_collection(DG_FINGER) for f in d.report("input", slots_report).fields} - {None}
    assert len(fingers) == count


# ------------------------------------------------------------------------------ errors


@pytest.mark.parametrize(("hex_text", "offset", "message"), [
    ("05 0d 26 ff", 2, "truncated"),
    ("fe 05 01", 0, "long item needs 5 data bytes"),
    ("75 08 b4", 2, "Pop without Push"),
    ("c0", 0, "End Collection without Collection"),
    ("05 0d 09 04 a1 01 85 01", 4, "never closed"),
    ("85 00", 0, "Report ID 0 outside 1..255"),
    ("86 00 01", 0, "Report ID 256"),
    ("76 2c 01", 0, "Report Size 300"),
    ("96 01 30", 0, f"Report Count 12289 > {MAX_REPORT_COUNT}"),
    ("76 00 01 96 00 30 81 02", 6, "longer than 65536 bytes"),
    ("a4 " * 17, 16, "more than 16 nested Push"),
])
def test_descriptor_errors_are_one_line_with_offset(hex_text, offset, message):
    with pytest.raises(DescriptorError) as info:
        parse(hex_text)
    text = str(info.value)
    assert text.startswith(f"report descriptor byte {offset} (")
    assert message in text and "\n" not in text
    assert info.value.offset == offset
