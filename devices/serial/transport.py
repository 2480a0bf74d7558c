"""``SerialTransport``: a serial touch controller (pyserial) as a ``devices.base.Transport``.

URL::

    serial:///dev/ttyUSB0?protocol=w8001            (COM ports: serial://COM3?protocol=elo)
        protocol  w8001 | elo                        (required)
        baud      line speed; default per protocol: w8001 38400 (touch models; pen-only
                  ISDv4 tablets run at 19200 and are tried next when nothing answers and
                  no baud was given), elo 9600.  See the protocol modules for the sources.
        timeout   seconds to wait for each query reply at open (default 1, the kernel's HZ)
        rtscts    0 | 1 hardware flow control (default: elo 1, w8001 0)
        xmin xmax ymin ymax   raw coordinate range overrides (elo: all four, a reversed
                  pair flips the axis; w8001: xmax, ymax)
        reconnect seconds between reopen attempts after the port is lost (default 1; 0 = never)

``start()`` opens the port (``DeviceError``, one line, when it cannot), runs the
protocol's open handshake (queries; their replies set ranges and packet sizes), then a
reader thread reads with a short timeout, stamps each read with ``time.monotonic() - t0``
(``t0`` = ``start()``), feeds framer + decoder and queues the contacts; ``poll()`` drains
the queue and never blocks.  A read error or hang-up (``serial.SerialException``,
``OSError``: a USB adapter unplugged, the far end of a pty closed) queues ``up`` for every
active contact and then ``DeviceStatus("lost", one line)``; the thread then tries to reopen
the port every ``reconnect`` seconds and queues ``DeviceStatus("back", …)`` when the
handshake is done again.  ``stop()`` ends the thread and closes the port.
"""

from __future__ import annotations

import collections
import math
import queue
import threading
import time
from dataclasses import dataclass, field
from typing import Any
from urllib.parse import parse_qsl, unquote, urlsplit

import serial

from devices.base import BACK, LOST, DeviceError, DeviceStatus
from touchframe.events import Contact
from touchframe.touch_surface import Surface

from .elo import EloDriver
from .w8001 import W8001Driver

DRIVERS: dict[str, type[W8001Driver] | type[EloDriver]] = {"w8001": W8001Driver, "elo": EloDriver}
PARAMS = ("protocol", "baud", "timeout", "rtscts", "reconnect", "xmin", "xmax", "ymin", "ymax")
READ_TIMEOUT_S = 0.05
"""How long one blocking read waits: bounds ``stop()`` latency, not touch latency."""


@dataclass(frozen=True)
class SerialConfig:
    port: str
    protocol: str
    baud: int
    baud_given: bool = False
    timeout: float = 1.0
    rtscts: bool = False
    reconnect: float = 1.0
    limits: dict[str, int] = field(default_factory=dict)


def _number(key: str, text: str, kind: type) -> Any:
    try:
        value = kind(text)
    except ValueError:
        value = None
    if value is None or (kind is float and not math.isfinite(value)):
        raise DeviceError(f"serial URL: {key}={text!r} is not a number")
    return value


def parse_url(url: str) -> SerialConfig:
    """``serial://PORT?protocol=…&…`` → ``SerialConfig``; ``DeviceError`` (one line) when wrong."""
    parts = urlsplit(url)
    if parts.scheme != "serial":
        raise DeviceError(f"not a serial URL: {url!r} (expected serial:///dev/ttyUSB0?protocol=w8001)")
    if parts.netloc and parts.path:
        raise DeviceError(f"serial URL {url!r}: write the port path after three slashes, "
                          f"serial:///{parts.netloc}{parts.path}")
    port = unquote(parts.netloc or parts.path)
    if not port:
        raise DeviceError(f"serial URL {url!r} names no port")
    query = dict(parse_qsl(parts.query, keep_blank_values=True))
    unknown = sorted(set(query) - set(PARAMS))
    if unknown:
        raise DeviceError(f"serial URL: unknown parameter {unknown[0]!r} (known: {', '.join(PARAMS)})")
    protocol = query.get("protocol", "")
    if protocol not in DRIVERS:
        what = f"unknown protocol {protocol!r}" if protocol else "no protocol"
        raise DeviceError(f"serial URL: {what} (known: {', '.join(DRIVERS)})")
    driver = DRIVERS[protocol]
    baud = driver.default_baud
    if "baud" in query:
        baud = _number("baud", query["baud"], int)
        if baud not in serial.Serial.BAUDRATES:
            raise DeviceError(f"serial URL: bad baud {baud} (standard rates: 9600, 19200, 38400, …)")
    timeout = _number("timeout", query["timeout"], float) if "timeout" in query else 1.0
    reconnect = _number("reconnect", query["reconnect"], float) if "reconnect" in query else 1.0
    if timeout <= 0 or reconnect < 0:
        raise DeviceError("serial URL: timeout must be > 0 and reconnect >= 0 seconds")
    rtscts = driver.default_rtscts
    if "rtscts" in query:
        if query["rtscts"] not in ("0", "1"):
            raise DeviceError(f"serial URL: rtscts={query['rtscts']!r} must be 0 or 1")
        rtscts = query["rtscts"] == "1"
    limits = {k: _number(k, query[k], int) for k in ("xmin", "xmax", "ymin", "ymax") if k in query}
    extra = sorted(set(limits) - set(driver.range_keys))
    if extra:
        raise DeviceError(f"serial URL: {extra[0]} does not apply to {protocol} "
                          f"(it takes {', '.join(driver.range_keys)})")
    try:
        driver(limits)  # the driver checks its ranges
    except ValueError as exc:
        raise DeviceError(f"serial URL: {exc}") from None
    return SerialConfig(port, protocol, baud, "baud" in query, timeout, rtscts, reconnect, limits)


class _PortLink:
    """A pyserial port as the ``Link`` the handshakes talk over."""

    def __init__(self, port: serial.Serial) -> None:
        self.port = port

    def write(self, data: bytes) -> None:
        self.port.write(data)
        self.port.flush()

    def read(self, timeout: float) -> bytes:
        deadline = time.monotonic() + timeout
        while True:
            data = self.port.read(self.port.in_waiting or 1)
            if data or time.monotonic() >= deadline:
                return data


def _one_line(exc: BaseException) -> str:
    return " ".join(str(exc).split()) or type(exc).__name__


class SerialTransport:
    """A serial touch controller; see the module docstring for the URL and the threading."""

    def __init__(self, config: SerialConfig, *, settle_s: float = 0.25,
                 read_timeout: float = READ_TIMEOUT_S) -> None:
        self.config = config
        self.settle_s = settle_s
        self.read_timeout = read_timeout
        self.driver = DRIVERS[config.protocol](config.limits)
        self.warnings: list[str] = []
        self._queue: queue.SimpleQueue[Contact | DeviceStatus] = queue.SimpleQueue()
        self._pending: collections.deque[Contact | DeviceStatus] = collections.deque()
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self._port: serial.Serial | None = None
        self._t0 = 0.0

    @classmethod
    def from_url(cls, url: str, **options: float) -> SerialTransport:
        return cls(parse_url(url), **options)

    @property
    def surface(self) -> Surface | None:
        return self.driver.surface

    @property
    def max_contacts(self) -> int | None:
        return self.driver.max_contacts

    @property
    def description(self) -> str:
        return f"{self.driver.description} on {self.config.port}"

    def _open(self) -> serial.Serial:
        cfg = self.config
        try:
            return serial.Serial(cfg.port, cfg.baud, timeout=self.read_timeout, write_timeout=cfg.timeout,
                                 rtscts=cfg.rtscts, exclusive=True)
        except (serial.SerialException, OSError, ValueError) as exc:
            raise DeviceError(f"cannot open {cfg.port}: {_one_line(exc)}") from None

    def _handshake(self, port: serial.Serial) -> None:
        """The protocol's open sequence, once more at the fallback baud if nothing answered."""
        cfg, link = self.config, _PortLink(port)
        answered = self.driver.setup(link, self.settle_s, cfg.timeout)
        fallback = self.driver.fallback_baud
        if not answered and not cfg.baud_given and fallback and fallback != cfg.baud:
            port.baudrate = fallback
            answered = self.driver.setup(link, self.settle_s, cfg.timeout)
            if answered:
                self.warnings.append(f"{cfg.port}: answered at {fallback} baud, not {cfg.baud}")
            else:
                port.baudrate = cfg.baud
        self.warnings += [f"{cfg.port}: {w}" for w in self.driver.warnings]

    def start(self) -> None:
        if self._thread is not None:
            raise RuntimeError("SerialTransport.start() called twice")
        self._t0 = time.monotonic()
        port = self._open()
        try:
            self._handshake(port)
        except serial.SerialTimeoutException:
            port.close()
            hint = " (no CTS from the controller? try rtscts=0)" if self.config.rtscts else ""
            raise DeviceError(f"{self.config.port}: writing the {self.config.protocol} open "
                              f"commands timed out{hint}") from None
        except (serial.SerialException, OSError) as exc:
            port.close()
            raise DeviceError(f"{self.config.port}: {_one_line(exc)} during the "
                              f"{self.config.protocol} handshake") from None
        self._port = port
        self._stop.clear()
        self._thread = threading.Thread(target=self._run, name=f"serial {self.config.port}", daemon=True)
        self._thread.start()

    def _now(self) -> float:
        return time.monotonic() - self._t0

    def _read_until_lost(self, port: serial.Serial) -> None:
        feed, put = self.driver.feed, self._queue.put
        while not self._stop.is_set():
            try:
                data = port.read(port.in_waiting or 1)
            except (serial.SerialException, OSError) as exc:
                t = self._now()
                for contact in self.driver.finish(t):
                    put(contact)
                put(DeviceStatus(t, LOST, f"{self.config.port}: serial port lost ({_one_line(exc)})"))
                return
            if data:
                for contact in feed(data, self._now()):
                    put(contact)

    def _reopen(self) -> serial.Serial | None:
        """Reopen and handshake again, every ``reconnect`` s until it works or ``stop()``."""
        while self.config.reconnect > 0 and not self._stop.wait(self.config.reconnect):
            try:
                port = self._open()
            except DeviceError:
                continue
            try:
                self._handshake(port)
            except (serial.SerialException, OSError):
                port.close()
                continue
            self._queue.put(DeviceStatus(self._now(), BACK, f"{self.description}: back"))
            return port
        return None

    def _run(self) -> None:
        port: serial.Serial | None = self._port
        while port is not None:
            self._read_until_lost(port)
            port.close()
            if self._stop.is_set():
                return
            port = self._port = self._reopen()

    def poll(self, until: float = math.inf) -> list[Contact | DeviceStatus]:
        """Everything queued with ``t <= until``, in time order; later samples wait."""
        if self._thread is None:
            raise RuntimeError("SerialTransport.poll before start()")
        pending, get = self._pending, self._queue.get_nowait
        try:
            while True:
                pending.append(get())
        except queue.Empty:
            pass
        out: list[Contact | DeviceStatus] = []
        while pending and pending[0].t <= until:
            out.append(pending.popleft())
        return out

    @property
    def stats(self) -> dict[str, int]:
        framer = self.driver.framer.stats
        return {"packets": framer.packets, "dropped_bytes": framer.dropped_bytes,
                "bad_packets": framer.bad_packets, "out_of_range": self.driver.decoder.out_of_range}

    def stop(self) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join()
            self._thread = None
        if self._port is not None:
            self._port.close()
            self._port = None
