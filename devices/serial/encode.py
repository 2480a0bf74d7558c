"""Device-side byte builders: what a W8001 or Elo controller would send, for tests and the bench.

Each builder is the inverse of the matching parser in ``w8001`` / ``elo`` (same bit
layout, same sources), so a test can say "finger 1 at (1000, 2000)" instead of hand-packing
7-bit fields; the exact-byte tests in ``tests/test_serial_framers.py`` pin both directions
against hand-written hex.
"""

from __future__ import annotations

import math

from . import elo, w8001


def _7(value: int) -> tuple[int, int]:
    """A 14-bit value as two 7-bit data bytes, high part first (``x = d1 << 7 | d2``)."""
    return (value >> 7) & 0x7F, value & 0x7F


def w8001_2fg(tip1: bool, x1: int, y1: int, tip2: bool = False, x2: int = 0, y2: int = 0,
              capacity1: int = 0, capacity2: int = 0) -> bytes:
    head = w8001.HEADER_BIT | w8001.TOUCH_BIT | (1 if tip1 else 0) | (2 if tip2 else 0)
    return bytes([head, *_7(x1), *_7(y1), *_7(capacity1), *_7(x2), *_7(y2), *_7(capacity2)])


def w8001_1fg(tip: bool, x: int, y: int, capacity: int | None = None) -> bytes:
    """A 5-byte (``TOUCH93``) packet, or 7 bytes (``TOUCH9A``) when ``capacity`` is given."""
    head = w8001.HEADER_BIT | w8001.TOUCH_BIT | (1 if tip else 0)
    tail = _7(capacity) if capacity is not None else ()
    return bytes([head, *_7(x), *_7(y), *tail])


def _pen_body(x: int, y: int, pressure: int) -> list[int]:
    """Bytes 1..6 of a pen packet / pen query reply (``parse_pen_data`` inverted)."""
    d6 = ((x & 0x3) << 5) | ((y & 0x3) << 3) | ((pressure >> 7) & 0x7)
    return [(x >> 9) & 0x7F, (x >> 2) & 0x7F, (y >> 9) & 0x7F, (y >> 2) & 0x7F, pressure & 0x7F, d6]


def w8001_pen(x: int, y: int, pressure: int = 0, *, proximity: bool = True, tip: bool = False,
              tilt_x: int = 0, tilt_y: int = 0) -> bytes:
    head = w8001.HEADER_BIT | (0x20 if proximity else 0) | (0x01 if tip else 0)
    return bytes([head, *_pen_body(x, y, pressure), tilt_x & 0x7F, tilt_y & 0x7F])


def w8001_pen_query(x_max: int, y_max: int, pressure_max: int = 255, version: int = 0) -> bytes:
    """Reply to ``'*'`` (header 0xC0: data id 0)."""
    return bytes([w8001.HEADER_BIT | w8001.CONTROL_BIT, *_pen_body(x_max, y_max, pressure_max),
                  0, 0, *_7(version)])


def w8001_touch_query(sensor_id: int, x_max: int, y_max: int, panel_res: int = 0x0C,
                      data_id: int = 0x03, version: int = 0) -> bytes:
    """Reply to ``'%'`` (``parse_touchquery`` inverted; data id 0x03 = two-finger, 0x01 = one)."""
    d2 = ((x_max & 0x3) << 5) | ((y_max & 0x3) << 3) | (sensor_id & 0x7)
    return bytes([w8001.HEADER_BIT | w8001.CONTROL_BIT | data_id, panel_res & 0x7F, d2,
                  (x_max >> 9) & 0x7F, (x_max >> 2) & 0x7F, (y_max >> 9) & 0x7F, (y_max >> 2) & 0x7F,
                  0, 0, *_7(version)])


def elo_frame(body: bytes) -> bytes:
    """``'U'`` + 8 body bytes + checksum (what the controller sends; commands look the same)."""
    return elo.command(body)


def elo_touch(status: int, x: int, y: int, z: int = 0) -> bytes:
    return elo_frame(bytes([elo.TOUCH, status, x & 0xFF, x >> 8, y & 0xFF, y >> 8, z & 0xFF, z >> 8]))


def elo_ident(touch_type: int = 2, features: int = 0x00, firmware: tuple[int, int] = (2, 1),
              controller: int = 0x20) -> bytes:
    """``'I'`` reply: ``touch_type`` indexes Accu/Dura/Intelli/Carroll."""
    major, minor = firmware
    return elo_frame(bytes([elo.ID_REPLY, ord("0") + touch_type, 0, features, minor, major, 0, controller]))


def elo_ack(code: str = "0") -> bytes:
    return elo_frame(bytes([elo.ACK, ord(code)]))


def w8001_two_finger_stream(n: int, x_max: int = 4095, y_max: int = 4095) -> bytes:
    """``n`` two-finger packets: a pinch-and-turn with lifts every 100 packets (bench, tests)."""
    out = bytearray()
    for i in range(n):
        phase = i % 100
        a = 2 * math.pi * i / 400
        r = 0.1 + 0.25 * phase / 100
        fx = [0.5 + r * math.cos(a), 0.5 - r * math.cos(a)]
        fy = [0.5 + r * math.sin(a), 0.5 - r * math.sin(a)]
        out += w8001_2fg(phase < 98, int(fx[0] * x_max), int(fy[0] * y_max),
                         phase < 95, int(fx[1] * x_max), int(fy[1] * y_max), 40, 38)
    return bytes(out)
