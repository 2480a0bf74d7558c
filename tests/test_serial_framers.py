"""Serial framers and decoders on exact bytes; the open handshakes on a scripted in-memory link.

Byte fixtures are hand-packed from the bit layouts in ``wacom_w8001.c`` (``parse_multi_touch``,
``parse_pen_data``, ``parse_touchquery``) and ``elo.c`` (``elo_process_data_10``); each is
annotated field by field so a reader can check the packing without running anything.
The pen ranges 26312 x 16520 are the ISDv4 defaults of a real tablet PC (FreeBSD's
isdv4 userland driver, ``DEFAULT_X_MAX`` / ``DEFAULT_Y_MAX``).
"""

from __future__ import annotations

import time

import pytest

from devices.serial import elo, w8001
from devices.serial import encode as synth
from devices.serial.elo import EloDecoder, EloDriver, EloFramer, EloPacket, EloTouch
from devices.serial.w8001 import (
    Control,
    Pen,
    Touch1FG,
    Touch2FG,
    W8001Decoder,
    W8001Driver,
    W8001Framer,
    parse_pen_query,
    parse_touch_query,
)
from touchframe.events import DOWN, MOVE, UP, Contact

# W8001 2FG touch packet, 13 bytes
TWO_FINGERS = bytes.fromhex(
    "93"      # header: 0x80 lead | 0x10 touch | 0x02 finger 2 down | 0x01 finger 1 down
    "07 68"   # finger 1 x = 0x07 << 7 | 0x68 = 1000
    "0f 50"   # finger 1 y = 0x0f << 7 | 0x50 = 2000
    "00 28"   # finger 1 capacity = 40
    "17 38"   # finger 2 x = 0x17 << 7 | 0x38 = 3000
    "03 74"   # finger 2 y = 0x03 << 7 | 0x74 = 500
    "00 26"   # finger 2 capacity = 38
)
# touch query reply ('%'), 11 bytes: a two-finger sensor with 4095 x 4095 ranges
TOUCH_QUERY = bytes.fromhex(
    "c3"      # header: 0x80 lead | 0x40 control | data id 0x03 (2FG)
    "0c"      # panel resolution
    "7d"      # 0x60: x bits 0-1 = 3 | 0x18: y bits 0-1 = 3 | sensor id 5 (2FG, 13-byte packets)
    "07 7f"   # x max = 0x07 << 9 | 0x7f << 2 | 3 = 4095
    "07 7f"   # y max = 4095
    "00 00"   # capacity resolution, unused
    "0e 21"   # version = 0x0e << 7 | 0x21 = 1825
)
# query reply ('*'), 11 bytes: pen ranges
PEN_QUERY = bytes.fromhex(
    "c0"      # header: 0x80 lead | 0x40 control | data id 0
    "33 32"   # x max = 0x33 << 9 | 0x32 << 2 | (byte 6 & 0x60) >> 5 = 26112 + 200 + 0 = 26312
    "20 22"   # y max = 0x20 << 9 | 0x22 << 2 | (byte 6 & 0x18) >> 3 = 16384 + 136 + 0 = 16520
    "7f"      # pressure max bits 0-6
    "01"      # pressure max bits 7-9 = 1 -> 255; x, y low bits 0
    "00 00"   # tilt x, y max
    "0e 21"   # version 1825
)
# Elo SmartSet touch packet, 10 bytes
ELO_PRESS = bytes.fromhex(
    "55"      # 'U' lead byte
    "54"      # 'T' touch packet
    "01"      # status: 0x01 initial touch
    "d0 07"   # x = 0x07d0 = 2000 (little endian)
    "e8 03"   # y = 0x03e8 = 1000
    "00 00"   # z (pressure), not valid: status lacks 0x80
    "16"      # checksum = (0xaa + 0x55 + 0x54 + 0x01 + 0xd0 + 0x07 + 0xe8 + 0x03) & 0xff
)
ELO_ID_COMMAND = bytes.fromhex("55 69 00 00 00 00 00 00 00 68")  # 'U' 'i' + 7 zeros, checksum


def test_builders_match_the_hand_packed_fixtures():
    assert synth.w8001_2fg(True, 1000, 2000, True, 3000, 500, 40, 38) == TWO_FINGERS
    assert synth.w8001_touch_query(5, 4095, 4095, version=1825) == TOUCH_QUERY
    assert synth.w8001_pen_query(26312, 16520, 255, version=1825) == PEN_QUERY
    assert synth.elo_touch(0x01, 2000, 1000) == ELO_PRESS
    assert elo.command(b"i") == ELO_ID_COMMAND


def test_w8001_two_finger_packet_decodes_every_field():
    framer = W8001Framer()
    assert framer.feed(TWO_FINGERS) == [Touch2FG(True, 1000, 2000, 40, True, 3000, 500, 38)]
    assert (framer.stats.packets, framer.stats.dropped_bytes, framer.stats.bad_packets) == (1, 0, 0)


def test_w8001_query_replies_decode_to_ranges():
    [pen] = W8001Framer().feed(PEN_QUERY)
    [touch] = W8001Framer().feed(TOUCH_QUERY)
    assert pen == Control(PEN_QUERY) and touch == Control(TOUCH_QUERY)
    assert parse_pen_query(pen) == w8001.PenQuery(26312, 16520, 255, 0, 0, 1825)
    assert parse_touch_query(touch) == w8001.TouchQuery(3, 0x0C, 5, 4095, 4095, 0, 1825)


def test_w8001_early_touch_query_with_zero_ranges_means_1024_or_panel_bits():
    zero = synth.w8001_touch_query(0, 0, 0, panel_res=0, data_id=1)
    assert parse_touch_query(Control(zero)).x_max == 1024
    bits = synth.w8001_touch_query(0, 0, 0, panel_res=12, data_id=1)
    assert parse_touch_query(Control(bits))[3:5] == (4096, 4096)


def test_w8001_one_finger_and_pen_packets():
    one = bytes.fromhex("91 07 68 0f 50")            # 5-byte 1FG: tip, x 1000, y 2000
    pen = synth.w8001_pen(26000, 16000, 300, tip=True, tilt_x=5, tilt_y=6)
    assert W8001Framer(touch_len=5).feed(one + pen) == [
        Touch1FG(True, 1000, 2000, 0), Pen(True, True, False, False, 26000, 16000, 300, 5, 6)]
    seven = bytes.fromhex("91 07 68 0f 50 00 2a")    # 7-byte 1FG with capacity 42
    assert W8001Framer(touch_len=7).feed(seven) == [Touch1FG(True, 1000, 2000, 42)]
    with pytest.raises(ValueError, match="5, 7 or 13"):
        W8001Framer(touch_len=9)


def test_w8001_partial_reads_byte_by_byte():
    framer = W8001Framer()
    out = []
    for i in range(len(TWO_FINGERS) * 2):
        out += framer.feed((TWO_FINGERS * 2)[i:i + 1])
        if i == len(TWO_FINGERS) - 2:
            assert out == []  # twelve bytes are not a packet yet
    assert len(out) == 2 and framer.stats.dropped_bytes == 0


def test_w8001_resyncs_after_garbage_and_a_cut_packet():
    garbage = bytes.fromhex("00 7f 12")              # three data bytes with no header: skipped
    cut = TWO_FINGERS[:6]                            # a packet cut short by the next header
    framer = W8001Framer()
    packet = Touch2FG(True, 1000, 2000, 40, True, 3000, 500, 38)
    assert framer.feed(garbage + TWO_FINGERS + cut + TWO_FINGERS) == [packet, packet]
    assert framer.stats.dropped_bytes == 3 + 6
    assert framer.stats.bad_packets == 1


def test_w8001_decoder_tracks_both_fingers():
    decoder = W8001Decoder(4095, 4095)
    packets = [
        Touch2FG(True, 0, 4095, 0, False, 0, 0, 0),      # finger 1 down at the bottom-left
        Touch2FG(True, 4095, 4095, 0, True, 2000, 1000, 0),
        Touch2FG(True, 4095, 4095, 0, False, 7, 7, 0),   # finger 2 lifts: up at its last position
        Touch2FG(False, 0, 0, 0, False, 0, 0, 0),
    ]
    out = [c for i, p in enumerate(packets) for c in decoder.decode(p, i * 0.01)]
    assert [(c.id, c.type) for c in out] == [(0, DOWN), (0, MOVE), (1, DOWN), (0, MOVE), (1, UP), (0, UP)]
    assert out[0][3:5] == (0.0, 1.0)
    assert out[4] == Contact(0.02, 1, UP, 2000 / 4095, 1000 / 4095)
    assert out[5] == Contact(0.03, 0, UP, 1.0, 1.0)
    assert decoder.finish(1.0) == []


def test_w8001_decoder_clamps_out_of_range_and_finish_lifts():
    decoder = W8001Decoder(1024, 1024)
    [c] = decoder.decode(Touch2FG(True, 5000, 512, 0, False, 0, 0, 0), 0.0)
    assert (c.x, c.y) == (1.0, 0.5) and decoder.out_of_range == 1
    assert decoder.decode(Pen(True, True, False, False, 1, 1, 1, 0, 0), 0.1) == []  # pen: no contact
    assert decoder.finish(0.2) == [Contact(0.2, 0, UP, 1.0, 0.5)]


def test_elo_touch_packet_decodes_and_normalizes():
    framer = EloFramer()
    assert framer.feed(ELO_PRESS) == [EloTouch(0x01, 2000, 1000, 0)]
    [c] = EloDecoder().decode(EloTouch(0x01, 2000, 1000, 0), 0.5)
    assert c == Contact(0.5, 0, DOWN, (2000 - 96) / 3904, (1000 - 96) / 3904)


def test_elo_bad_checksum_is_dropped_and_counted():
    bad = ELO_PRESS[:9] + bytes([ELO_PRESS[9] ^ 0xFF])
    framer = EloFramer()
    assert framer.feed(bad + ELO_PRESS) == [EloTouch(0x01, 2000, 1000, 0)]
    assert framer.stats.bad_packets == 1 and framer.stats.dropped_bytes == 10


def test_elo_resyncs_inside_a_truncated_frame():
    """A cut-off frame's 'U' swallows the real lead byte; rescanning from the next 'U' finds it."""
    framer = EloFramer()
    out = framer.feed(b"\x01\x02U\x54\x01" + ELO_PRESS)
    assert out == [EloTouch(0x01, 2000, 1000, 0)]
    assert framer.stats.dropped_bytes == 5 and framer.stats.bad_packets == 1


def test_elo_partial_reads_and_other_packet_types():
    stream = synth.elo_ident() + synth.elo_ack() + ELO_PRESS
    framer = EloFramer()
    out = [p for i in range(len(stream)) for p in framer.feed(stream[i:i + 1])]
    assert [type(p) for p in out] == [EloPacket, EloPacket, EloTouch]
    assert elo.parse_ident(out[0]) == elo.EloIdent("Intelli", 0, (2, 1), 0x20)
    assert out[1].body[:2] == b"A0"


def test_elo_decoder_press_stream_release():
    decoder = EloDecoder(x_range=(0, 4000), y_range=(4000, 0))  # a reversed y range flips the axis
    statuses = [(0x01, 1000, 1000), (0x02, 2000, 1000), (0x02, 9999, 1000), (0x04, 0, 0), (0x04, 0, 0)]
    out = [c for i, (s, x, y) in enumerate(statuses) for c in decoder.decode(EloTouch(s, x, y, 0), i)]
    assert [c.type for c in out] == [DOWN, MOVE, MOVE, UP]
    assert out[0][3:5] == (0.25, 0.75) and out[2].x == 1.0 and decoder.out_of_range == 1
    assert out[3] == Contact(3, 0, UP, 1.0, 0.75)
    assert decoder.decode(EloPacket(ord("A"), b"A0" + bytes(6)), 5) == []
    with pytest.raises(ValueError, match="empty"):
        EloDecoder(x_range=(5, 5))


class ScriptedLink:
    """A controller that answers commands with canned bytes, in memory (``framing.Link``)."""

    def __init__(self, replies: dict[bytes, bytes]) -> None:
        self.replies = replies
        self.written = bytearray()
        self._inbox = bytearray()

    def write(self, data: bytes) -> None:
        self.written += data
        self._inbox += self.replies.get(bytes(data), b"")

    def read(self, timeout: float) -> bytes:
        data, self._inbox = bytes(self._inbox), bytearray()
        if not data:
            time.sleep(min(timeout, 0.002))
        return data


def test_w8001_handshake_mirrors_the_kernel_and_configures_the_driver():
    stale = TWO_FINGERS[:5]  # stream bytes still in flight after the stop command: ignored
    link = ScriptedLink({b"0": stale, b"*": PEN_QUERY, b"%": TOUCH_QUERY})
    driver = W8001Driver()
    assert driver.setup(link, settle_s=0.005, reply_s=0.05) is True
    assert bytes(link.written) == b"0*%1"  # stop, query, touch query, start (w8001_setup)
    assert driver.pen == parse_pen_query(Control(PEN_QUERY))
    assert driver.touch.sensor_id == 5 and driver.max_contacts == 2 and driver.warnings == []
    assert driver.surface.size_mm() == pytest.approx((263.12, 165.2))
    assert driver.description == "Wacom Serial Penabled 2FG Touchscreen"
    assert [c.type for c in driver.feed(TWO_FINGERS, 0.0)] == [DOWN, DOWN]


def test_w8001_handshake_without_replies_uses_documented_defaults():
    link = ScriptedLink({})
    driver = W8001Driver({"xmax": 2047})
    assert driver.setup(link, settle_s=0.0, reply_s=0.01) is False
    assert (driver.decoder.x_max, driver.decoder.y_max, driver.framer.touch_len) == (2047, 1024, 13)
    assert driver.surface is None and "no touch query reply" in driver.warnings[0]


def test_w8001_handshake_one_finger_touch_only_sensor():
    touch = synth.w8001_touch_query(1, 2048, 1536, panel_res=11, data_id=1)  # sensor 1: 7-byte 1FG
    driver = W8001Driver()
    driver.setup(ScriptedLink({b"%": touch}), settle_s=0.0, reply_s=0.02)
    assert driver.framer.touch_len == 7 and driver.max_contacts == 1 and driver.pen is None
    assert driver.surface.size_mm() == pytest.approx((204.8, 153.6))  # 10 touch points per mm
    assert driver.description == "Wacom Serial 1FG Touchscreen"


def test_elo_handshake_sends_the_id_query_and_reads_the_reply():
    link = ScriptedLink({ELO_ID_COMMAND: synth.elo_ident(1, 0x80, (3, 5)) + synth.elo_ack()})
    driver = EloDriver()
    assert driver.setup(link, reply_s=0.05) is True
    assert bytes(link.written) == ELO_ID_COMMAND
    assert driver.ident.pressure and driver.warnings == []
    assert driver.description == "Elo DuraTouch, firmware 03.05"
    silent = EloDriver()
    assert silent.setup(ScriptedLink({}), reply_s=0.01) is False
    assert "no reply" in silent.warnings[0]
    nak = EloDriver()
    nak.setup(ScriptedLink({ELO_ID_COMMAND: synth.elo_ident() + synth.elo_ack("1")}), reply_s=0.02)
    assert "error '1'" in nak.warnings[0]


def test_elo_command_frames():
    assert elo.command(b"") == bytes.fromhex("55 00 00 00 00 00 00 00 00 ff")  # 0xaa + 0x55 = 0xff
    with pytest.raises(ValueError):
        elo.command(bytes(9))
