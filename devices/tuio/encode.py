"""Tracker-side TUIO bundles (python-osc builders) and a bounded loopback sender.

The bundles are what a TUIO 1.1 cursor tracker (``source``, ``alive``, ``set``, ``fseq``) or a
TUIO 2.0 pointer tracker (``frm``, ``ptr``, ``alv``) puts in one UDP datagram, so the tests and
the flood bench send real packets through a real socket. ``send_paced`` refuses any destination
but the loopback address and ends by itself: a test or bench must never spray a network.
"""

from __future__ import annotations

import contextlib
import os
import signal
import socket
import subprocess
import sys
import threading
import time
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any

from pythonosc.osc_bundle_builder import IMMEDIATELY, OscBundleBuilder
from pythonosc.osc_message_builder import OscMessageBuilder

from devices.tuio.transport import is_loopback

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
    if not is_loopback(source):
        raise ValueError(f"send from the loopback address only, not {source}")
    sock = socket.socket(socket.AF_INET6 if ":" in source else socket.AF_INET, socket.SOCK_DGRAM)
    sock.bind((source, 0))
    return sock


def send_paced(sock: socket.socket, to: tuple[str, int], packets: Sequence[bytes], rate: float,
               seconds: float, stop: threading.Event | None = None) -> int:
    """Send ``packets`` round-robin at ``rate`` per second for ``seconds`` (both bounded) to the
    loopback address ``to``; returns how many were sent.  Paced in batches of a millisecond's
    worth, so the sender does not become the CPU hog it is meant to simulate."""
    if not is_loopback(to[0]):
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
    """``send_paced`` in a child process (``python -m devices.tuio.encode``), so the flood's own
    CPU and GIL are not the listener's, as a tracker on another machine would be; ``join()`` and
    ``stop()`` return how many packets it sent.  The child ends by itself after ``seconds``."""

    def __init__(self, to: tuple[str, int], rate: float, seconds: float, cursors: int = 10) -> None:
        if not is_loopback(to[0]):
            raise ValueError(f"send to the loopback address only, not {to[0]}")
        self.args = [sys.executable, "-m", "devices.tuio.encode", to[0], str(to[1]), str(rate),
                     str(seconds), str(cursors)]
        self.sent = 0
        self._proc: subprocess.Popen[str] | None = None

    def start(self) -> Flood:
        root = str(Path(__file__).resolve().parents[2])
        env = dict(os.environ, PYTHONPATH=os.pathsep.join(
            p for p in (root, os.environ.get("PYTHONPATH", "")) if p))
        self._proc = subprocess.Popen(self.args, stdout=subprocess.PIPE, text=True, env=env)
        return self

    def stop(self) -> int:
        if self._proc is not None and self._proc.poll() is None:
            self._proc.send_signal(signal.SIGTERM)
        return self.join()

    def join(self, timeout: float = 70.0) -> int:
        if self._proc is not None:
            out, _ = self._proc.communicate(timeout=timeout)
            self.sent = int(out.strip() or 0)
            self._proc = None
        return self.sent


def sweep(count: int, cursors: int) -> list[bytes]:
    """``count`` TUIO 1.1 bundles of ``cursors`` cursors sweeping across the surface, fseq 1, 2, …"""
    return [cur_bundle(i + 1, [(c + 1, (i % 100) / 100, (c + 0.5) / cursors) for c in range(cursors)])
            for i in range(count)]


def main(argv: list[str]) -> int:
    """``python -m devices.tuio.encode HOST PORT RATE SECONDS CURSORS``: flood, print the count."""
    host, port, rate, seconds, cursors = argv
    stop = threading.Event()
    signal.signal(signal.SIGTERM, lambda *_: stop.set())
    with loopback_socket() as sock:
        packets = sweep(500, int(cursors))
        sent = send_paced(sock, (host, int(port)), packets, float(rate), float(seconds), stop)
    print(sent, flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
