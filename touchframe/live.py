"""Drive a replay ``Session`` from a live transport: the app's (and ``record``'s) input loop.

A transport (``devices.base.Transport``) is polled, never waited on; every sample goes to
the session in time order, and between samples the session is ticked with the current time
so that held lifts and taps expire even when the device is silent (a released finger sends
nothing more).  When the device is lost, the session is cancelled (the gesture machine
returns to Idle) and one line says so; when it comes back, one line says that too, and the
loop just carries on.  The loop ends after ``until`` seconds, or when the source is finished
(a replayed log), and then stops the transport.

This module belongs to the core, which must not import devices: the transport is duck-typed,
and a status is recognized by its ``kind`` field (``lost`` / ``back``; a ``Contact`` has a
``type`` instead).  The clock and the sleep are injectable, so tests run a whole session in
fake time without sleeping.
"""

from __future__ import annotations

import math
import sys
import time
from collections.abc import Callable, Iterator
from contextlib import closing
from dataclasses import dataclass
from typing import Any

from touchframe.events import Contact
from touchframe.replay import Session

SETTLE_S = 10.0
"""When a recording is over, tick this far past its last sample (as ``Session.feed`` does)."""


def print_status(line: str) -> None:
    print(line, file=sys.stderr, flush=True)


@dataclass
class LiveResult:
    """What a live run saw: for the one-line summaries of the commands built on it."""

    samples: int = 0
    lost: int = 0
    back: int = 0
    elapsed: float = 0.0
    """Seconds of source time the run covered (since ``start()``)."""
    finished: bool = False
    """The source ran out (a replayed log): nothing more will come."""


def is_status(item: Any) -> bool:
    return getattr(item, "kind", None) in ("lost", "back")


def status_line(item: Any) -> str:
    message = getattr(item, "message", "") or ""
    if item.kind == "lost":
        return f"touchframe: device lost at {item.t:.2f} s ({message}); active touches cancelled"
    return f"touchframe: device back at {item.t:.2f} s ({message})"


def pump(transport: Any, until: float | None = None, clock: Callable[[], float] = time.monotonic,
         idle_tick: float = 0.01, sleep: Callable[[float], None] = time.sleep,
         result: LiveResult | None = None) -> Iterator[tuple[float, list[Any]]]:
    """Start ``transport`` and yield ``(now, batch)`` until ``until`` seconds or the end.

    ``now`` is seconds since start; ``batch`` the samples and statuses of one poll (maybe
    empty).  The transport is stopped when the generator ends, is closed, or raises
    (Ctrl-C included), so no reader thread outlives its loop.
    """
    result = result if result is not None else LiveResult()
    transport.start()
    t0 = clock()
    try:
        while True:
            now = clock() - t0
            end = until is not None and now >= until
            batch = transport.poll(until if end else now)
            result.elapsed = until if end else now
            yield result.elapsed, batch
            result.finished = bool(getattr(transport, "finished", False))
            if end or result.finished:
                return
            if not batch:
                sleep(idle_tick)
    finally:
        transport.stop()


def run_live(transport: Any, session: Session, until: float | None = None,
             on_status: Callable[[str], None] = print_status,
             clock: Callable[[], float] = time.monotonic, idle_tick: float = 0.01,
             sleep: Callable[[float], None] = time.sleep,
             on_contact: Callable[[Contact], None] | None = None) -> LiveResult:
    """Feed ``session`` from ``transport`` until ``until`` seconds, or until the source ends.

    ``on_contact`` sees every sample as it goes to the session (a recorder, an overlay).
    A lost device is reported once, however often the transport repeats it, until it is back.
    """
    result = LiveResult()
    connected = True
    last_t = 0.0
    with closing(pump(transport, until, clock, idle_tick, sleep, result)) as batches:
        for now, batch in batches:
            for item in batch:
                if is_status(item):
                    if item.kind == "lost" and connected:
                        connected = False
                        result.lost += 1
                        session.cancel(item.t)
                        on_status(status_line(item))
                    elif item.kind == "back" and not connected:
                        connected = True
                        result.back += 1
                        on_status(status_line(item))
                    continue
                result.samples += 1
                last_t = item.t
                session.push(item)
                if on_contact is not None:
                    on_contact(item)
            session.tick(now)
    if result.finished and math.isfinite(last_t):
        session.tick(max(last_t, result.elapsed) + SETTLE_S)  # the log is over: let holds expire
    return result
