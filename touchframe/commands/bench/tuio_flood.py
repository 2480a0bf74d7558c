"""``touchframe bench app --tuio-flood PPS``: the explorer's fps with and without a TUIO flood.

The same bench (``bench.app``) runs twice in fresh processes, one after the other (kivy opens
one window per process): once as it is, once with a ``tuio://`` listener on 127.0.0.1 (any free
port) that the window thread polls every tick, as the explorer polls its device, while a child
process (``devices.tuio.encode.Flood``: a tracker would be another machine, so the sender's own
CPU and GIL are not the listener's) floods it with TUIO 1.1 bundles of ten moving cursors at
``PPS`` packets per second, from the first tick until the window closes (at most 60 s; loopback
only).  The replayed log still drives the scene, so both runs draw the same frames and the fps
compare the cost of the flood alone: the reader thread (receive, token bucket, parse, coalesce)
and the per-tick poll.  The contacts polled are counted, not fed to the gestures: ten cursors
scrubbing the scene would change what is drawn.
"""

from __future__ import annotations

import json
import resource
import subprocess
import sys
import time
from typing import Any

from touchframe.instrument import START, TICK, NullObserver

CURSORS = 10
MAX_FLOOD_S = 60.0


class FloodBench(NullObserver):
    """Around ``bench`` (an ``app.AppBench``, told everything): the listener it polls each tick
    and the flood it starts at ``START``."""

    def __init__(self, bench: Any, rate: float) -> None:
        self.bench = bench
        self.rate = rate
        self.listener: Any = None
        self.flood: Any = None
        self.polled = 0
        self.poll_s: list[float] = []
        self._t0 = 0.0
        self._children: Any = None

    def mark(self, name: str, **values: Any) -> None:
        if name == START and self.listener is None:
            from devices.tuio import TuioConfig, TuioTransport
            from devices.tuio.encode import Flood

            self.listener = TuioTransport(TuioConfig())
            self.listener.start(port=0)
            self._t0 = time.perf_counter()
            self._children = resource.getrusage(resource.RUSAGE_CHILDREN)
            self.flood = Flood(self.listener.address, self.rate, MAX_FLOOD_S, CURSORS).start()
        elif name == TICK and self.listener is not None:
            started = time.perf_counter()
            self.polled += len(self.listener.poll())
            self.poll_s.append(time.perf_counter() - started)
        self.bench.mark(name, **values)

    def span(self, name: str) -> Any:
        return self.bench.span(name)

    def finish(self) -> dict[str, Any]:
        if self.listener is None:
            return {}
        sent = self.flood.stop()
        seconds = time.perf_counter() - self._t0
        self.listener.stop()
        after = resource.getrusage(resource.RUSAGE_CHILDREN)
        sender_cpu = (after.ru_utime + after.ru_stime) - (self._children.ru_utime + self._children.ru_stime)
        self.poll_s.sort()
        median = self.poll_s[len(self.poll_s) // 2] if self.poll_s else None
        return {"packets_per_s_asked": self.rate, "sent": sent, "flood_s": round(seconds, 2),
                "packets_per_s_sent": round(sent / seconds) if seconds > 0 else None,
                "stats": self.listener.stats.as_dict(),
                "reader_cpu_s": round(self.listener.reader_cpu_s, 3), "sender_cpu_s": round(sender_cpu, 3),
                "contacts_polled": self.polled,
                "poll_ms_median": round(1000 * median, 3) if median is not None else None,
                "poll_ms_max": round(1000 * self.poll_s[-1], 3) if self.poll_s else None}


def _child(argv: list[str], rate: float) -> dict[str, Any]:
    cmd = [sys.executable, "-m", "touchframe", "bench", "app", "--json", *argv,
           "--tuio-flood-phase", str(rate)]
    result = subprocess.run(cmd, capture_output=True, text=True, timeout=600)
    lines = result.stdout.strip().splitlines()
    if result.returncode != 0 or not lines:
        tail = (result.stderr.strip().splitlines() or ["no output"])[-1]
        return {"rc": result.returncode or 1, "error": tail}
    return json.loads(lines[-1])


def compare(argv: list[str], rate: float) -> dict[str, Any]:
    """Both runs, baseline first, and the fps ratio (flooded / baseline)."""
    baseline = _child(argv, 0.0)
    flooded = _child(argv, rate)
    base_fps, flood_fps = baseline.get("fps_median"), flooded.get("fps_median")
    return {"rc": max(baseline.get("rc", 1), flooded.get("rc", 1)),
            "baseline": baseline, "flood": flooded,
            "fps_ratio": round(flood_fps / base_fps, 3) if base_fps and flood_fps else None}
