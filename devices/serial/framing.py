"""What every serial protocol here shares: framer counters, the link a handshake talks over.

A serial line is a byte stream with no message boundaries: a read may return half a
packet, two and a half packets, or line noise (a cable plugged in mid-packet, a wrong baud
rate, a controller that boots chatty).  Each protocol module therefore has a *framer*, a
pure object that is fed whatever bytes arrived (``feed(bytes) -> list[packet]``), keeps
the incomplete tail for the next call, skips bytes until it sees a valid start of packet,
and counts what it threw away in a ``FramerStats``.  Framers never raise and never loop
without consuming input, so arbitrary bytes cannot hang or crash the reader thread (the
hypothesis fuzz tests in ``tests/test_serial_fuzz.py`` hold them to that).

The transport (``devices.serial.transport``) owns the port; framers, decoders and the
open-time handshakes only see bytes, which is what lets the tests run them on exact byte
strings as well as over a real pseudo-terminal.
"""

from __future__ import annotations

import collections
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Protocol


@dataclass(slots=True)
class FramerStats:
    """Counters a framer keeps so a flaky cable shows up as numbers, not silence."""

    packets: int = 0
    """Complete packets returned."""
    dropped_bytes: int = 0
    """Bytes discarded: garbage before a sync byte, truncated or bad-checksum packets."""
    bad_packets: int = 0
    """Packets discarded after their sync byte was seen: truncated, or a checksum mismatch."""


class Link(Protocol):
    """The two things an open-time handshake needs from a port (pyserial, or a test fake)."""

    def write(self, data: bytes) -> None: ...

    def read(self, timeout: float) -> bytes:
        """Whatever arrives within ``timeout`` seconds (``b""`` if nothing does)."""


class Replies:
    """Packets read during a handshake, waited for one kind at a time, in arrival order.

    Packets before the wanted one are discarded (the controller has been told to stop
    streaming, so they are stale reports); packets after it stay for the next ``wait``, so
    a reply and its acknowledgement that arrive in the same read are both seen.
    """

    def __init__(self, link: Link, feed: Callable[[bytes], list]) -> None:
        self.link = link
        self.feed = feed
        self.pending: collections.deque = collections.deque()

    def wait(self, want: Callable[[object], bool], timeout: float) -> object | None:
        """The first packet for which ``want`` holds, within ``timeout`` s; else None."""
        deadline = time.monotonic() + timeout
        while True:
            while self.pending:
                packet = self.pending.popleft()
                if want(packet):
                    return packet
            left = deadline - time.monotonic()
            if left <= 0:
                return None
            self.pending.extend(self.feed(self.link.read(left)))


def drain(link: Link, seconds: float) -> int:
    """Read and discard for ``seconds`` (the settle time after a stop command); bytes dropped."""
    deadline = time.monotonic() + seconds
    dropped = 0
    while (left := deadline - time.monotonic()) > 0:
        dropped += len(link.read(left))
    return dropped


def clamp01(value: float) -> float:
    return 0.0 if value < 0.0 else 1.0 if value > 1.0 else value
