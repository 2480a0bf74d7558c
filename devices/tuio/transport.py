"""``TuioTransport``: TUIO touches over UDP (tabletop trackers, IR frames) as a ``Transport``.

    tuio://[BIND][:PORT]    default tuio://127.0.0.1:3333; BIND is an IP address, not a name;
                            port 0 = any free port (the description names it)

Profiles: TUIO 1.1 ``/tuio/2Dcur`` (``source``, ``alive``, ``set s x y X Y m``, ``fseq`` in one
bundle) and TUIO 2.0 ``/tuio2/ptr`` (``frm``, ``ptr s_id tu_id c_id x y …``, ``alv``); the
upper 16 bits of a ptr's ``tu_id`` are its user id (0 = unknown), which becomes
``Contact.user``.  Contact ids are the session ids.  Other TUIO profiles (objects, blobs,
tokens) are ignored; they are not fingers.  OSC is decoded by python-osc.

The port moves what a room full of people sees, so the defaults are closed:

* it binds the loopback address unless a bind address is named, and a non-loopback bind
  needs an explicit allow list (``allow``: addresses / CIDRs, ``--tuio-allow``), else
  ``DeviceError``; the allow list defaults to the loopback networks;
* a datagram from any other sender is dropped before it is parsed;
* a packet that is oversized, not OSC, not a bundle, carries a non-TUIO address or a value out
  of range (NaN or a position outside [0, 1], a negative session id, more contacts than
  ``MAX_CONTACTS``) is dropped whole, so a tracker's state never takes half a packet;
* a late bundle (frame id below the last one, UDP reorders) is dropped, as TUIO clients do.

Every drop is counted by reason in ``stats``; none raises.

Flood: the reader thread receives and parses at most ``rate`` datagrams per second (a token
bucket); over it, it sleeps, and the kernel drops what no longer fits the socket's receive
buffer (counted as ``flood`` from ``SO_RXQ_OVFL``).  Not reading matters more than not parsing:
a thread that wakes for every datagram takes the GIL from the render and window threads
thousands of times a second (measured: receiving 4,500/s and dropping them unparsed halved the
explorer's fps on 2 cores while the thread itself used 7 % of a core).  It coalesces what it
decodes: of the moves of one contact between two polls only the newest is
kept, downs and ups always are.  So a frame's ``poll()`` costs as much as the contacts that
changed, not as the packets that came, and the thread's CPU is bounded by ``rate`` whatever the
sender does.  A tracker that goes silent for ``SILENT_S`` with contacts down, and ``stop()``, end
its touches with ``up``.
"""

from __future__ import annotations

import contextlib
import ipaddress
import math
import socket
import sys
import threading
import time
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field, fields
from typing import Any
from urllib.parse import urlsplit

from pythonosc.osc_message import OscMessage, ParseError
from pythonosc.parsing import osc_types

from devices.base import DeviceError, DeviceStatus, due
from touchframe.events import DOWN, MOVE, UP, Contact
from touchframe.touch_surface import Surface

DEFAULT_BIND = "127.0.0.1"
DEFAULT_PORT = 3333
"""TUIO's registered port (reacTIVision, TUIO simulators and IR frames send there)."""
MAX_PACKET = 8192
"""Bytes; a TUIO bundle of ``MAX_CONTACTS`` pointers is under 4 KB, and trackers keep bundles
inside one Ethernet frame (1472 bytes), so anything bigger is not a tracker."""
MAX_CONTACTS = 64
"""Contacts one sender may have alive: far above any panel (10-20 points) or table."""
RATE = 400
"""Packets parsed per second: a tracker sends one bundle per camera frame (60-200 Hz), so this
is two fast trackers' worth. Measured, a ten-cursor bundle takes 157 µs to decode (2-core
machine), so the parse is at most 6 % of one core whatever arrives; 2000/s cost the explorer a
quarter of its fps under a 10,000 packets/s flood."""
PENDING_MAX = 4096
"""Decoded samples waiting for ``poll()``; a packet that would add more is dropped."""
SILENT_S = 2.0
"""A sender with contacts down that sends nothing for this long is gone (trackers resend
alive/fseq every frame, so 2 s is many missed frames): its touches are ended."""
READ_TIMEOUT_S = 0.05
"""How long one blocking receive waits: bounds ``stop()`` latency, not touch latency."""
LATE_WINDOW = 100
"""A frame id this far below the last one is a restarted tracker, not a late bundle (TUIO's
reference client uses the same window)."""
LOOPBACK = (ipaddress.ip_network("127.0.0.0/8"), ipaddress.ip_network("::1/128"))
CUR, PTR = "/tuio/2Dcur", "/tuio2/ptr"
BUNDLE = b"#bundle\x00"
ARG_TYPES = frozenset("ifsbhdtTFN")
"""OSC argument types a TUIO message may carry (int, float, string, blob, int64, double, time
tag, true, false, nil): TUIO's own are i, f, s and t."""
_ADDRESS_CACHE = 1024

Network = ipaddress.IPv4Network | ipaddress.IPv6Network


@dataclass
class TuioStats:
    """Datagrams by what became of them; every one lands in exactly one counter."""

    accepted: int = 0
    """Applied to the TUIO state (or a bundle of other TUIO profiles, ignored on purpose)."""
    foreign: int = 0
    """From a sender outside the allow list."""
    oversized: int = 0
    malformed: int = 0
    """Not OSC, not a bundle, or a TUIO message with missing or mistyped arguments."""
    unknown: int = 0
    """An OSC address that is not TUIO."""
    out_of_range: int = 0
    """NaN / infinite / outside [0, 1] positions, negative ids, too many contacts."""
    late: int = 0
    flood: int = 0
    """Dropped by the kernel (a full receive buffer, ``SO_RXQ_OVFL`` on Linux): while the reader
    is over ``rate`` it does not read, so a flood costs the process nothing per packet."""
    overflow: int = 0
    """``poll()`` fell ``PENDING_MAX`` samples behind."""

    @property
    def dropped(self) -> int:
        return sum(getattr(self, f.name) for f in fields(self)) - self.accepted

    def as_dict(self) -> dict[str, int]:
        return {**{f.name: getattr(self, f.name) for f in fields(self)}, "dropped": self.dropped}


@dataclass(frozen=True)
class TuioConfig:
    bind: str = DEFAULT_BIND
    port: int = DEFAULT_PORT
    allow: tuple[Network, ...] = LOOPBACK


def parse_allow(text: str) -> tuple[Network, ...]:
    """``ADDR|CIDR[,…]`` → networks; ``DeviceError`` (one line) for anything else."""
    nets = []
    for item in (part.strip() for part in text.split(",")):
        try:
            nets.append(ipaddress.ip_network(item, strict=False))
        except ValueError:
            raise DeviceError(f"--tuio-allow: {item!r} is not an IP address or CIDR "
                              f"(e.g. 192.168.1.20 or 10.0.0.0/24)") from None
    return tuple(nets)


def is_loopback(address: str) -> bool:
    """Whether the IP address ``address`` is a loopback one (``ValueError`` for a non-address)."""
    return ipaddress.ip_address(address).is_loopback


def parse_spec(spec: str, allow: str | None = None) -> TuioConfig:
    """``tuio://[BIND][:PORT]`` (+ the allow list) → ``TuioConfig``, refusing an open port."""
    parts = urlsplit(spec)
    if parts.scheme.lower() != "tuio" or parts.path not in ("", "/") or parts.query:
        raise DeviceError(f"a TUIO device is tuio://[BIND][:PORT], not {spec!r}")
    try:
        port = parts.port
    except ValueError:
        raise DeviceError(f"{spec!r}: the port must be a number in 0..65535") from None
    bind = parts.hostname or DEFAULT_BIND
    try:
        ipaddress.ip_address(bind)
    except ValueError:
        raise DeviceError(f"{spec!r}: bind to an IP address (e.g. 0.0.0.0), not the name {bind!r}") \
            from None
    if allow is None and not is_loopback(bind):
        raise DeviceError(f"{spec}: listening beyond the loopback address needs --tuio-allow "
                          f"ADDR|CIDR[,…] (the trackers that may send)")
    nets = parse_allow(allow) if allow is not None else LOOPBACK
    return TuioConfig(bind, DEFAULT_PORT if port is None else port, nets)


class _Drop(Exception):
    """A packet that is not applied; ``args[0]`` is the ``TuioStats`` counter it goes to."""


def _ids(values: Iterable[Any]) -> set[int]:
    ids = set()
    for value in values:
        if type(value) is not int:
            raise _Drop("malformed")
        if value < 0:
            raise _Drop("out_of_range")
        ids.add(value)
    if len(ids) > MAX_CONTACTS:
        raise _Drop("out_of_range")
    return ids


def _position(sid: Any, x: Any, y: Any) -> tuple[int, float, float]:
    if type(sid) is not int or not isinstance(x, float | int) or not isinstance(y, float | int):
        raise _Drop("malformed")
    if sid < 0 or not (0.0 <= x <= 1.0 and 0.0 <= y <= 1.0):  # NaN fails both comparisons
        raise _Drop("out_of_range")
    return sid, float(x), float(y)


@dataclass
class _Profile:
    """One sender's contacts in one profile: positions by session id, the last frame id."""

    down: dict[int, tuple[float, float, int | None]] = field(default_factory=dict)
    frame: int | None = None

    def is_late(self, frame: int) -> bool:
        last = self.frame
        return frame != -1 and last is not None and last - LATE_WINDOW < frame <= last


@dataclass
class _Frame:
    """One profile's part of a bundle, checked, before it touches any state."""

    frame: int | None = None
    alive: set[int] | None = None
    points: dict[int, tuple[float, float, int | None]] = field(default_factory=dict)


def _cur_message(args: list[Any], out: _Frame) -> None:
    command = args[0] if args else None
    if command == "alive":
        out.alive = _ids(args[1:])
    elif command == "set":
        if len(args) < 4:
            raise _Drop("malformed")
        sid, x, y = _position(*args[1:4])
        out.points[sid] = (x, y, None)
    elif command == "fseq":
        if len(args) != 2 or type(args[1]) is not int:
            raise _Drop("malformed")
        out.frame = args[1]
    elif command != "source":
        raise _Drop("malformed")


def _tuio2_message(address: str, args: list[Any], out: _Frame) -> None:
    if address == "/tuio2/frm":
        if not args or type(args[0]) is not int:
            raise _Drop("malformed")
        out.frame = args[0]
    elif address == "/tuio2/alv":
        out.alive = _ids(args)
    elif address == PTR:
        if len(args) < 5 or type(args[1]) is not int:
            raise _Drop("malformed")
        sid, x, y = _position(args[0], args[3], args[4])
        user = (args[1] >> 16) & 0xFFFF
        out.points[sid] = (x, y, user or None)


def messages(data: bytes) -> list[Any]:
    """The messages of one OSC bundle, each parsed by python-osc's ``OscMessage``; ``_Drop``
    unless the whole datagram is a flat bundle of well-formed messages with TUIO's argument types.

    Why the bundle is walked here and not by ``OscPacket``: python-osc is lenient where a
    listener on a network must be strict, and it logs on the root logger as it goes: an element
    it cannot identify and an argument type it does not know are each skipped with a
    ``logging.warning`` (seen in this module's fuzz test, one warning per bad packet), so a stream
    of bad packets would become a stream of log lines and half-read bundles would be applied.
    The walk (size-prefixed elements, OSC 1.0) and the type-tag check keep python-osc on the
    paths where it raises ``ParseError`` instead."""
    if len(data) < 16 or not data.startswith(BUNDLE):
        raise _Drop("malformed")
    out, index, end = [], 16, len(data)
    while index < end:
        if index + 4 > end:
            raise _Drop("malformed")
        size = int.from_bytes(data[index:index + 4], "big", signed=True)
        index += 4
        element = data[index:index + size]
        if size <= 0 or size % 4 or index + size > end or not element.startswith(b"/"):
            raise _Drop("malformed")
        index += size
        try:
            at = osc_types.get_string(element, 0)[1]
            tags = osc_types.get_string(element, at)[0] if at < size else ","
        except osc_types.ParseError:
            raise _Drop("malformed") from None
        if not tags.startswith(",") or not set(tags[1:]) <= ARG_TYPES:
            raise _Drop("malformed")
        try:
            out.append(OscMessage(element))
        except ParseError:
            raise _Drop("malformed") from None
    return out


def decode(data: bytes) -> dict[str, _Frame]:
    """One datagram → the 2Dcur / ptr frames in it, checked; ``_Drop`` when it is not a whole,
    in-range TUIO bundle (see the module docstring)."""
    frames: dict[str, _Frame] = {}
    for message in messages(data):
        address, args = message.address, message.params
        if address == CUR:
            _cur_message(args, frames.setdefault(CUR, _Frame()))
        elif address.startswith("/tuio2/"):
            _tuio2_message(address, args, frames.setdefault(PTR, _Frame()))
        elif not address.startswith("/tuio/"):
            raise _Drop("unknown")
    for frame in frames.values():
        if frame.alive is None or frame.frame is None:  # a TUIO bundle always has both
            raise _Drop("malformed")
    return frames


class Coalescer:
    """Samples waiting for ``poll()``: each contact's moves collapse into its newest, downs and
    ups are kept; insertion order is time order (a newer move goes to the end)."""

    def __init__(self) -> None:
        self.items: dict[Any, Contact] = {}
        self._serial = 0

    def __len__(self) -> int:
        return len(self.items)

    def add(self, contact: Contact) -> None:
        if contact.type == MOVE:
            key: Any = contact.id
            self.items.pop(key, None)
        else:
            self._serial += 1
            key = ("event", self._serial)
        self.items[key] = contact

    def take(self) -> list[Contact]:
        items, self.items = self.items, {}
        return list(items.values())


def apply(profile: _Profile, frame: _Frame, t: float, out: Coalescer) -> None:
    """One checked frame onto a sender's profile state: ups for the ids that left ``alive``,
    downs for new ids with a position, moves for those that moved."""
    alive = frame.alive or set()
    if frame.frame is not None and frame.frame != -1:
        profile.frame = frame.frame
    down = profile.down
    for sid in [sid for sid in down if sid not in alive]:
        x, y, user = down.pop(sid)
        out.add(Contact(t, sid, UP, x, y, user))
    for sid, point in frame.points.items():
        if sid not in alive:
            continue  # a set for a contact that is not alive: stale, as TUIO clients treat it
        old = down.get(sid)
        if old == point:
            continue
        down[sid] = point
        out.add(Contact(t, sid, MOVE if old is not None else DOWN, *point))


class TuioTransport:
    """A UDP TUIO listener; see the module docstring for the spec, the filters and the flood."""

    def __init__(self, config: TuioConfig, surface: Surface | None = None, rate: float = RATE,
                 clock: Callable[[], float] = time.monotonic) -> None:
        self.config = config
        self._surface = surface
        self.rate = rate
        self._clock = clock
        self.stats = TuioStats()
        self.warnings: list[str] = [] if surface is not None else [
            "tuio: no --surface WxH (mm): TUIO positions are normalized, so sizes assume a "
            "650 mm shorter side"]
        self._lock = threading.Lock()
        self._pending = Coalescer()
        self._held: list[Contact] = []
        self._senders: dict[tuple[Any, ...], dict[str, _Profile]] = {}
        self._heard: dict[tuple[Any, ...], float] = {}
        self._allowed: dict[str, bool] = {}
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self._sock: socket.socket | None = None
        self._t0 = 0.0
        self.reader_cpu_s = 0.0
        """CPU seconds the reader thread used (set when it ends): what a flood costs here."""

    @classmethod
    def from_spec(cls, spec: str, allow: str | None = None, surface: Surface | None = None,
                  **options: Any) -> TuioTransport:
        return cls(parse_spec(spec, allow), surface, **options)

    @property
    def surface(self) -> Surface | None:
        """TUIO positions are normalized: the size comes from ``--surface``, not the device."""
        return self._surface

    @property
    def max_contacts(self) -> int | None:
        """The most contacts a frame may hold alive (more is dropped as out of range): a tabletop
        or IR frame tracks every finger, so ``--users auto`` shares the wall, and a TUIO 2.0
        pointer's user id says who touched."""
        return MAX_CONTACTS

    @property
    def address(self) -> tuple[str, int]:
        """Where it listens (the real port when the spec asked for an ephemeral one in tests)."""
        if self._sock is None:
            return self.config.bind, self.config.port
        host, port = self._sock.getsockname()[:2]
        return host, port

    @property
    def description(self) -> str:
        host, port = self.address
        return f"TUIO on udp {host}:{port}"

    @property
    def device_info(self) -> dict[str, Any]:
        return {"kind": "tuio", "allow": [str(net) for net in self.config.allow]}

    # ------------------------------------------------------------------ lifecycle
    def start(self, port: int | None = None) -> None:
        """Bind (``port`` overrides the spec's: 0 = any free port, for tests and benches)."""
        if self._thread is not None:
            raise RuntimeError("TuioTransport.start() called twice")
        cfg = self.config
        family = socket.AF_INET6 if ":" in cfg.bind else socket.AF_INET
        sock = socket.socket(family, socket.SOCK_DGRAM)
        try:
            sock.bind((cfg.bind, cfg.port if port is None else port))
        except OSError as exc:
            sock.close()
            raise DeviceError(f"tuio: cannot listen on udp {cfg.bind}:{cfg.port}: "
                              f"{exc.strerror or exc}") from None
        sock.settimeout(READ_TIMEOUT_S)
        self._sock = sock
        self._t0 = self._clock()
        self._stop.clear()
        self._thread = threading.Thread(target=self._run, name=f"tuio {cfg.bind}:{cfg.port}", daemon=True)
        self._thread.start()

    def stop(self) -> None:
        """Ends the thread and the socket; contacts still down get their ``up`` (a later poll)."""
        self._stop.set()
        thread, self._thread = self._thread, None
        if thread is not None:
            thread.join()
        if self._sock is not None:
            self._sock.close()
            self._sock = None
        with self._lock:
            for sender in list(self._senders):
                self._end(sender, self._now())

    def poll(self, until: float = math.inf) -> list[Contact | DeviceStatus]:
        """The coalesced samples with ``t <= until``, in time order; later ones wait."""
        with self._lock:
            items = self._held + self._pending.take()
        ready, self._held = due(items, until)
        return ready

    # ------------------------------------------------------------------ the reader thread
    def _now(self) -> float:
        return self._clock() - self._t0

    def _sender_allowed(self, host: str) -> bool:
        known = self._allowed.get(host)
        if known is None:
            try:
                ip = ipaddress.ip_address(host.partition("%")[0])
            except ValueError:
                return False
            if getattr(ip, "ipv4_mapped", None) is not None:
                ip = ip.ipv4_mapped
            known = any(ip in net for net in self.config.allow)
            if len(self._allowed) >= _ADDRESS_CACHE:
                self._allowed.clear()
            self._allowed[host] = known
        return known

    def _run(self) -> None:
        try:
            self._read()
        finally:
            self.reader_cpu_s = time.thread_time()

    def _read(self) -> None:
        sock, stats = self._sock, self.stats
        assert sock is not None
        buf = bytearray(MAX_PACKET + 1)
        view = memoryview(buf)
        tokens, burst, last = float(self.rate) / 10, float(self.rate) / 10, self._clock()
        overflow_opt = getattr(socket, "SO_RXQ_OVFL", 40 if sys.platform.startswith("linux") else None)
        ancsize = 0
        if overflow_opt is not None:
            with contextlib.suppress(OSError):
                sock.setsockopt(socket.SOL_SOCKET, overflow_opt, 1)
                ancsize = socket.CMSG_SPACE(4)
        while not self._stop.is_set():
            now = self._clock()
            tokens = min(burst, tokens + (now - last) * self.rate)
            last = now
            if tokens < 1.0:  # over the rate: sleep, and the kernel drops what does not fit
                self._stop.wait((1.0 - tokens) / self.rate)
                continue
            try:
                size, ancillary, flags, sender = sock.recvmsg_into([buf], ancsize)
            except TimeoutError:
                self._end_silent()
                continue
            except OSError:
                if self._stop.is_set():
                    return
                continue  # e.g. an ICMP error reported on a UDP socket: not ours to end on
            for level, kind, data in ancillary:
                if level == socket.SOL_SOCKET and kind == overflow_opt and len(data) >= 4:
                    stats.flood = int.from_bytes(data[:4], sys.byteorder)
            tokens -= 1.0  # every datagram read costs one, so a foreign flood is bounded too
            if flags & socket.MSG_TRUNC:
                size = MAX_PACKET + 1
            if not self._sender_allowed(sender[0]):
                stats.foreign += 1
                continue
            if size > MAX_PACKET:
                stats.oversized += 1
                continue
            try:
                frames = decode(bytes(view[:size]))
            except _Drop as drop:
                setattr(stats, drop.args[0], getattr(stats, drop.args[0]) + 1)
                continue
            except Exception:  # ParseError is python-osc's word, but a parser is not our proof
                stats.malformed += 1
                continue
            self._apply(sender, frames, self._now())

    def _apply(self, sender: tuple[Any, ...], frames: dict[str, _Frame], t: float) -> None:
        stats = self.stats
        with self._lock:
            if len(self._pending) + sum(len(f.points) + len(f.alive or ()) for f in frames.values()) \
                    > PENDING_MAX:
                stats.overflow += 1
                return
            profiles = self._senders.setdefault(sender, {})
            for name, frame in frames.items():
                profile = profiles.setdefault(name, _Profile())
                if frame.frame is not None and profile.is_late(frame.frame):
                    stats.late += 1
                    return
            for name, frame in frames.items():
                apply(profiles[name], frame, t, self._pending)
            self._heard[sender] = t
            stats.accepted += 1

    def _end(self, sender: tuple[Any, ...], t: float) -> None:
        for profile in self._senders.pop(sender, {}).values():
            apply(profile, _Frame(alive=set()), t, self._pending)
        self._heard.pop(sender, None)

    def _end_silent(self) -> None:
        now = self._now()
        with self._lock:
            for sender in [s for s, t in self._heard.items() if now - t >= SILENT_S]:
                self._end(sender, now)


def open_tuio(spec: str, allow: str | None = None, surface: Surface | None = None) -> TuioTransport:
    """The ``tuio`` scheme's factory (``devices.open``)."""
    return TuioTransport.from_spec(spec, allow, surface)
