"""Finger decoding on real descriptors, with reports built byte by byte in the test.

Each ``*_report`` helper below is an encoder written from the descriptor read by hand (the
layout is in its docstring), independent of the decoder's plan, so a wrong offset in the
plan cannot agree with itself.  Expected coordinates are raw / logical maximum.
"""

from __future__ import annotations

import pytest

from devices.hid import fixture
from devices.hid.descriptor import DescriptorError
from devices.hid.digitizer import DigitizerDecoder, ReportError, bench_reports, make_stream
from devices.hid.plan import compile_plan
from touchframe.events import Contact

EPS = 1e-9


def smart_report(fingers, count=None, size=50):
    """SMART 0b8c:0092 input report 3 (50 bytes), from its descriptor:

    byte 0          report id 0x03
    finger k = 0..3 at b = 1 + 12k (Finger collection: 75 01 95 02 09 42 09 47 81 02 ...)
      b+0           bit0 Tip Switch, bit1 Confidence, bits 2-3 constant, bits 4-7 Tip Pressure
      b+1           Contact Identifier (8 bits, 0..255)
      b+2..b+3      Azimuth, b+4..b+5 Width, b+6..b+7 Height (16 bits each, little-endian)
      b+8..b+9      X (0..4095),  b+10..b+11  Y (0..4095)
    byte 49         Contact Count (0..10)

    ``fingers``: (contact id, tip, x, y[, confidence]).
    """
    buf = bytearray(size)
    buf[0] = 0x03
    for k, finger in enumerate(fingers):
        cid, tip, x, y, *rest = finger
        confidence = rest[0] if rest else 1
        b = 1 + 12 * k
        buf[b] = (1 if tip else 0) | (2 if confidence else 0) | (0xF << 4)
        buf[b + 1] = cid
        buf[b + 2 : b + 4] = (9000).to_bytes(2, "little")  # azimuth, ignored
        buf[b + 4 : b + 8] = bytes([40, 0, 50, 0])  # width, height, ignored
        buf[b + 8 : b + 10] = x.to_bytes(2, "little")
        buf[b + 10 : b + 12] = y.to_bytes(2, "little")
    buf[49] = len(fingers) if count is None else count
    return bytes(buf)


def ilitek_report(fingers, count=None):
    """Ilitek 222a:0015 input report 4 (56 bytes):

    byte 0          report id 0x04
    finger k = 0..9 at b = 1 + 5k
      b+0           bits 0-5 Contact Identifier (0..63), bit 6 Tip Switch, bit 7 constant
      b+1..b+2      X (0..5826 = 26 c2 16),  b+3..b+4  Y (0..3266 = 26 c2 0c)
    bytes 51..54    Scan Time (32 bits)
    byte 55         Contact Count (0..127)
    """
    buf = bytearray(56)
    buf[0] = 0x04
    for k, (cid, tip, x, y) in enumerate(fingers):
        b = 1 + 5 * k
        buf[b] = cid | (0x40 if tip else 0)
        buf[b + 1 : b + 3] = x.to_bytes(2, "little")
        buf[b + 3 : b + 5] = y.to_bytes(2, "little")
    buf[51:55] = (123456).to_bytes(4, "little")
    buf[55] = len(fingers) if count is None else count
    return bytes(buf)


def threem_report(fingers, count):
    """3M 0596:051c input report 19 (0x13, 64 bytes):

    byte 0          report id 0x13
    finger k = 0..5 at b = 1 + 10k
      b+0           bit0 Tip Switch, bit1 constant, bit2 Confidence, bits 3-7 constant
      b+1           Contact Identifier (8 bits)
      b+2..b+3      X (0..32767),  b+4..b+5  Y (0..32767)
      b+6..b+9      two vendor 16-bit values
    byte 61         Contact Count (0..20), bytes 62..63 Scan Time
    """
    buf = bytearray(64)
    buf[0] = 0x13
    for k, (cid, tip, x, y) in enumerate(fingers):
        b = 1 + 10 * k
        buf[b] = (1 if tip else 0) | 0x04
        buf[b + 1] = cid
        buf[b + 2 : b + 4] = x.to_bytes(2, "little")
        buf[b + 4 : b + 6] = y.to_bytes(2, "little")
        buf[b + 6 : b + 10] = b"\xaa\xbb\xcc\xdd"
    buf[61] = count
    return bytes(buf)


def ntrig_report(fingers, count):
    """N-Trig 1b96:0c03 input report 3 (46 bytes):

    byte 0          report id 0x03, bytes 1..2 vendor
    finger k = 0..1 at b = 3 + 19k
      b+0           bit0 Tip Switch, bit1 constant, bit2 Confidence, bits 3-7 constant
      b+1..b+2      Contact Identifier (16 bits)
      b+3..b+4      X (0..9600 = 26 80 25), b+5..b+6 second X of the same field (Report Count 2)
      b+7..b+8      Y (0..7200 = 26 20 1c), b+9..b+10 second Y
      b+11..b+14    Width, Height;  b+15..b+18 vendor
    byte 41         Contact Count, bytes 42..45 Scan Time
    """
    buf = bytearray(46)
    buf[0] = 0x03
    for k, (cid, tip, x, y) in enumerate(fingers):
        b = 3 + 19 * k
        buf[b] = (1 if tip else 0) | 0x04
        buf[b + 1 : b + 3] = cid.to_bytes(2, "little")
        buf[b + 3 : b + 5] = x.to_bytes(2, "little")
        buf[b + 5 : b + 7] = (9999).to_bytes(2, "little")  # must not be read as a finger
        buf[b + 7 : b + 9] = y.to_bytes(2, "little")
        buf[b + 9 : b + 11] = (7777).to_bytes(2, "little")
    buf[41] = count
    return bytes(buf)


def check(contacts, expected):
    """``expected``: (t, id, type, raw x / max, raw y / max) — compared within EPS."""
    assert len(contacts) == len(expected), contacts
    for c, (t, cid, kind, x, y) in zip(contacts, expected, strict=True):
        assert isinstance(c, Contact)
        assert (c.t, c.id, c.type) == (t, cid, kind)
        assert abs(c.x - x) < EPS and abs(c.y - y) < EPS, (c, x, y)


@pytest.fixture
def smart() -> DigitizerDecoder:
    return DigitizerDecoder.from_descriptor(fixture("smart"))


# -------------------------------------------------------------------------- properties


def test_smart_properties(smart):
    assert smart.report_ids == frozenset({3})
    assert smart.max_contacts == 10  # feature 3: 09 55 with 25 0a
    # surface: X Physical Maximum 46 c8 37 = 14280, Physical Minimum 0, Unit 65 11 (SI linear,
    # centimetre), Unit Exponent 55 0e (-2): 14280 x 10^-2 cm = 142.80 cm = 1428.0 mm;
    # Y 46 68 1f = 8040 -> 80.40 cm = 804.0 mm
    assert smart.surface_mm == (1428.0, 804.0)
    # feature 4 (3 bytes): byte 0 id, byte 1 Input Mode (8 bits), byte 2 Device Index;
    # 2 = multi-input touch screen (Linux MT_INPUTMODE_TOUCHSCREEN); the field's max is 2
    assert smart.input_mode == (4, bytes([0x04, 0x02, 0x00]))


@pytest.mark.parametrize(("name", "ids", "max_contacts", "mm", "mode"), [
    # 46 b3 08 = 2227, 46 e4 04 = 1252, cm, 10^-2 -> 222.7 x 125.2 mm; no Input Mode
    ("parallel10", {4}, 10, (222.7, 125.2), None),
    # 46 d1 12 = 4817, 46 b2 0b = 2994 -> 481.7 x 299.4 mm; Input Mode in feature 0x11
    ("hybrid", {19}, 20, (481.7, 299.4), (0x11, bytes([0x11, 0x02, 0x00]))),
    # 46 15 0a = 2581, 46 b4 05 = 1460 -> 258.1 x 146.0 mm; Contact Count Maximum 25 0b
    ("ntrig", {3}, 11, (258.1, 146.0), None),
])
def test_other_fixture_properties(name, ids, max_contacts, mm, mode):
    d = DigitizerDecoder.from_descriptor(fixture(name))
    assert d.report_ids == frozenset(ids) and d.max_contacts == max_contacts
    assert d.surface_mm is not None and all(abs(a - b) < 1e-9 for a, b in zip(d.surface_mm, mm, strict=True))
    assert d.input_mode == mode


def test_smart_plan_offsets():
    plan = compile_plan(fixture("smart")).reports[3]
    assert plan.length == 50 and len(plan.slots) == 4
    assert (plan.contact_count.byte_offset, plan.contact_count.bit_size) == (49, 8)
    for k, slot in enumerate(plan.slots):
        b = 1 + 12 * k
        assert (slot.tip.byte_offset, slot.tip.bit_shift, slot.tip.bit_size) == (b, 0, 1)
        assert (slot.confidence.byte_offset, slot.confidence.bit_shift) == (b, 1)
        assert (slot.contact_id.byte_offset, slot.contact_id.bit_size) == (b + 1, 8)
        assert (slot.width.byte_offset, slot.height.byte_offset) == (b + 4, b + 6)
        assert (slot.x.byte_offset, slot.x.bit_shift, slot.x.bit_size, slot.x.signed) == (b + 8, 0, 16, False)
        assert (slot.y.byte_offset, slot.y.bit_size) == (b + 10, 16)
        assert slot.x.scale == 1 / 4095 and slot.in_range is None
    assert "def extract" in plan.source


# -------------------------------------------------------------------------- SMART frames


def test_smart_down_move_up(smart):
    check(smart.decode(smart_report([(5, 1, 1000, 2000)]), 0.0),
          [(0.0, 5, "down", 1000 / 4095, 2000 / 4095)])
    check(smart.decode(smart_report([(5, 1, 1100, 2100), (9, 1, 3000, 500)]), 0.01),
          [(0.01, 5, "move", 1100 / 4095, 2100 / 4095), (0.01, 9, "down", 3000 / 4095, 500 / 4095)])
    # finger 5 lifts (tip 0, its X/Y zeroed as many boards do): up at its last position
    check(smart.decode(smart_report([(5, 0, 0, 0), (9, 1, 3010, 510)]), 0.02),
          [(0.02, 5, "up", 1100 / 4095, 2100 / 4095), (0.02, 9, "move", 3010 / 4095, 510 / 4095)])
    check(smart.decode(smart_report([(9, 0, 3010, 510)]), 0.03), [(0.03, 9, "up", 3010 / 4095, 510 / 4095)])
    assert smart.decode(smart_report([], count=0), 0.04) == []
    assert smart.finish(0.05) == [] and not smart.warnings


def test_smart_four_fingers_in_one_report_and_missing_means_up(smart):
    fingers = [(k, 1, 100 * k + 1, 4095 - k) for k in range(4)]
    check(smart.decode(smart_report(fingers), 1.0),
          [(1.0, k, "down", (100 * k + 1) / 4095, (4095 - k) / 4095) for k in range(4)])
    # next frame: only 0 and 2 reported (Contact Count 2) -> 1 and 3 went away
    out = smart.decode(smart_report([fingers[0], fingers[2]]), 1.1)
    assert [(c.id, c.type) for c in out] == [(1, "up"), (3, "up"), (0, "move"), (2, "move")]
    assert abs(out[0].x - 101 / 4095) < EPS


def test_smart_slots_past_the_contact_count_are_padding(smart):
    report = smart_report([(1, 1, 10, 20), (2, 1, 30, 40)], count=1)
    check(smart.decode(report, 0.0), [(0.0, 1, "down", 10 / 4095, 20 / 4095)])


def test_confidence_zero_ends_a_finger(smart):
    smart.decode(smart_report([(3, 1, 500, 500)]), 0.0)
    out = smart.decode(smart_report([(3, 1, 600, 600, 0)]), 0.1)  # palm: confidence 0
    assert [(c.id, c.type, c.x) for c in out] == [(3, "up", 500 / 4095)]


def test_duplicate_id_in_a_frame_is_ignored(smart):
    out = smart.decode(smart_report([(7, 1, 10, 10), (7, 1, 900, 900)]), 0.0)
    assert [(c.id, c.type, c.x) for c in out] == [(7, "down", 10 / 4095)]
    assert smart.warnings["duplicate contact id in one frame"] == 1


def test_smart_hybrid_frame_of_six(smart):
    """Six fingers on a 4-slot report: count 6 in the first report, 0 in the follower."""
    fingers = [(10 + k, 1, 200 * k, 300 * k) for k in range(6)]
    assert smart.decode(smart_report(fingers[:4], count=6), 2.0) == []
    out = smart.decode(smart_report(fingers[4:], count=0), 2.001)
    check(out, [(2.001, 10 + k, "down", 200 * k / 4095, 300 * k / 4095) for k in range(6)])
    # the next frame drops finger 12: up, then moves, again in two reports
    moved = [f for f in fingers if f[0] != 12]
    assert smart.decode(smart_report(moved[:4], count=5), 2.01) == []
    out = smart.decode(smart_report(moved[4:], count=0), 2.011)
    assert [(c.id, c.type) for c in out] == [(12, "up")] + [(f[0], "move") for f in moved]


def test_incomplete_hybrid_frame_is_flushed_without_ups(smart):
    smart.decode(smart_report([(1, 1, 10, 10)]), 0.0)
    assert smart.decode(smart_report([(2, 1, 20, 20), (3, 1, 30, 30), (4, 1, 40, 40), (5, 1, 50, 50)],
                                     count=6), 0.1) == []
    # a new frame starts before the follower: what came is kept, finger 1 is not ended
    out = smart.decode(smart_report([(1, 1, 11, 11)]), 0.2)
    assert [(c.t, c.id, c.type) for c in out] == [(0.2, 2, "down"), (0.2, 3, "down"), (0.2, 4, "down"),
                                                  (0.2, 5, "down"), (0.2, 2, "up"), (0.2, 3, "up"),
                                                  (0.2, 4, "up"), (0.2, 5, "up"), (0.2, 1, "move")]
    assert smart.warnings["hybrid frame incomplete"] == 1


def test_out_of_range_values_are_clamped_and_counted(smart):
    out = smart.decode(smart_report([(1, 1, 5000, 65535)]), 0.0)
    check(out, [(0.0, 1, "down", 1.0, 1.0)])
    assert smart.warnings["X above logical maximum"] == 1
    assert smart.warnings["Y above logical maximum"] == 1


def test_time_going_backwards_keeps_the_last_time(smart):
    smart.decode(smart_report([(1, 1, 10, 10)]), 5.0)
    out = smart.decode(smart_report([(1, 1, 20, 20)]), 4.0)
    assert out[0].t == 5.0 and smart.warnings["time went backwards"] == 1


def test_finish_ends_everything(smart):
    smart.decode(smart_report([(1, 1, 10, 10), (2, 1, 20, 20)]), 0.0)
    out = smart.finish(0.5)
    assert [(c.t, c.id, c.type) for c in out] == [(0.5, 1, "up"), (0.5, 2, "up")]
    assert smart.finish(0.6) == []


# -------------------------------------------------------------------------- bad reports


def test_bad_reports(smart):
    with pytest.raises(ReportError, match="empty"):
        smart.decode(b"", 0.0)
    with pytest.raises(ReportError, match="input report id 99 is not in the report descriptor"):
        smart.decode(bytes([99]) + bytes(49), 0.0)
    with pytest.raises(ReportError, match="input report 3 truncated: 49 bytes, the descriptor says 50"):
        smart.decode(smart_report([(1, 1, 1, 1)])[:49], 0.0)
    with pytest.raises(ReportError, match="too long: 65 bytes"):
        smart.decode(smart_report([(1, 1, 1, 1)], size=65), 0.0)
    with pytest.raises(ReportError, match="input report 1 truncated"):
        smart.decode(bytes([1, 0, 0]), 0.0)


def test_declared_reports_without_fingers_decode_to_nothing(smart):
    assert smart.decode(bytes([1, 1, 0, 8, 0, 8]), 0.0) == []  # the mouse report
    assert smart.decode(bytes([6]) + bytes(9), 0.0) == []  # single-touch report 6, Tip Switch 0


def test_windows_padding_up_to_the_longest_input_report_is_accepted(smart):
    out = smart.decode(smart_report([(1, 1, 10, 20)], size=64), 0.0)
    check(out, [(0.0, 1, "down", 10 / 4095, 20 / 4095)])


# -------------------------------------------------------------------------- other real devices


def test_ilitek_parallel_ten_fingers():
    d = DigitizerDecoder.from_descriptor(fixture("parallel10"))
    fingers = [(k * 6, 1, 580 * k + 3, 3266 - 320 * k) for k in range(10)]
    check(d.decode(ilitek_report(fingers), 0.0),
          [(0.0, k * 6, "down", (580 * k + 3) / 5826, (3266 - 320 * k) / 3266) for k in range(10)])
    moved = [(cid, 1, x + 1, y - 1) for cid, _, x, y in fingers]
    out = d.decode(ilitek_report(moved), 0.008)
    assert [c.type for c in out] == ["move"] * 10
    assert abs(out[9].x - (580 * 9 + 4) / 5826) < EPS
    # fingers 18 and 42 lift with tip 0; finger 54 simply is not reported any more
    lifted = [(cid, 0 if cid in (18, 42) else 1, x, y) for cid, _, x, y in moved if cid != 54]
    out = d.decode(ilitek_report(lifted), 0.016)
    assert [(c.id, c.type) for c in out if c.type == "up"] == [(18, "up"), (42, "up"), (54, "up")]
    assert sum(c.type == "move" for c in out) == 7


def test_3m_hybrid_twenty_fingers_in_four_reports():
    d = DigitizerDecoder.from_descriptor(fixture("hybrid"))
    fingers = [(k + 1, 1, 1600 * k, 32767 - 1600 * k) for k in range(20)]
    reports = [threem_report(fingers[i : i + 6], 20 if i == 0 else 0) for i in range(0, 20, 6)]
    assert len(reports) == 4
    for r in reports[:3]:
        assert d.decode(r, 1.0) == []
    check(d.decode(reports[3], 1.0),
          [(1.0, k + 1, "down", 1600 * k / 32767, (32767 - 1600 * k) / 32767) for k in range(20)])
    # a report with Contact Count 0 and no frame pending is an empty frame: all 20 go up
    out = d.decode(threem_report([], 0), 1.1)
    assert [(c.id, c.type) for c in out] == [(k + 1, "up") for k in range(20)]
    assert d.finish(1.2) == []


def test_3m_count_zero_report_is_an_empty_frame():
    d = DigitizerDecoder.from_descriptor(fixture("hybrid"))
    d.decode(threem_report([(1, 1, 100, 200)], 1), 0.0)
    out = d.decode(threem_report([], 0), 0.1)
    assert [(c.id, c.type, c.x) for c in out] == [(1, "up", 100 / 32767)]


def test_ntrig_hybrid_with_push_pop_and_double_x():
    d = DigitizerDecoder.from_descriptor(fixture("ntrig"))
    fingers = [(300, 1, 9600, 0), (301, 1, 4800, 3600), (302, 1, 1, 7200)]
    assert d.decode(ntrig_report(fingers[:2], 3), 0.0) == []
    check(d.decode(ntrig_report(fingers[2:], 0), 0.001),
          [(0.001, 300, "down", 1.0, 0.0), (0.001, 301, "down", 0.5, 0.5),
           (0.001, 302, "down", 1 / 9600, 1.0)])
    assert not d.warnings


# -------------------------------------------------------------------------- descriptors without fingers


@pytest.mark.parametrize("hex_text", [
    # a mouse
    "05 01 09 02 a1 01 09 01 a1 00 05 09 19 01 29 03 15 00 25 01 95 03 75 01 81 02 95 01 75 05 81 03 "
    "05 01 09 30 09 31 15 81 25 7f 75 08 95 02 81 06 c0 c0",
    # a touch screen whose finger has a tip and an id but no X/Y
    "05 0d 09 04 a1 01 85 01 09 22 a1 02 09 42 15 00 25 01 75 01 95 01 81 02 95 07 81 03 "
    "09 51 75 08 95 01 26 ff 00 81 02 c0 c0",
    # X and Y in a pen application only
    "05 0d 09 02 a1 01 85 02 09 20 a1 00 09 42 15 00 25 01 75 01 95 08 81 02 05 01 09 30 09 31 "
    "26 ff 0f 75 10 95 02 81 02 c0 c0",
    # X with an empty logical range
    "05 0d 09 04 a1 01 09 22 a1 02 09 42 09 51 15 00 25 01 75 08 95 02 81 02 05 01 09 30 09 31 "
    "15 05 25 05 75 08 95 02 81 02 c0 c0",
])
def test_no_usable_finger_is_a_descriptor_error(hex_text):
    from devices.hid.descriptor import parse_hex

    with pytest.raises(DescriptorError, match="no finger with X and Y"):
        DigitizerDecoder.from_descriptor(parse_hex(hex_text))


def test_unnamed_finger_collections_split_on_repeated_usage():
    """Finger collections that forgot ``Usage (Finger)`` (as the Rafi and Cypress boards do).

    Report 1: [tip bit0, 7 pad][contact id 8][X 16][Y 16] twice, then Contact Count 8 bits;
    X/Y logical 0..1000.
    """
    from devices.hid.descriptor import parse_hex

    finger = ("a1 02 05 0d 09 42 15 00 25 01 75 01 95 01 81 02 95 07 81 03 09 51 25 7f 75 08 95 01 81 02 "
              "05 01 09 30 09 31 26 e8 03 75 10 95 02 81 02 c0 ")
    rdesc = parse_hex("05 0d 09 04 a1 01 85 01 09 22 " + finger + finger +
                      "05 0d 09 54 25 02 75 08 95 01 81 02 c0")
    d = DigitizerDecoder.from_descriptor(rdesc)
    report = bytes([1, 1, 4, 0xE8, 0x03, 0xF4, 0x01, 1, 9, 0, 0, 0xFA, 0, 2])
    check(d.decode(report, 0.0), [(0.0, 4, "down", 1.0, 0.5), (0.0, 9, "down", 0.0, 0.25)])


# -------------------------------------------------------------------------- stream and bench helpers


@pytest.mark.parametrize(("name", "fingers", "per_frame"), [("smart", 2, 1), ("parallel10", 10, 1),
                                                            ("hybrid", 10, 2), ("smart", 10, 3)])
def test_make_stream_decodes_to_moving_fingers(name, fingers, per_frame):
    rdesc = fixture(name)
    reports = make_stream(rdesc, 121 * per_frame * 2, fingers)
    d = DigitizerDecoder.from_descriptor(rdesc)
    out = [c for i, r in enumerate(reports) for c in d.decode(r, i / 1000)]
    kinds = [c.type for c in out]
    # two strokes of 120 touching frames and a lift frame each
    assert kinds.count("down") == 2 * fingers and kinds.count("up") == 2 * fingers
    assert kinds.count("move") == 2 * 119 * fingers
    assert all(0.0 <= c.x <= 1.0 and 0.0 <= c.y <= 1.0 for c in out) and not d.warnings


def test_bench_reports_runs():
    rdesc = fixture("smart")
    assert bench_reports(rdesc, make_stream(rdesc, 500, 2)) > 0


def test_contact_count_maximum_feature_layout_and_answers():
    """SMART: '05 0d 75 08 95 01 15 00 25 0a 09 54 81 02 09 55 b1 02' inside report 3's
    Touch Screen: Contact Max is an 8-bit feature in feature report 3, range 0..10."""
    d = DigitizerDecoder.from_descriptor(fixture("smart"))
    report_id, length, field = d.plan.contact_max_feature
    assert (report_id, length, field.byte_offset, field.bit_size) == (3, 2, 1, 8)
    assert d.max_contacts == 10
    assert d.apply_contact_max(b"\x03\x02") == 2 and d.max_contacts == 2
    for bad in (b"\x03\x00", b"\x03\x0b", b"\x04\x02", b"\x03", b""):
        assert d.apply_contact_max(bad) is None
    assert d.max_contacts == 2  # a bad answer changes nothing
