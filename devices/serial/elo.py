"""Elo SmartSet serial touch controllers (10-byte protocol, one touch): framing, decoding, ID query.

Where the facts come from:

* Linux ``drivers/input/touchscreen/elo.c`` (torvalds/linux), the "Elo standard
  'E271-2210' 10-byte protocol": ``elo_process_data_10`` (byte 0 is the lead byte ``'U'``,
  ``ELO10_LEAD_BYTE``; byte 9 is the checksum, ``0xaa`` plus every byte before it, lead
  byte included, mod 256; a touch packet ``'T'`` has the status in byte 2, x = ``data[4] << 8
  | data[3]``, y = ``data[6] << 8 | data[5]``, pressure = ``data[8] << 8 | data[7]`` valid
  when status has ``ELO10_PRESSURE 0x80``; "touching" is ``status & ELO10_TOUCH 0x03``;
  ``'A'`` acknowledges a command, ``'0'`` in byte 2 meaning no error), ``elo_command_10``
  (commands use the same frame: ``'U'`` + 8 bytes + checksum), ``elo_setup_10`` (the open
  handshake: send ``'i'``, expect an ``'I'`` ID reply then an ``'A'`` ack; ID reply byte 2 =
  ``'0'`` + touch type Accu/Dura/Intelli/Carroll, byte 4 = features (``0x80`` pressure),
  bytes 5-6 = firmware minor/major, byte 8 = controller id; x and y span 96..4000).
* xf86-input-elographics ``src/xf86Elo.c`` (``ELO_PRESS 0x01``, ``ELO_STREAM 0x02``,
  ``ELO_RELEASE 0x04`` in the touch status byte; ``ELO_INIT_CHECKSUM 0xAA``; 9600 baud,
  8N1, RTS/CTS as the controller's default line settings) and linuxconsoletools
  ``inputattach.c`` (``--elotouch``: B9600, CS8 | CRTSCTS).

Framing: skip to the next ``'U'``; when ten bytes are there, check the checksum; on a
mismatch drop only that ``'U'`` and look for the next one *inside* the ten bytes (the
kernel drops all ten, which loses a real packet that starts inside line noise).

Coordinates are raw controller units: they are normalized by the kernel's 96..4000 span
(or the URL's ``xmin/xmax/ymin/ymax``, the way to calibrate a panel) and clamped to
[0, 1].  Which corner is the origin depends on how the sensor was mounted and calibrated
in the controller; nothing here flips axes.
"""

from __future__ import annotations

from typing import NamedTuple

from touchframe.events import DOWN, MOVE, UP, Contact
from touchframe.touch_surface import Surface

from .framing import FramerStats, Link, Replies, clamp01

LEAD = ord("U")
PACKET_LEN = 10
INIT_CHECKSUM = 0xAA

TOUCH = ord("T")
ACK = ord("A")
ID_REPLY = ord("I")
ID_CMD = b"i"

STATUS_TOUCHING = 0x03  # ELO10_TOUCH: initial touch (0x01) or stream (0x02)
STATUS_PRESS = 0x01
STATUS_STREAM = 0x02
STATUS_RELEASE = 0x04
STATUS_PRESSURE = 0x80

RANGE_MIN = 96
RANGE_MAX = 4000
DEFAULT_BAUD = 9600
TOUCH_TYPES = ("Accu", "Dura", "Intelli", "Carroll")


def checksum(frame: bytes | bytearray) -> int:
    """The checksum byte for the first nine bytes of ``frame`` (lead byte included)."""
    return (INIT_CHECKSUM + sum(frame[:9])) & 0xFF


def command(body: bytes) -> bytes:
    """A command frame: ``'U'``, ``body`` padded with zeros to 8 bytes, checksum (``elo_command_10``)."""
    if len(body) > 8:
        raise ValueError(f"an Elo command body is at most 8 bytes, got {len(body)}")
    frame = bytes([LEAD]) + body.ljust(8, b"\0")
    return frame + bytes([checksum(frame)])


class EloTouch(NamedTuple):
    status: int
    x: int
    y: int
    z: int
    """Pressure; meaningful only when ``status & STATUS_PRESSURE``."""


class EloPacket(NamedTuple):
    """Any other packet: ``kind`` is its type byte (``'A'``, ``'I'``, …), ``body`` bytes 1..8."""

    kind: int
    body: bytes


class EloFramer:
    """Bytes → Elo packets with checksums verified; keeps partial packets between calls."""

    def __init__(self) -> None:
        self.stats = FramerStats()
        self._buf = bytearray()

    def feed(self, data: bytes) -> list[EloTouch | EloPacket]:
        buf = self._buf
        buf += data
        n = len(buf)
        out: list[EloTouch | EloPacket] = []
        stats = self.stats
        pos = 0
        while True:
            k = buf.find(LEAD, pos)
            if k < 0:
                stats.dropped_bytes += n - pos
                pos = n
                break
            stats.dropped_bytes += k - pos
            pos = k
            if n - pos < PACKET_LEN:
                break
            if (INIT_CHECKSUM + sum(buf[pos:pos + 9])) & 0xFF != buf[pos + 9]:
                stats.bad_packets += 1
                stats.dropped_bytes += 1
                pos += 1
                continue
            kind = buf[pos + 1]
            if kind == TOUCH:
                out.append(EloTouch(buf[pos + 2], buf[pos + 4] << 8 | buf[pos + 3],
                                    buf[pos + 6] << 8 | buf[pos + 5], buf[pos + 8] << 8 | buf[pos + 7]))
            else:
                out.append(EloPacket(kind, bytes(buf[pos + 1:pos + 9])))
            pos += PACKET_LEN
        del buf[:pos]
        stats.packets += len(out)
        return out


class EloIdent(NamedTuple):
    """The ``'I'`` reply to the ID query (``elo_setup_10``)."""

    touch_type: str
    features: int
    firmware: tuple[int, int]
    controller: int

    @property
    def pressure(self) -> bool:
        return bool(self.features & STATUS_PRESSURE)


def parse_ident(packet: EloPacket) -> EloIdent:
    b = packet.body  # b[0] == 'I'; the kernel's packet[i] is b[i]
    return EloIdent(TOUCH_TYPES[(b[1] - ord("0")) & 0x03], b[3], (b[5], b[4]), b[7])


class EloDecoder:
    """Elo touch packets → ``Contact`` samples for the one contact (id 0).

    Touching (press or stream bit) after not touching is ``down``, then ``move``; a packet
    without those bits (release) is ``up`` at the last touching position.  A stream packet
    whose press was lost on the line still starts the touch.
    """

    def __init__(self, x_range: tuple[int, int] = (RANGE_MIN, RANGE_MAX),
                 y_range: tuple[int, int] = (RANGE_MIN, RANGE_MAX)) -> None:
        for lo, hi in (x_range, y_range):
            if hi == lo:
                raise ValueError(f"Elo range {lo}..{hi} is empty")
        self.x_range = x_range
        self.y_range = y_range
        self.out_of_range = 0
        self._last: tuple[float, float] | None = None

    def decode(self, packet: EloTouch | EloPacket, t: float) -> list[Contact]:
        if type(packet) is not EloTouch:
            return []
        if packet.status & STATUS_TOUCHING:
            (x0, x1), (y0, y1) = self.x_range, self.y_range
            fx, fy = (packet.x - x0) / (x1 - x0), (packet.y - y0) / (y1 - y0)
            if not (0.0 <= fx <= 1.0 and 0.0 <= fy <= 1.0):
                self.out_of_range += 1
                fx, fy = clamp01(fx), clamp01(fy)
            kind = MOVE if self._last is not None else DOWN
            self._last = (fx, fy)
            return [Contact(t, 0, kind, fx, fy)]
        if self._last is not None:
            last, self._last = self._last, None
            return [Contact(t, 0, UP, *last)]
        return []

    def finish(self, t: float) -> list[Contact]:
        """``up`` for the contact if it is still down (port lost)."""
        if self._last is None:
            return []
        last, self._last = self._last, None
        return [Contact(t, 0, UP, *last)]


class EloDriver:
    """One Elo SmartSet controller behind a link: the ID handshake, then framer + decoder."""

    name = "elo"
    default_baud = DEFAULT_BAUD
    fallback_baud: int | None = None
    default_rtscts = True
    range_keys = ("xmin", "xmax", "ymin", "ymax")
    max_contacts = 1
    surface: Surface | None = None
    """SmartSet controllers do not report the panel's size."""

    def __init__(self, limits: dict[str, int] | None = None) -> None:
        limits = limits or {}
        self._ranges = ((limits.get("xmin", RANGE_MIN), limits.get("xmax", RANGE_MAX)),
                        (limits.get("ymin", RANGE_MIN), limits.get("ymax", RANGE_MAX)))
        self.ident: EloIdent | None = None
        self.warnings: list[str] = []
        self.framer = EloFramer()
        self.decoder = EloDecoder(*self._ranges)

    @property
    def description(self) -> str:
        if self.ident is None:
            return "Elo SmartSet touchscreen"
        major, minor = self.ident.firmware
        return f"Elo {self.ident.touch_type}Touch, firmware {major:02x}.{minor:02x}"

    def setup(self, link: Link, settle_s: float = 0.25, reply_s: float = 1.0) -> bool:
        """Send the ID query and wait for its reply and ack (``elo_setup_10``); True if answered.

        The touch stream needs no command, so a silent controller is a warning, not an error
        (``settle_s`` is unused: SmartSet has no stop command to settle after).
        """
        self.warnings = []
        replies = Replies(link, EloFramer().feed)
        link.write(command(ID_CMD))
        reply = replies.wait(lambda p: type(p) is EloPacket and p.kind == ID_REPLY, reply_s)
        if isinstance(reply, EloPacket):
            self.ident = parse_ident(reply)
            ack = replies.wait(lambda p: type(p) is EloPacket and p.kind == ACK, reply_s)
            if not isinstance(ack, EloPacket):
                self.warnings.append("Elo ID reply came without an acknowledgement")
            elif ack.body[1] != ord("0"):
                self.warnings.append(f"Elo ID query acknowledged with error {chr(ack.body[1])!r}")
        else:
            self.warnings.append("no reply to the Elo ID query; reading touches anyway")
        self.framer = EloFramer()
        self.decoder = EloDecoder(*self._ranges)
        return reply is not None

    def feed(self, data: bytes, t: float) -> list[Contact]:
        decode = self.decoder.decode
        out: list[Contact] = []
        for packet in self.framer.feed(data):
            out += decode(packet, t)
        return out

    def finish(self, t: float) -> list[Contact]:
        return self.decoder.finish(t)
