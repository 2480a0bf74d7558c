"""Tracker-side TUIO bundles (python-osc builders) and a bounded loopback sender.

The bundles are what a TUIO 1.1 cursor tracker (``source``, ``alive``, ``set``, ``fseq``) or a
TUIO 2.0 pointer tracker (``frm``, ``ptr``, ``alv``) puts in one UDP datagram, so the tests and
the flood bench send real packets through a real socket. ``send_paced`` refuses any destination
but the loopback address and ends by itself: a test or bench must never spray a network.
"""

from __future__ import annotations

import contextlib
import ipaddress
import socket
import threading
import time
from collections.abc import Iterable, Sequence
from typing import Any

from pythonosc.osc_bundle_builder import IMMEDIATELY, OscBundleBuilder
from pythonosc.osc_message_builder import OscMessageBuilder

Point = tuple[int, float, float]
"""(session id, x, y), x and y normalized."""


def message(address: str, *args: Any) -> Any:
    builder = OscMessageBuilder(address=address)
    for arg in args:
        builder.add_arg(arg)
    return builder.build()


def bundle(messages: Iterable[Any]) -> bytes:
    builder = OscBundleBuilder(IMMEDIATELY)
    for item in messages:
        builder.add_content(item)
    return builder.build().dgram


def cur_bundle(fseq: int, points: Sequence[Point], alive: Iterable[int] | None = None,
               source: str = "touchframe-test@127.0.0.1") -> bytes:
    """TUIO 1.1 ``/tuio/2Dcur``: ``alive`` defaults to the ids of ``points``."""
    ids = [p[0] for p in points] if alive is None else list(alive)
    return bundle([message("/tuio/2Dcur", "source", source),
                   message("/tuio/2Dcur", "alive", *ids),
                   *(message("/tuio/2Dcur", "set", sid, float(x), float(y), 0.0, 0.0, 0.0)
                     for sid, x, y in points),
                   message("/tuio/2Dcur", "fseq", fseq)])


def ptr_bundle(frame: int, points: Sequence[Point], user: int = 0, alive: Iterable[int] | None = None,
               source: str = "touchframe-test") -> bytes:
    """TUIO 2.0 ``/tuio2/ptr`` by ``user`` (0 = unknown; the upper 16 bits of ``tu_id``), type 0."""
    ids = [p[0] for p in points] if alive is None else list(alive)
    return bundle([message("/tuio2/frm", frame, 0, source),
                   *(message("/tuio2/ptr", sid, user << 16, 0, float(x), float(y), 0.0, 0.0, 0.0, 0.0)
                     for sid, x, y in points),
                   message("/tuio2/alv", *ids)])


def loopback_socket(source: str = "127.0.0.1") -> socket.socket:
    """A UDP socket bound to a loopback address (any of 127.0.0.0/8: a second sender)."""
    if not ipaddress.ip_address(source).is_loopback:
        raise ValueError(f"send from the loopback address only, not {source}")
    sock = socket.socket(socket.AF_INET6 if ":" in source else socket.AF_INET, socket.SOCK_DGRAM)
    sock.bind((source, 0))
    return sock


def send_paced(sock: socket.socket, to: tuple[str, int], packets: Sequence[bytes], rate: float,
               seconds: float, stop: threading.Event | None = None) -> int:
    """Send ``packets`` round-robin at ``rate`` per second for ``seconds`` (both bounded) to the
    loopback address ``to``; returns how many were sent.  Paced in batches of a millisecond's
    worth, so the sender does not become the CPU hog it is meant to simulate."""
    if not ipaddress.ip_address(to[0]).is_loopback:
        raise ValueError(f"send to the loopback address only, not {to[0]}")
    if not (0 < rate <= 1_000_000 and 0 < seconds <= 60):
        raise ValueError("rate must be in (0, 1e6] packets/s and seconds in (0, 60]")
    total, tried, sent, start = int(rate * seconds), 0, 0, time.perf_counter()
    while tried < total and not (stop is not None and stop.is_set()):
        due = min(total, int((time.perf_counter() - start) * rate) + 1)
        while tried < due:
            # a full socket buffer (ENOBUFS) loses that packet, as a wire would
            with contextlib.suppress(OSError):
                sock.sendto(packets[tried % len(packets)], to)
                sent += 1
            tried += 1
        if time.perf_counter() - start > seconds + 1.0:
            break
        time.sleep(0.001)
    return sent


class Flood:
    """``send_paced`` on its own thread, from a fresh loopback socket; ``join()`` -> sent count."""

    def __init__(self, to: tuple[str, int], packets: Sequence[bytes], rate: float, seconds: float) -> None:
        self.sent = 0
        self._stop = threading.Event()
        self._sock = loopback_socket()
        self._thread = threading.Thread(target=self._run, args=(to, packets, rate, seconds),
                                        name="tuio flood", daemon=True)

    def _run(self, to: tuple[str, int], packets: Sequence[bytes], rate: float, seconds: float) -> None:
        try:
            self.sent = send_paced(self._sock, to, packets, rate, seconds, self._stop)
        finally:
            self._sock.close()

    def start(self) -> Flood:
        self._thread.start()
        return self

    def stop(self) -> int:
        self._stop.set()
        return self.join()

    def join(self, timeout: float = 70.0) -> int:
        self._thread.join(timeout)
        return self.sent
