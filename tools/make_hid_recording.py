#!/usr/bin/env python3
"""Generate ``devices/hid/fixtures/smart_two_fingers.hid``: a SMART board session as raw HID.

    python tools/make_hid_recording.py [--out FILE]

The file is what ``hid-recorder`` would write for the real SMART Technologies board
(USB 0b8c:0092): its ``R:`` line is the board's own report descriptor, read from
``devices/hid/fixtures/smart_0b8c_0092.rdesc.hex`` (published with hid-tools' kernel tests,
class ``SmartTechDigitizer``; ``devices/hid/fixtures/README.md`` says where it comes from),
and every ``E:`` line is a report ID 3 input report packed
*by hand* here from that descriptor's report-3 layout, read item by item below — not with
the project's descriptor parser, so the fixture checks the parser instead of echoing it.

The session: one finger goes down on the left edge and drags 160 mm to the right
(Border -> Translate -> Idle); then a finger holds the left edge while a second goes down
inside and drags 120 mm to the right along the x plane's axis (Border -> PlaneChoose ->
PlaneDrag), lifts (-> Border), and the first lifts (-> Idle).  100 Hz reports with a
deterministic +-0.3 ms timing jitter and a 0.2 mm tremor; no clock, no unseeded randomness,
so regenerating gives the same bytes (``tests/test_hid_recorder.py`` checks that).
"""

from __future__ import annotations

import argparse
import math
import struct
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
RDESC_HEX = ROOT / "devices" / "hid" / "fixtures" / "smart_0b8c_0092.rdesc.hex"
OUT = ROOT / "devices" / "hid" / "fixtures" / "smart_two_fingers.hid"
NAME = "SMART Technologies Inc. SMART Board"
BUS, VENDOR, PRODUCT = 0x3, 0x0B8C, 0x0092  # USB (linux/input.h BUS_USB), SMART, the board

# --- report ID 3, read by hand from the descriptor -------------------------------------------
#   05 0d 09 04 a1 01     Usage Page (Digitizers), Usage (Touch Screen), Collection (Application)
#   85 03                 Report ID (3)            -> byte 0 of every report is 0x03
# then four identical finger collections, 12 bytes each (bits are packed LSB first):
#   05 0d 09 22 a1 02     Usage (Finger), Collection (Logical)
#   15 00 25 01 75 01 95 02 09 42 09 47 81 02
#                         Tip Switch, Confidence: 1 bit each      -> byte +0 bits 0, 1
#   95 02 81 03           2 bits of constant padding              -> byte +0 bits 2, 3
#   75 04 95 01 25 0f 09 30 81 02
#                         Tip Pressure (0x30), 4 bits, 0..15      -> byte +0 bits 4-7
#   26 ff 00 75 08 95 01 09 51 81 02
#                         Contact Identifier, 8 bits, 0..255     -> byte +1
#   75 10 27 a0 8c 00 00 55 0e 65 14 47 a0 8c 00 00 09 3f 81 02
#                         Azimuth, 16 bits, 0..36000 (0.01 deg)  -> bytes +2..3
#   65 11 26 ff 0f 46 c8 37 09 48 81 02
#                         Width, 16 bits, logical 0..4095, physical 0..14280 (unit cm,
#                         exponent -2: 142.80 cm)                 -> bytes +4..5
#   46 68 1f 09 49 81 02  Height, 16 bits, physical 0..8040 (80.40 cm) -> bytes +6..7
#   05 01 46 c8 37 09 30 81 02
#                         X (Generic Desktop), 16 bits, 0..4095 over 1428.0 mm -> bytes +8..9
#   46 68 1f 09 31 81 02  Y, 16 bits, 0..4095 over 804.0 mm     -> bytes +10..11
#   45 00 c0              Physical Maximum (0), End Collection
# (Logical and Physical Minimum 0 are globals set earlier, in the mouse report: 15 00, 35 00.)
# after the four fingers:
#   05 0d 75 08 95 01 15 00 25 0a 09 54 81 02
#                         Contact Count, 8 bits, 0..10            -> byte 49
#   09 55 b1 02           Contact Count Maximum: a feature, not in the input report
# So an input report 3 is 1 + 4 * 12 + 1 = 50 bytes; unused finger slots are all zero.
REPORT_ID = 0x03
SLOTS = 4
FINGER = struct.Struct("<BBHHHHH")  # flags, contact id, azimuth, width, height, x, y
REPORT_SIZE = 1 + SLOTS * FINGER.size + 1
LOGICAL_MAX = 4095
WIDTH_MM, HEIGHT_MM = 1428.0, 804.0
FINGER_MM = 10.0  # a fingertip's contact patch

RATE_HZ = 100
TREMOR_MM = 0.2


def finger_bytes(contact_id: int, tip: bool, x_mm: float, y_mm: float) -> bytes:
    """One 12-byte finger slot: tip switch (bit 0) and confidence (bit 1) set, pressure 0."""
    flags = (1 if tip else 0) | 0b10
    scale_x, scale_y = LOGICAL_MAX / WIDTH_MM, LOGICAL_MAX / HEIGHT_MM
    x = min(max(round(x_mm * scale_x), 0), LOGICAL_MAX)
    y = min(max(round(y_mm * scale_y), 0), LOGICAL_MAX)
    return FINGER.pack(flags, contact_id, 0, round(FINGER_MM * scale_x), round(FINGER_MM * scale_y),
                       x, y)


def report(fingers: list[tuple[int, bool, float, float]]) -> bytes:
    """Report 3 for up to four contacts (parallel mode: one report per frame)."""
    if len(fingers) > SLOTS:
        raise ValueError("this session never has more than four contacts")
    slots = b"".join(finger_bytes(*f) for f in fingers).ljust(SLOTS * FINGER.size, b"\0")
    data = bytes([REPORT_ID]) + slots + bytes([len(fingers)])
    assert len(data) == REPORT_SIZE
    return data


def min_jerk(s: float) -> float:
    s = min(max(s, 0.0), 1.0)
    return s * s * s * (10 - 15 * s + 6 * s * s)


class Finger:
    """A finger: down at ``t_down`` at ``start``, moves by ``delta`` mm between ``t_move``
    and ``t_move + duration`` on a minimum-jerk path, up at ``t_up``."""

    def __init__(self, contact_id: int, t_down: float, t_up: float, start: tuple[float, float],
                 delta: tuple[float, float] = (0.0, 0.0), t_move: float = 0.0,
                 duration: float = 1.0) -> None:
        self.id, self.t_down, self.t_up = contact_id, t_down, t_up
        self.start, self.delta, self.t_move, self.duration = start, delta, t_move, duration

    def at(self, t: float) -> tuple[float, float]:
        s = min_jerk((t - self.t_move) / self.duration)
        tremor = TREMOR_MM * math.sin(2 * math.pi * 7.3 * t + self.id)
        return (self.start[0] + s * self.delta[0] + tremor,
                self.start[1] + s * self.delta[1] + TREMOR_MM * math.cos(2 * math.pi * 5.1 * t))


SESSION = (
    # 1: left edge (22 mm in, inside the 50 mm border), drag 160 mm right -> Translate
    Finger(0, t_down=0.0, t_up=0.80, start=(22.0, 400.0), delta=(160.0, -12.0), t_move=0.10,
           duration=0.60),
    # 2: a finger holds the left edge ...
    Finger(1, t_down=1.30, t_up=2.60, start=(20.0, 300.0)),
    # 3: ... while a second goes down inside and drags 120 mm right, along the x plane's axis
    Finger(2, t_down=1.60, t_up=2.30, start=(700.0, 420.0), delta=(120.0, 3.0), t_move=1.70,
           duration=0.50),
)


def frames() -> list[tuple[float, bytes, str]]:
    """(recorded time, report, comment) for every report the board sends: a frame every
    10 ms while any finger is down, the lifting frame with tip switch 0, nothing while idle."""
    out = []
    end = max(f.t_up for f in SESSION)
    for n in range(round(end * RATE_HZ) + 1):
        t = n / RATE_HZ
        contacts = []
        for f in SESSION:
            if f.t_down - 1e-9 <= t <= f.t_up + 1e-9:
                contacts.append((f.id, t < f.t_up - 1e-9, *f.at(t)))
        if not contacts:
            continue
        jitter = 0.0003 * math.sin(n * 1.7)
        text = " | ".join(f"id {c[0]} tip {int(c[1])} x {c[2]:.1f} mm y {c[3]:.1f} mm" for c in contacts)
        out.append((t + jitter, report(contacts), f"ReportID 3: {text} | contact count {len(contacts)}"))
    t0 = out[0][0]
    return [(t - t0, data, text) for t, data, text in out]


def read_rdesc(path: Path = RDESC_HEX) -> bytes:
    return bytes.fromhex(path.read_text())


def generate(rdesc: bytes | None = None) -> str:
    rdesc = read_rdesc() if rdesc is None else rdesc
    lines = [
        f"# {NAME}",
        "# Synthetic session made by tools/make_hid_recording.py (do not edit by hand).",
        # names the descriptor's original source: the committed fixture stays byte-identical
        "# R: is the real descriptor of a SMART Technologies board (USB 0b8c:0092) from",
        "# ../shared/fixtures/smart_0b8c_0092.rdesc.hex (hid-tools kernel tests, SmartTechDigitizer);",
        "# the E: reports are report ID 3 packed by hand from that descriptor's layout.",
        "# Gestures: left-edge drag (Border, Translate, Idle); edge hold + inside drag",
        "# (Border, PlaneChoose, PlaneDrag, Border, Idle).",
        f"R: {len(rdesc)} {rdesc.hex(' ')}",
        f"N: {NAME}",
        f"I: {BUS:x} {VENDOR:04x} {PRODUCT:04x}",
    ]
    for t, data, text in frames():
        sec, usec = divmod(round(t * 1_000_000), 1_000_000)
        lines.append(f"# {text}")
        lines.append(f"E: {sec:06d}.{usec:06d} {len(data)} {data.hex(' ')}")
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=OUT, help=f"file to write (default {OUT})")
    args = parser.parse_args(argv)
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(generate(), encoding="utf-8", newline="\n")
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
