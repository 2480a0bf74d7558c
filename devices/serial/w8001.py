"""Wacom W8001 / ISDv4 serial touch (tablet-PC digitizers): framing, decoding, open handshake.

Where the facts come from (the protocol has no public Wacom datasheet; these two drivers
are its reference implementations):

* Linux ``drivers/input/touchscreen/wacom_w8001.c`` (torvalds/linux):
  ``w8001_interrupt`` (header byte = high bit set, ``W8001_LEAD_MASK 0x80``; touch packets
  have ``0x10`` set, ``W8001_TOUCH_BYTE 0x90``; control packets have ``0x40``,
  ``W8001_TAB_MASK``; lengths ``W8001_PKTLEN_TOUCH93 5``, ``_TOUCH9A 7``, ``_TPCPEN 9``,
  ``_TPCCTL 11``, ``_TOUCH2FG 13``), ``parse_multi_touch`` (2FG: ``data[0]`` bit *i* =
  finger *i* down; finger *i* x = ``data[6i+1] << 7 | data[6i+2]``, y = ``data[6i+3] << 7 |
  data[6i+4]``; ``data[5,6]`` and ``[11,12]`` finger capacity), ``parse_single_touch``
  (1FG: tip = ``data[0] & 1``, x = ``data[1] << 7 | data[2]``, y = ``data[3] << 7 |
  data[4]``), ``parse_pen_data`` (pen: proximity ``0x20``, tip ``0x01``, side ``0x02``,
  eraser/side2 ``0x04``; 16-bit x/y split over data[1,2,6] and data[3,4,6]; pressure
  data[5] + 3 bits of data[6]), ``parse_touchquery`` (touch query reply: sensor id
  ``data[2] & 7``, x max ``data[3] << 9 | data[4] << 2 | (data[2] >> 5) & 3``, y max
  likewise from data[5,6] and ``(data[2] >> 3) & 3``; when both are 0, 1024 or
  ``1 << panel_res``), ``w8001_setup`` (open sequence: ``'0'`` stop, 250 ms pause, ``'*'``
  query → pen ranges, ``'%'`` touch query → touch ranges and sensor id (0, 2 → 5-byte
  1FG; 1, 3, 4 → 7-byte 1FG; 5 → 13-byte 2FG), ``'1'`` start; each reply awaited up to
  one second, ``HZ``), ``W8001_PEN_RESOLUTION 100`` and ``W8001_TOUCH_RESOLUTION 10``
  points/mm.
* xf86-input-wacom ``src/isdv4.h`` (linuxwacom/xf86-input-wacom): ``isdv4ParseQuery``,
  ``isdv4ParseTouchQuery`` (same bit layout; data id ``buffer[0] & 0x3f``, version
  ``buffer[9] << 7 | buffer[10]``), ``isdv4ParseTouchData``, ``ISDV4PacketLengths``; and
  ``src/wcmISDV4.c``: ``wcmSkipInvalidBytes`` / ``wcmSerialValidate`` ("the first byte of a
  new packet has the HEADER_BIT set and subsequent packets do not": the resync rule used
  here), ``isdv4ParseOptions`` (default 19200 baud for pen-only tablets, id 0x90, and
  38400 for everything else; only 19200 and 38400 exist), ``isdv4GetRanges`` (on no query
  reply, retry at the other baud rate; the touch query is only sent at 38400) and
  ``ISDV4_TOUCH_RESOLUTION`` (10 points/mm).  linuxconsoletools ``inputattach.c`` also
  attaches ``--w8001`` at B38400.

Hence the defaults: 38400 baud (a two-finger *touch* controller), falling back once to
19200 when nothing answers and no baud was given.  Packet length follows the header byte:
``0x40`` set → 11-byte control (query reply); else ``0x10`` set → touch packet, whose
length the touch query's sensor id decides (13 until then: the two-finger model this
transport is for); else → 9-byte pen packet.  The protocol has no checksum, so a byte
with the high bit set inside a packet is the only corruption that can be seen: the
packet so far is dropped and framing restarts at that byte.  The kernel checks only the
header; the stricter xf86-input-wacom rule recovers sooner after noise.

Pen packets are framed and decoded but produce no contacts: the gestures are finger
gestures, and the kernel itself mutes touch while the pen is in proximity.
"""

from __future__ import annotations

import re
from typing import NamedTuple

from touchframe.events import DOWN, MOVE, UP, Contact
from touchframe.touch_surface import Surface

from .framing import FramerStats, Link, Replies, drain

HEADER_BIT = 0x80
CONTROL_BIT = 0x40
TOUCH_BIT = 0x10

CMD_STOP = b"0"
CMD_START = b"1"
CMD_QUERY = b"*"
CMD_TOUCH_QUERY = b"%"

LEN_TOUCH93 = 5
LEN_TOUCH9A = 7
LEN_PEN = 9
LEN_CONTROL = 11
LEN_TOUCH2FG = 13

TOUCH_LENGTHS = {0: LEN_TOUCH93, 1: LEN_TOUCH9A, 2: LEN_TOUCH93, 3: LEN_TOUCH9A, 4: LEN_TOUCH9A,
                 5: LEN_TOUCH2FG}
"""Touch packet length by the touch query's sensor id (``w8001_setup``, ``ISDV4PacketLengths``)."""

PEN_POINTS_PER_MM = 100
TOUCH_POINTS_PER_MM = 10
EARLY_TOUCH_MAX = 1024
"""``parse_touchquery``: early single-finger models reply with zero ranges; they mean 1024."""

DEFAULT_BAUD = 38400
FALLBACK_BAUD = 19200

_HIGH = re.compile(rb"[\x80-\xff]")


class Touch2FG(NamedTuple):
    tip1: bool
    x1: int
    y1: int
    capacity1: int
    tip2: bool
    x2: int
    y2: int
    capacity2: int


class Touch1FG(NamedTuple):
    tip: bool
    x: int
    y: int
    capacity: int
    """Only 7-byte (``TOUCH9A``) packets carry it; 0 on 5-byte ones."""


class Pen(NamedTuple):
    proximity: bool
    tip: bool
    side: bool
    eraser: bool
    x: int
    y: int
    pressure: int
    tilt_x: int
    tilt_y: int


class Control(NamedTuple):
    """An 11-byte reply to a query command; what it means depends on the query sent."""

    raw: bytes


Packet = Touch2FG | Touch1FG | Pen | Control


def _pen_fields(b: bytes | bytearray, i: int) -> tuple[int, int, int]:
    """x, y, pressure of a pen packet or pen query reply starting at ``b[i]`` (``parse_pen_data``)."""
    d6 = b[i + 6]
    x = (b[i + 1] & 0x7F) << 9 | (b[i + 2] & 0x7F) << 2 | (d6 & 0x60) >> 5
    y = (b[i + 3] & 0x7F) << 9 | (b[i + 4] & 0x7F) << 2 | (d6 & 0x18) >> 3
    pressure = (b[i + 5] & 0x7F) | (d6 & 0x07) << 7
    return x, y, pressure


class W8001Framer:
    """Bytes → W8001 packets; keeps partial packets between calls, resyncs on header bytes."""

    def __init__(self, touch_len: int = LEN_TOUCH2FG) -> None:
        if touch_len not in (LEN_TOUCH93, LEN_TOUCH9A, LEN_TOUCH2FG):
            raise ValueError(f"W8001 touch packets are 5, 7 or 13 bytes, not {touch_len}")
        self.touch_len = touch_len
        self.stats = FramerStats()
        self._buf = bytearray()

    def feed(self, data: bytes) -> list[Packet]:
        buf = self._buf
        buf += data
        n = len(buf)
        out: list[Packet] = []
        stats = self.stats
        search = _HIGH.search
        touch_len = self.touch_len
        pos = 0
        while pos < n:
            head = buf[pos]
            if head < HEADER_BIT:  # not a header: skip to the next byte that is one
                m = search(buf, pos)
                end = m.start() if m else n
                stats.dropped_bytes += end - pos
                pos = end
                continue
            if head & CONTROL_BIT:
                length = LEN_CONTROL
            elif head & TOUCH_BIT:
                length = touch_len
            else:
                length = LEN_PEN
            stop = pos + length
            m = search(buf, pos + 1, stop if stop < n else n)
            if m:  # a header byte inside: this packet was cut short; restart there
                k = m.start()
                stats.dropped_bytes += k - pos
                stats.bad_packets += 1
                pos = k
                continue
            if stop > n:
                break  # the rest has not arrived yet
            if length == LEN_TOUCH2FG:  # only touch headers get touch_len, and 13 is nothing else
                out.append(Touch2FG(
                    bool(head & 1), buf[pos + 1] << 7 | buf[pos + 2], buf[pos + 3] << 7 | buf[pos + 4],
                    buf[pos + 5] << 7 | buf[pos + 6],
                    bool(head & 2), buf[pos + 7] << 7 | buf[pos + 8], buf[pos + 9] << 7 | buf[pos + 10],
                    buf[pos + 11] << 7 | buf[pos + 12]))
            elif length == LEN_CONTROL:
                out.append(Control(bytes(buf[pos:stop])))
            elif length != LEN_PEN:
                capacity = buf[pos + 5] << 7 | buf[pos + 6] if length == LEN_TOUCH9A else 0
                out.append(Touch1FG(bool(head & 1), buf[pos + 1] << 7 | buf[pos + 2],
                                    buf[pos + 3] << 7 | buf[pos + 4], capacity))
            else:
                x, y, pressure = _pen_fields(buf, pos)
                out.append(Pen(bool(head & 0x20), bool(head & 0x01), bool(head & 0x02),
                               bool(head & 0x04), x, y, pressure, buf[pos + 7], buf[pos + 8]))
            pos = stop
        del buf[:pos]
        stats.packets += len(out)
        return out


class PenQuery(NamedTuple):
    """Reply to ``'*'``: the pen's ranges (``parse_pen_data`` on the response, ``isdv4ParseQuery``)."""

    x_max: int
    y_max: int
    pressure_max: int
    tilt_x_max: int
    tilt_y_max: int
    version: int


class TouchQuery(NamedTuple):
    """Reply to ``'%'``: touch sensor type and ranges (``parse_touchquery``, ``isdv4ParseTouchQuery``)."""

    data_id: int
    panel_res: int
    sensor_id: int
    x_max: int
    y_max: int
    capacity_res: int
    version: int


def parse_pen_query(reply: Control) -> PenQuery:
    b = reply.raw
    x, y, pressure = _pen_fields(b, 0)
    return PenQuery(x, y, pressure, b[7] & 0x7F, b[8] & 0x7F, b[9] << 7 | b[10])


def parse_touch_query(reply: Control) -> TouchQuery:
    b = reply.raw
    x = b[3] << 9 | b[4] << 2 | (b[2] >> 5) & 0x3
    y = b[5] << 9 | b[6] << 2 | (b[2] >> 3) & 0x3
    if not x and not y:  # early single-finger models
        x = y = (1 << b[1]) if b[1] else EARLY_TOUCH_MAX
    return TouchQuery(b[0] & 0x3F, b[1], b[2] & 0x7, x, y, b[7], b[9] << 7 | b[10])


class W8001Decoder:
    """W8001 packets → ``Contact`` samples, tracking which fingers are down.

    Two-finger packets carry both slots every time, so a finger whose bit clears ends
    with ``up`` at its last position (the packet's coordinates for a lifted finger are not
    meaningful).  Contact ids are the slots, 0 and 1.  Coordinates are divided by the touch
    query's ranges and clamped to [0, 1] (``out_of_range`` counts the clamps).
    """

    def __init__(self, x_max: int, y_max: int) -> None:
        if x_max <= 0 or y_max <= 0:
            raise ValueError(f"W8001 touch ranges must be positive, got {x_max}x{y_max}")
        self.x_max = x_max
        self.y_max = y_max
        self.out_of_range = 0
        self._down: list[tuple[float, float] | None] = [None, None]

    def _finger(self, slot: int, tip: bool, x: int, y: int, t: float, out: list[Contact]) -> None:
        last = self._down[slot]
        if tip:
            if x > self.x_max or y > self.y_max:
                self.out_of_range += 1
                x, y = min(x, self.x_max), min(y, self.y_max)
            pos = (x / self.x_max, y / self.y_max)
            out.append(Contact(t, slot, MOVE if last is not None else DOWN, *pos))
            self._down[slot] = pos
        elif last is not None:
            out.append(Contact(t, slot, UP, *last))
            self._down[slot] = None

    def decode(self, packet: Packet, t: float) -> list[Contact]:
        out: list[Contact] = []
        kind = type(packet)
        if kind is Touch2FG:
            self._finger(0, packet.tip1, packet.x1, packet.y1, t, out)
            self._finger(1, packet.tip2, packet.x2, packet.y2, t, out)
        elif kind is Touch1FG:
            self._finger(0, packet.tip, packet.x, packet.y, t, out)
        return out

    def finish(self, t: float) -> list[Contact]:
        """``up`` for every finger still down (port lost, or the end of a recording)."""
        out = [Contact(t, slot, UP, *last) for slot, last in enumerate(self._down) if last is not None]
        self._down = [None, None]
        return out


class W8001Driver:
    """One W8001 controller behind a link: the open handshake, then framer + decoder."""

    name = "w8001"
    default_baud = DEFAULT_BAUD
    fallback_baud: int | None = FALLBACK_BAUD
    default_rtscts = False

    range_keys = ("xmax", "ymax")
    """Range overrides a URL may give (W8001 coordinates start at 0)."""

    def __init__(self, limits: dict[str, int] | None = None) -> None:
        limits = limits or {}
        self._override = (limits.get("xmax"), limits.get("ymax"))
        if any(v is not None and v <= 0 for v in self._override):
            raise ValueError("W8001 xmax and ymax must be positive")
        self.pen: PenQuery | None = None
        self.touch: TouchQuery | None = None
        self.warnings: list[str] = []
        self._configure()

    def _configure(self) -> None:
        touch = self.touch
        touch_len = TOUCH_LENGTHS.get(touch.sensor_id, LEN_TOUCH2FG) if touch else LEN_TOUCH2FG
        x_max = self._override[0] or (touch and touch.x_max) or EARLY_TOUCH_MAX
        y_max = self._override[1] or (touch and touch.y_max) or EARLY_TOUCH_MAX
        self.framer = W8001Framer(touch_len)
        self.decoder = W8001Decoder(x_max, y_max)

    @property
    def max_contacts(self) -> int:
        return 2 if self.framer.touch_len == LEN_TOUCH2FG else 1

    @property
    def surface(self) -> Surface | None:
        """Physical size from the pen ranges (100 points/mm), else the touch ranges (10/mm)."""
        if self.pen:
            w, h = self.pen.x_max / PEN_POINTS_PER_MM, self.pen.y_max / PEN_POINTS_PER_MM
        elif self.touch and self.touch.panel_res and self.touch.x_max and self.touch.y_max:
            w, h = self.touch.x_max / TOUCH_POINTS_PER_MM, self.touch.y_max / TOUCH_POINTS_PER_MM
        else:
            return None
        return Surface(width_mm=w, height_mm=h)

    @property
    def description(self) -> str:
        """The kernel's device name for what answered (``w8001_setup``)."""
        parts = ["Wacom Serial"]
        if self.pen:
            parts.append("Penabled")
        if self.touch:
            parts.append("2FG" if self.max_contacts == 2 else "1FG")
        return " ".join([*parts, "Touchscreen"])

    def setup(self, link: Link, settle_s: float = 0.25, reply_s: float = 1.0) -> bool:
        """Stop, query pen, query touch, start (``w8001_setup``).  True if anything answered."""
        self.warnings = []
        link.write(CMD_STOP)
        drain(link, settle_s)
        replies = Replies(link, W8001Framer().feed)
        is_reply = lambda p: type(p) is Control  # noqa: E731
        link.write(CMD_QUERY)
        pen = replies.wait(is_reply, reply_s)
        link.write(CMD_TOUCH_QUERY)
        touch = replies.wait(is_reply, reply_s)
        link.write(CMD_START)
        self.pen = None
        if isinstance(pen, Control):
            query = parse_pen_query(pen)
            self.pen = query if query.x_max and query.y_max else None
        # "Some non-touch devices may reply to the touch query. But their second byte is empty"
        self.touch = parse_touch_query(touch) if isinstance(touch, Control) and touch.raw[1] else None
        if self.touch is None:
            self.warnings.append(
                f"no touch query reply: assuming a two-finger sensor with ranges "
                f"{self._override[0] or EARLY_TOUCH_MAX}x{self._override[1] or EARLY_TOUCH_MAX}")
        elif self.touch.sensor_id not in TOUCH_LENGTHS:
            self.warnings.append(f"unknown touch sensor id {self.touch.sensor_id}: assuming two-finger")
        self._configure()
        return pen is not None or touch is not None

    def feed(self, data: bytes, t: float) -> list[Contact]:
        decode = self.decoder.decode
        out: list[Contact] = []
        for packet in self.framer.feed(data):
            out += decode(packet, t)
        return out

    def finish(self, t: float) -> list[Contact]:
        return self.decoder.finish(t)
