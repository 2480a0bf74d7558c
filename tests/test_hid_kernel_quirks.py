"""Three real-device behaviours that the kernel's ``hid-multitouch`` handles, on real descriptors.

* a single-touch finger collection without Contact ID and Contact Count beside the
  multitouch one (SMART 0b8c:0092, input report 6): the kernel's generic single-touch node;
* Contact IDs outside the Contact ID field's logical range, in reports captured from a real
  panel (ActionStar 2101:1011, ``test_mt_actionstar_inrange``): used as sent, never dropped;
* hybrid frames with more contacts than the descriptor's Contact Count Maximum suggests
  (3M 0596:0500: 10 slots, ``25 0a`` for Contact Count and Contact Max, 60-finger frames in
  the kernel's ``test_mt_max_contact``), and an 11-finger N-Trig frame over six reports.

Fixture provenance is in ``devices/hid/fixtures/README.md``.  Reports are packed here by hand
from each descriptor's layout (written out in the helpers' docstrings), not with the
decoder's plan, so a wrong offset in the plan cannot agree with itself.  What the kernel
would report is taken from the selftests' assertions, quoted at each test.
"""

from __future__ import annotations

import pytest
from test_hid_digitizer import smart_report

from devices.hid import FIXTURES, fixture
from devices.hid.digitizer import DigitizerDecoder
from devices.hid.plan import compile_plan
from devices.hid.recorder import decode_recording, read_recordings_path

EPS = 1e-9


def smart_single(tip: int, x: int, y: int, confidence: int = 1, width: int = 40, height: int = 50) -> bytes:
    """SMART 0b8c:0092 input report 6 (10 bytes), its own Touch Screen application:

        05 0d 09 04 a1 01 85 06 09 22 a1 02          Touch Screen, Report ID 6, Finger
        15 00 25 01 75 01 95 02 09 42 09 47 81 02    Tip Switch, Confidence -> byte 1 bits 0, 1
        95 06 81 03                                  6 bits padding         -> byte 1 bits 2-7
        95 01 75 10 65 11 55 0e 26 ff 0f 46 c8 37 09 48 81 02
                                                     Width 0..4095          -> bytes 2-3
        46 68 1f 09 49 81 02                         Height                 -> bytes 4-5
        05 01 46 c8 37 09 30 81 02                   X 0..4095              -> bytes 6-7
        46 68 1f 09 31 81 02                         Y 0..4095              -> bytes 8-9
        45 00 c0 c0                                  no Contact ID, no Contact Count
    """
    return (bytes([0x06, (tip & 1) | (confidence & 1) << 1 | 0xFC]) + width.to_bytes(2, "little")
            + height.to_bytes(2, "little") + x.to_bytes(2, "little") + y.to_bytes(2, "little"))


def threem_0500(fingers, count: int) -> bytes:
    """3M 0596:0500 input report 16 (0x10, 62 bytes), from its descriptor:

        09 04 a1 01 85 10                            Touch Screen, Report ID 16
        ten times: 09 22 a1 02 (the first; the others a1 02 only) ... c0, 6 bytes each,
        finger k at b = 1 + 6k:
          09 42 15 00 25 01 75 01 95 01 81 02        b+0 bit0 Tip Switch
          09 32 81 02                                b+0 bit1 In Range
          09 47 81 02                                b+0 bit2 Confidence
          95 05 81 03                                b+0 bits 3-7 padding
          75 08 09 51 95 01 81 02                    b+1 Contact ID, 8 bits, logical 0..1 (!)
          05 01 26 ff 7f 75 10 ... 09 30 ... 81 02   b+2..3 X 0..32767
          09 31 46 e8 03 81 02                       b+4..5 Y 0..32767
        05 0d 09 54 95 01 75 08 15 00 25 0a 81 02    byte 61 Contact Count, logical 0..10 (!)
        85 12 09 55 ... 25 0a b1 02                  Contact Max in feature 18, logical 0..10

    ``fingers``: (contact id, tip, x, y); the Touch of the selftests has In Range and
    Confidence set unless it is released (then tip and In Range are 0, Confidence stays 1).
    """
    buf = bytearray(62)
    buf[0] = 0x10
    for k, (cid, tip, x, y) in enumerate(fingers):
        b = 1 + 6 * k
        buf[b] = (1 if tip else 0) | (2 if tip else 0) | 4
        buf[b + 1] = cid
        buf[b + 2 : b + 4] = x.to_bytes(2, "little")
        buf[b + 4 : b + 6] = y.to_bytes(2, "little")
    buf[61] = count
    return bytes(buf)


def hybrid_reports(encode, fingers, slots: int) -> list[bytes]:
    """What the selftests' ``Digitizer.event`` sends: ``slots`` fingers per report, the frame's
    Contact Count in the first report and 0 in the others."""
    return [encode(fingers[i : i + slots], len(fingers) if i == 0 else 0)
            for i in range(0, len(fingers), slots)]


def check(contacts, expected):
    """``expected``: (t, id, type, x, y) with x, y normalized, compared within EPS."""
    assert [(c.t, c.id, c.type) for c in contacts] == [e[:3] for e in expected]
    for c, (*_, x, y) in zip(contacts, expected, strict=True):
        assert abs(c.x - x) < EPS and abs(c.y - y) < EPS, (c, x, y)


# ----------------------------------------------------------------- 1. the single-touch collection


@pytest.fixture
def smart() -> DigitizerDecoder:
    return DigitizerDecoder.from_descriptor(fixture("smart"))


def test_smart_report_6_is_the_single_touch_collection(smart):
    """Report 6 has Tip, Confidence and X/Y but no Contact ID: not an MT collection for the
    kernel (``mt_allocate_report_data``), a single-touch pointer of hid-input's instead."""
    plan = smart.plan
    assert smart.report_ids == frozenset({3}) and smart.single_touch_ids == frozenset({6})
    single = plan.reports[6]
    assert single.single_touch and single.length == 10 and len(single.slots) == 1
    slot = single.slots[0]
    assert (slot.tip.byte_offset, slot.tip.bit_shift) == (1, 0) and slot.confidence is None
    assert slot.contact_id is None and single.contact_count is None
    assert (slot.x.byte_offset, slot.x.bit_size, slot.x.logical_max) == (6, 16, 4095)
    assert (slot.y.byte_offset, slot.y.bit_size) == (8, 16)
    # the multitouch Contact ID is 8 bits (26 ff 00 75 08 09 51): ids 0..255, so 256 is free
    assert plan.single_touch_id == 256
    # the surface, Input Mode and Contact Count Maximum still come from the multitouch report
    assert smart.surface_mm == (1428.0, 804.0) and smart.max_contacts == 10
    assert smart.input_mode == (4, bytes([0x04, 0x02, 0x00]))


def test_smart_single_touch_down_move_up(smart):
    """BTN_TOUCH follows Tip Switch; ABS_X/ABS_Y are the finger's X/Y; the release report's
    zeroed X/Y are not a position (up at the last one)."""
    check(smart.decode(smart_single(1, 1000, 2000), 0.0), [(0.0, 256, "down", 1000 / 4095, 2000 / 4095)])
    check(smart.decode(smart_single(1, 1010, 2020), 0.01), [(0.01, 256, "move", 1010 / 4095, 2020 / 4095)])
    # Confidence 0 is no touch state for hid-input's generic mapping: still touching
    check(smart.decode(smart_single(1, 1020, 2040, confidence=0), 0.02),
          [(0.02, 256, "move", 1020 / 4095, 2040 / 4095)])
    check(smart.decode(smart_single(0, 0, 0), 0.03), [(0.03, 256, "up", 1020 / 4095, 2040 / 4095)])
    assert smart.decode(smart_single(0, 0, 0), 0.04) == []
    assert smart.finish(0.05) == [] and not smart.warnings


def test_smart_single_touch_is_a_stream_of_its_own(smart):
    """The two collections are separate kernel input nodes: a report of one neither ends nor
    extends the fingers of the other, nor a pending hybrid frame."""
    check(smart.decode(smart_report([(5, 1, 100, 200)]), 0.0), [(0.0, 5, "down", 100 / 4095, 200 / 4095)])
    check(smart.decode(smart_single(1, 3000, 1500), 0.01), [(0.01, 256, "down", 3000 / 4095, 1500 / 4095)])
    check(smart.decode(smart_report([(5, 1, 110, 210)]), 0.02), [(0.02, 5, "move", 110 / 4095, 210 / 4095)])
    # a hybrid frame of six in two reports, with a single-touch report in between
    six = [(10 + k, 1, 300 * k, 400 * k) for k in range(6)]
    assert smart.decode(smart_report(six[:4], count=6), 0.03) == []
    check(smart.decode(smart_single(1, 3010, 1510), 0.031), [(0.031, 256, "move", 3010 / 4095, 1510 / 4095)])
    out = smart.decode(smart_report(six[4:], count=0), 0.032)
    assert [(c.id, c.type) for c in out] == [(5, "up")] + [(10 + k, "down") for k in range(6)]
    # lifting the single touch ends only it; finish ends both streams
    assert [(c.id, c.type) for c in smart.decode(smart_single(0, 0, 0), 0.04)] == [(256, "up")]
    smart.decode(smart_single(1, 7, 8), 0.05)
    assert sorted(c.id for c in smart.finish(0.06)) == [10, 11, 12, 13, 14, 15, 256]
    assert not smart.warnings


def test_smart_single_touch_clamps_like_hid_input(smart):
    """hid-input clamps an out-of-range value of a variable field without Null State."""
    check(smart.decode(smart_single(1, 5000, 65535), 0.0), [(0.0, 256, "down", 1.0, 1.0)])
    assert smart.warnings["X above logical maximum"] == 1 and smart.warnings["Y above logical maximum"] == 1


def test_single_touch_id_is_past_every_contact_id_bit_width():
    """N-Trig's Contact ID is 16 bits (75 10 09 51 27 ff ff 00 00): a single-touch report beside
    it would be 65536; a device without id-less reports has none."""
    from devices.hid.plan import _single_touch_id

    assert _single_touch_id(compile_plan(fixture("ntrig")).reports.values()) == 1 << 16
    assert compile_plan(fixture("ntrig")).single_touch_id is None


# ----------------------------------------------------------------- 2. ids outside the logical range


def test_actionstar_captured_reports_keep_out_of_range_ids():
    """The panel declares Contact ID 0..1 (the 25 01 of the flags is still in force) and sends
    ids 1 and 2.  The selftest asserts that after the third report slot 0 is released
    (t0's Tip Switch went 0 while In Range stayed 1); the kernel keys slots on the raw id."""
    path = FIXTURES / "actionstar_2101_1011_inrange.hid"
    recording = read_recordings_path(path)[0]
    assert recording.rdesc == fixture("actionstar_2101_1011")
    assert (recording.vendor, recording.product) == (0x2101, 0x1011)
    plan = compile_plan(recording.rdesc).reports[1]
    assert (plan.slots[0].contact_id.logical_min, plan.slots[0].contact_id.logical_max) == (0, 1)
    d = DigitizerDecoder.from_descriptor(recording.rdesc)
    out = [d.decode(e.data, e.t) for e in recording.events]
    sx, sy = 1 / 19967, 1 / 11263  # 26 ff 4d, 26 ff 2b
    check(out[0], [(0.0, 1, "down", 6999 * sx, 2441 * sy), (0.0, 2, "down", 15227 * sx, 2026 * sy)])
    check(out[1], [(0.01, 1, "move", 6996 * sx, 2450 * sy), (0.01, 2, "move", 15227 * sx, 2028 * sy)])
    check(out[2], [(0.02, 1, "up", 6996 * sx, 2450 * sy), (0.02, 2, "move", 15233 * sx, 2040 * sy)])
    check(out[3], [(0.03, 2, "move", 15233 * sx, 2040 * sy)])
    assert not d.warnings
    # the same through the hid-recorder decoding path (touchframe devices decode)
    decoded = decode_recording(recording, (1920, 1080))
    assert [(c.id, c.type) for c in decoded.contacts] == [
        (1, "down"), (2, "down"), (1, "move"), (2, "move"), (1, "up"), (2, "move"), (2, "move"), (2, "up")]


# ----------------------------------------------------------------- 3. more contacts than declared


def test_3m_0500_sixty_fingers_in_six_reports():
    """``test_mt_max_contact`` on 3M 0596:0500 (``max_contacts=60``, the kernel's MT_CLS_3M):
    Touch(i, (i + 3) * 20, (i + 3) * 20 + 5) for i in 0..59, Contact Count 60 in the first of
    six 10-slot reports; every slot i then has tracking id i at that x/y, and after the
    release frame none.  The descriptor says 10 (Contact Count 25 0a, Contact Max 25 0a) and
    the Contact IDs 0..1."""
    d = DigitizerDecoder.from_descriptor(fixture("3m_0596_0500"))
    assert d.report_ids == frozenset({16}) and d.max_contacts == 10
    assert len(d.plan.reports[16].slots) == 10
    touches = [(i, 1, (i + 3) * 20, (i + 3) * 20 + 5) for i in range(60)]
    reports = hybrid_reports(threem_0500, touches, 10)
    assert len(reports) == 6 and reports[0][61] == 60 and all(r[61] == 0 for r in reports[1:])
    for r in reports[:5]:
        assert d.decode(r, 1.0) == []
    s = 1 / 32767
    check(d.decode(reports[5], 1.0), [(1.0, i, "down", x * s, y * s) for i, _, x, y in touches])
    released = [(i, 0, x, y) for i, _, x, y in touches]
    for r in hybrid_reports(threem_0500, released, 10)[:5]:
        assert d.decode(r, 1.1) == []
    out = d.decode(hybrid_reports(threem_0500, released, 10)[5], 1.1)
    check(out, [(1.1, i, "up", x * s, y * s) for i, _, x, y in touches])
    assert d.finish(1.2) == [] and not d.warnings


def ntrig_report(fingers, count: int) -> bytes:
    """N-Trig 1b96:0c03 input report 3 (46 bytes): finger k at b = 3 + 19k: b+0 bit0 Tip,
    bit2 Confidence; b+1..2 Contact ID (16 bits); b+3..4 X (0..9600), b+7..8 Y (0..7200);
    byte 41 Contact Count (layout in full in ``test_hid_digitizer.ntrig_report``)."""
    buf = bytearray(46)
    buf[0] = 0x03
    for k, (cid, tip, x, y) in enumerate(fingers):
        b = 3 + 19 * k
        buf[b] = (1 if tip else 0) | 0x04
        buf[b + 1 : b + 3] = cid.to_bytes(2, "little")
        buf[b + 3 : b + 5] = x.to_bytes(2, "little")
        buf[b + 7 : b + 9] = y.to_bytes(2, "little")
    buf[41] = count
    return bytes(buf)


def test_ntrig_eleven_fingers_over_six_reports():
    """Contact Count Maximum 11 (25 0b) with 2 slots a report: ``test_mt_max_contact`` sends 11
    fingers as 2+2+2+2+2+1, Contact Count 11 first; the last report's second slot is padding."""
    d = DigitizerDecoder.from_descriptor(fixture("ntrig"))
    assert d.max_contacts == 11
    touches = [(i, 1, (i + 3) * 20, (i + 3) * 20 + 5) for i in range(11)]
    reports = hybrid_reports(ntrig_report, touches, 2)
    assert len(reports) == 6
    for r in reports[:5]:
        assert d.decode(r, 0.5) == []
    check(d.decode(reports[5], 0.5), [(0.5, i, "down", x / 9600, y / 7200) for i, _, x, y in touches])
    assert not d.warnings


def test_garbage_contact_count_is_capped_at_250():
    """The buffer of a hybrid frame stays bounded: a count past MT_MAX_MAXCONTACT waits for 250."""
    d = DigitizerDecoder.from_descriptor(fixture("3m_0596_0500"))
    assert d.decode(threem_0500([(1, 1, 10, 10)], 255), 0.0) == []
    assert d.warnings["contact count above 250"] == 1
    for _ in range(23):
        assert d.decode(threem_0500([], 0), 0.0) == []
    out = d.decode(threem_0500([], 0), 0.0)  # 10 slots + 24 followers of 10 = 250
    assert [(c.id, c.type) for c in out] == [(1, "down")]
