"""Fuzzing the descriptor parser, the plan compiler and the report decoder (hypothesis).

Whatever the bytes, only ``DescriptorError`` (descriptors) or ``ReportError`` (reports) may
come out, and nothing may hang: examples are bounded (a few hundred each) and every input is
small, so the whole file runs in a few seconds.  Besides raw bytes, descriptors are built
from plausible items and from real descriptors with a few bytes changed, which reach far
deeper into the parser than noise does.
"""

from __future__ import annotations

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from devices.hid import fixture
from devices.hid.descriptor import DescriptorError, ReportDescriptor
from devices.hid.digitizer import DigitizerDecoder, ReportError
from touchframe.events import CONTACT_TYPES

FUZZ = settings(max_examples=200, deadline=None, suppress_health_check=[HealthCheck.too_slow])
REAL = ("smart", "parallel10", "hybrid", "ntrig", "3m_0596_0500", "actionstar_2101_1011")
REAL_BYTES = {name: fixture(name) for name in REAL}

# prefixes of real items (size bits cleared) weighted toward what digitizers use
PREFIXES = [0x80, 0x90, 0xB0, 0xA0, 0xC0, 0x04, 0x14, 0x24, 0x34, 0x44, 0x54, 0x64, 0x74, 0x84,
            0x94, 0xA4, 0xB4, 0x08, 0x18, 0x28, 0xA8, 0xFC, 0xF0]
USAGE_DATA = [b"\x0d", b"\x01", b"\x04", b"\x05", b"\x22", b"\x42", b"\x47", b"\x51", b"\x30",
              b"\x31", b"\x54", b"\x55", b"\x52", b"\x0e", b"\x01", b"\x02", b"\x03", b"\x08", b"\x10"]


@st.composite
def items(draw) -> bytes:
    prefix = draw(st.sampled_from(PREFIXES))
    size_code = draw(st.sampled_from([0, 1, 1, 1, 2, 3]))
    size = (0, 1, 2, 4)[size_code]
    data = draw(st.one_of(st.sampled_from(USAGE_DATA), st.binary(min_size=size, max_size=size)))
    data = (data + bytes(4))[:size]
    return bytes([prefix | size_code]) + data


descriptors = st.lists(items(), max_size=80).map(b"".join)


@st.composite
def mutated(draw) -> bytes:
    data = bytearray(REAL_BYTES[draw(st.sampled_from(REAL))])
    for _ in range(draw(st.integers(1, 4))):
        op = draw(st.sampled_from(["set", "delete", "insert", "truncate"]))
        at = draw(st.integers(0, len(data)))
        if op == "set" and at < len(data):
            data[at] = draw(st.integers(0, 255))
        elif op == "delete":
            del data[at : at + draw(st.integers(1, 8))]
        elif op == "insert":
            data[at:at] = draw(st.binary(min_size=1, max_size=6))
        else:
            del data[at:]
    return bytes(data)


def check_parse(data: bytes) -> None:
    try:
        d = ReportDescriptor.from_bytes(data)
    except DescriptorError as exc:
        assert "\n" not in str(exc) and str(exc).startswith("report descriptor byte ")
        return
    for r in d.reports.values():
        assert 0 <= r.length <= 65536 + 1
        assert all(f.bit_offset >= 0 and f.bit_offset + f.bits <= r.bits for f in r.fields)


def decoder_or_none(data: bytes) -> DigitizerDecoder | None:
    try:
        return DigitizerDecoder.from_descriptor(data)
    except DescriptorError as exc:
        assert "\n" not in str(exc)
        return None


def feed(decoder: DigitizerDecoder, reports: list[bytes]) -> None:
    """Decode; check that only ReportError escapes and the contact stream stays coherent."""
    down: set[int] = set()
    last_t = -1.0
    for i, report in enumerate(reports):
        try:
            contacts = decoder.decode(report, i * 0.01)
        except ReportError as exc:
            assert "\n" not in str(exc)
            continue
        for c in contacts:
            assert c.type in CONTACT_TYPES and c.t >= last_t
            assert 0.0 <= c.x <= 1.0 and 0.0 <= c.y <= 1.0
            if c.type == "down":
                assert c.id not in down
                down.add(c.id)
            else:
                assert c.id in down
                if c.type == "up":
                    down.discard(c.id)
            last_t = c.t
    assert {c.id for c in decoder.finish(len(reports) * 0.01)} == down


@FUZZ
@given(st.binary(max_size=600))
def test_random_bytes_parse_or_descriptor_error(data):
    check_parse(data)
    decoder_or_none(data)


@FUZZ
@given(descriptors)
def test_item_soup_parse_or_descriptor_error(data):
    check_parse(data)
    decoder_or_none(data)


@FUZZ
@given(mutated(), st.data())
def test_mutated_real_descriptors(data, draw):
    check_parse(data)
    decoder = decoder_or_none(data)
    if decoder is None:
        return
    ids = sorted(decoder.plan.declared)
    length = decoder.plan.max_length
    reports = draw.draw(st.lists(st.one_of(
        st.binary(max_size=length + 2),
        st.tuples(st.sampled_from(ids), st.binary(min_size=length - 1, max_size=length - 1))
        .map(lambda t: bytes([t[0]]) + t[1])), max_size=12))
    feed(decoder, reports)


def report_strategy(name: str):
    decoder = DigitizerDecoder.from_descriptor(REAL_BYTES[name])
    rid = min(decoder.report_ids)
    length = decoder.plan.reports[rid].length
    body = st.binary(min_size=length - 1, max_size=length - 1)
    finger = body.map(lambda b: bytes([rid]) + b)
    # mostly well-formed finger reports with random content, some garbage and wrong ids
    return st.lists(st.one_of(finger, finger, finger, st.binary(max_size=length + 20),
                              st.integers(0, 255).map(lambda i: bytes([i]) + bytes(length - 1))),
                    max_size=30)


@pytest.mark.parametrize("name", REAL)
def test_decoder_on_random_reports(name):
    @settings(max_examples=200, deadline=None)
    @given(report_strategy(name))
    def run(reports):
        feed(DigitizerDecoder.from_descriptor(REAL_BYTES[name]), reports)

    run()


@FUZZ
@given(st.lists(st.tuples(st.sampled_from([3, 6]), st.binary(min_size=49, max_size=49)), max_size=40))
def test_smart_multitouch_and_single_touch_reports_interleaved(frames):
    """Random bodies for the SMART board's multitouch report 3 and single-touch report 6 (10
    bytes), interleaved: the two streams never share an id and every finger still ends once."""
    decoder = DigitizerDecoder.from_descriptor(REAL_BYTES["smart"])
    single = decoder.plan.single_touch_id
    reports = [bytes([rid]) + body[: decoder.plan.reports[rid].length - 1] for rid, body in frames]
    for report in reports:
        for c in decoder.decode(report, 0.0):
            assert (c.id == single) == (report[0] == 6)
    feed(DigitizerDecoder.from_descriptor(REAL_BYTES["smart"]), reports)


# ------------------------------------------------------------------ random finger layouts

FINGER_USAGES = {"tip": "05 0d 09 42", "confidence": "05 0d 09 47", "in_range": "05 0d 09 32",
                 "contact_id": "05 0d 09 51", "x": "05 01 09 30", "y": "05 01 09 31",
                 "width": "05 0d 09 48", "vendor": "06 00 ff 09 01"}


def _i32(value: int) -> str:
    return " ".join(f"{b:02x}" for b in (value & 0xFFFFFFFF).to_bytes(4, "little"))


@st.composite
def finger_field(draw, role: str) -> str:
    flag = role in ("tip", "confidence", "in_range")
    size = 1 if flag and draw(st.booleans()) else draw(st.integers(1, 32))
    lo = draw(st.integers(-(2**31), 2**31 - 2)) if draw(st.booleans()) else 0
    hi = draw(st.integers(lo + 1, 2**31 - 1 if lo < 0 else 2**32 - 1))
    return (f"{FINGER_USAGES[role]} 75 {size:02x} 95 01 17 {_i32(lo)} 27 {_i32(hi)} 81 02"
            + (f" 75 {draw(st.integers(1, 9)):02x} 81 03" if draw(st.booleans()) else ""))


@st.composite
def synthetic_digitizer(draw) -> bytes:
    """A Touch Screen with 1..5 fingers of random field order, sizes, signs and padding."""
    rid = draw(st.one_of(st.none(), st.integers(1, 255)))
    parts = ["05 0d 09 04 a1 01"] + ([f"85 {rid:02x}"] if rid else [])
    for _ in range(draw(st.integers(1, 5))):
        extra = st.sampled_from(["tip", "confidence", "in_range", "contact_id", "width", "vendor"])
        roles = ["x", "y", *draw(st.lists(extra, unique=True))]
        roles = draw(st.permutations(roles))
        parts += ["05 0d 09 22 a1 02", *(draw(finger_field(r)) for r in roles), "c0"]
    if draw(st.booleans()):
        parts.append(f"05 0d 09 54 75 {draw(st.integers(1, 16)):02x} 95 01 15 00 25 7f 81 02")
    parts.append("c0")
    from devices.hid.descriptor import parse_hex

    return parse_hex(" ".join(parts))


@FUZZ
@given(synthetic_digitizer(), st.data())
def test_generated_extract_matches_reference_reads(rdesc, data):
    """The generated straight-line code against ``FieldPlan.read`` (plain int arithmetic)."""
    from devices.hid.plan import compile_plan

    plan = compile_plan(rdesc)
    for rp in plan.reports.values():
        body = data.draw(st.binary(min_size=rp.length - plan.numbered, max_size=rp.length - plan.numbered))
        report = (bytes([rp.report_id]) if plan.numbered else b"") + body
        warned: list[str] = []
        got = rp.extract(report, len(rp.slots), warned.append)
        assert len(got) == len(rp.slots)
        for slot, (touching, cid, x, y) in zip(rp.slots, got, strict=True):
            pair = (slot.tip, slot.confidence) if slot.tip else (slot.in_range, slot.confidence)
            flags = [p for p in pair if p is not None]
            assert touching == all(p.read(report) != 0 for p in flags)
            assert cid == (slot.contact_id.read(report) if slot.contact_id else slot.index)
            assert x == pytest.approx(slot.x.normalize(slot.x.read(report)), abs=1e-12)
            assert y == pytest.approx(slot.y.normalize(slot.y.read(report)), abs=1e-12)
            assert 0.0 <= x <= 1.0 and 0.0 <= y <= 1.0
        if rp.contact_count is not None:
            assert rp.read_count(report) == rp.contact_count.read(report)
        feed(DigitizerDecoder(plan), [report, report, report[:-1]])
