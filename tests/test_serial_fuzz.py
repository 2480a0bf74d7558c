"""Fuzzing the serial framers and decoders (hypothesis, bounded so the suite stays fast).

Properties:
* arbitrary bytes in arbitrary read sizes never raise, and every byte fed is accounted
  for: in a returned packet, in ``dropped_bytes``, or still buffered (so nothing loops or
  leaks);
* valid packets with garbage between them, split into arbitrary reads, all come out, in
  order, as long as the garbage itself holds no false packet (W8001 has no checksum, so a
  header byte followed by a packet's worth of data bytes *is* a packet; for Elo the
  garbage holds no ``'U'``);
* decoders given any packet sequence emit, per contact id, ``down (move)* up`` with
  coordinates in [0, 1], and ``finish`` closes whatever is open.
"""

from __future__ import annotations

from hypothesis import assume, given, settings
from hypothesis import strategies as st

from devices.serial import encode as synth
from devices.serial.elo import EloDecoder, EloFramer, EloPacket, EloTouch
from devices.serial.w8001 import (
    CONTROL_BIT,
    LEN_CONTROL,
    LEN_PEN,
    TOUCH_BIT,
    Control,
    Pen,
    Touch1FG,
    Touch2FG,
    W8001Decoder,
    W8001Framer,
)
from touchframe.events import DOWN, MOVE, UP

FUZZ = settings(max_examples=300, deadline=None)

chunk_sizes = st.lists(st.integers(1, 32), min_size=1, max_size=8)


def feed_in_chunks(feed, data: bytes, sizes: list[int]) -> list:
    out, pos, i = [], 0, 0
    while pos < len(data):
        step = sizes[i % len(sizes)]
        out += feed(data[pos:pos + step])
        pos, i = pos + step, i + 1
    return out


def w8001_length(packet, touch_len: int) -> int:
    return {Touch2FG: 13, Touch1FG: touch_len, Pen: LEN_PEN, Control: LEN_CONTROL}[type(packet)]


@FUZZ
@given(data=st.binary(max_size=400), sizes=chunk_sizes, touch_len=st.sampled_from([5, 7, 13]))
def test_w8001_framer_survives_any_bytes_and_accounts_for_them(data, sizes, touch_len):
    framer = W8001Framer(touch_len)
    out = feed_in_chunks(framer.feed, data, sizes)
    framed = sum(w8001_length(p, touch_len) for p in out)
    assert framed + framer.stats.dropped_bytes + len(framer._buf) == len(data)
    assert framer.stats.packets == len(out)
    assert len(framer._buf) < 13


seven = st.integers(0, 16383)
w8001_packets = st.one_of(
    st.builds(synth.w8001_2fg, st.booleans(), seven, seven, st.booleans(), seven, seven, seven, seven),
    st.builds(synth.w8001_pen, st.integers(0, 65535), st.integers(0, 65535), st.integers(0, 1023),
              proximity=st.booleans(), tip=st.booleans()),
    st.builds(synth.w8001_pen_query, st.integers(0, 65535), st.integers(0, 65535)),
    st.builds(synth.w8001_touch_query, st.integers(0, 7), st.integers(0, 65535), st.integers(0, 65535)),
)


def holds_false_w8001_packet(garbage: bytes, touch_len: int) -> bool:
    """A header byte followed by a whole packet's worth of data bytes, inside ``garbage``."""
    for i, head in enumerate(garbage):
        if head & 0x80:
            length = LEN_CONTROL if head & CONTROL_BIT else touch_len if head & TOUCH_BIT else LEN_PEN
            body = garbage[i + 1:i + length]
            if len(body) == length - 1 and all(b < 0x80 for b in body):
                return True
    return False


@FUZZ
@given(pieces=st.lists(st.tuples(st.binary(max_size=24), w8001_packets), min_size=1, max_size=12),
       tail=st.binary(max_size=24), sizes=chunk_sizes)
def test_w8001_recovers_every_packet_between_garbage(pieces, tail, sizes):
    assume(not any(holds_false_w8001_packet(g, 13) for g, _ in pieces))
    assume(not holds_false_w8001_packet(tail, 13))
    stream = b"".join(g + p for g, p in pieces) + tail
    expected = W8001Framer().feed(b"".join(p for _, p in pieces))
    framer = W8001Framer()
    assert feed_in_chunks(framer.feed, stream, sizes) == expected
    assert len(expected) == len(pieces)


@FUZZ
@given(data=st.binary(max_size=400), sizes=chunk_sizes)
def test_elo_framer_survives_any_bytes_and_accounts_for_them(data, sizes):
    framer = EloFramer()
    out = feed_in_chunks(framer.feed, data, sizes)
    assert 10 * len(out) + framer.stats.dropped_bytes + len(framer._buf) == len(data)
    assert len(framer._buf) < 10


elo_packets = st.one_of(
    st.builds(synth.elo_touch, st.integers(0, 255), st.integers(0, 65535), st.integers(0, 65535),
              st.integers(0, 65535)),
    st.builds(synth.elo_frame, st.binary(min_size=1, max_size=8).filter(lambda b: b[0] != ord("T"))),
)
no_lead = st.binary(max_size=24).map(lambda b: b.replace(b"U", b""))


@FUZZ
@given(pieces=st.lists(st.tuples(no_lead, elo_packets), min_size=1, max_size=12), tail=no_lead,
       sizes=chunk_sizes)
def test_elo_recovers_every_packet_between_garbage(pieces, tail, sizes):
    stream = b"".join(g + p for g, p in pieces) + tail
    framer = EloFramer()
    out = feed_in_chunks(framer.feed, stream, sizes)
    assert out == EloFramer().feed(b"".join(p for _, p in pieces))
    assert len(out) == len(pieces)
    assert framer.stats.bad_packets == 0


def assert_well_formed(contacts, still_down: set[int]) -> None:
    down: set[int] = set()
    for c in contacts:
        assert 0.0 <= c.x <= 1.0 and 0.0 <= c.y <= 1.0
        if c.type == DOWN:
            assert c.id not in down
            down.add(c.id)
        else:
            assert c.type in (MOVE, UP) and c.id in down
            if c.type == UP:
                down.discard(c.id)
    assert down == still_down


@FUZZ
@given(packets=st.lists(st.one_of(
    st.builds(Touch2FG, st.booleans(), seven, seven, seven, st.booleans(), seven, seven, seven),
    st.builds(Touch1FG, st.booleans(), seven, seven, seven),
    st.builds(Pen, *[st.booleans()] * 4, *[st.integers(0, 65535)] * 3, seven, seven)), max_size=40),
    x_max=st.integers(1, 16383), y_max=st.integers(1, 16383))
def test_w8001_decoder_emits_well_formed_contacts(packets, x_max, y_max):
    decoder = W8001Decoder(x_max, y_max)
    out = [c for i, p in enumerate(packets) for c in decoder.decode(p, i)]
    open_ids = {i for i, last in enumerate(decoder._down) if last is not None}
    assert_well_formed(out, open_ids)
    assert_well_formed(out + decoder.finish(len(packets)), set())


@FUZZ
@given(packets=st.lists(st.one_of(
    st.builds(EloTouch, st.integers(0, 255), st.integers(0, 65535), st.integers(0, 65535), st.just(0)),
    st.builds(EloPacket, st.integers(0, 255), st.binary(min_size=8, max_size=8))), max_size=40),
    x_range=st.tuples(st.integers(0, 4095), st.integers(0, 4095)).filter(lambda r: r[0] != r[1]))
def test_elo_decoder_emits_well_formed_contacts(packets, x_range):
    decoder = EloDecoder(x_range=x_range)
    out = [c for i, p in enumerate(packets) for c in decoder.decode(p, i)]
    assert_well_formed(out, {0} if decoder._last is not None else set())
    assert_well_formed(out + decoder.finish(len(packets)), set())
