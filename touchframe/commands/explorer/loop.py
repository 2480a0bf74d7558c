"""The explorer's scheduling, without kivy or GL: what the scene is at a given time.

Why a module of its own: the window, the headless replay and ``bench app`` must all show the
same thing for the same recording and time, and that is only testable when the logic takes
its clock as an argument. So the window's Clock callback is three lines: ``clock.now(wall)``
-> ``driver.advance(t)`` -> ``driver.snapshot(t)``; the render thread draws the snapshot.

Frame-accurate replay: ``advance(t)`` feeds every sample with ``sample.t <= t`` and ticks the
session at ``t`` (held lifts and taps expire exactly as they would have live), so the snapshot
of a frame is the scene at the frame's replay time, whatever the frame rate or ``--speed``.
The render thread may be slower than the clock; it then skips snapshots (it always draws the
newest), but never shows a state out of order or from another time than the one stamped on it.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from typing import Any

from touchframe.events import Contact
from touchframe.gestures.overlay import Overlay
from touchframe.live import SETTLE_S, is_status, status_line
from touchframe.replay import Session
from touchframe.scene import Scene


@dataclass
class ReplayClock:
    """Wall seconds -> source seconds: ``speed`` source seconds per wall second, from ``start``.

    ``pause`` / ``resume`` keep the source time continuous (a paused replay resumes where it
    stopped, not where the wall clock would put it)."""

    speed: float = 1.0
    start: float = 0.0
    offset: float = 0.0
    paused_at: float | None = None

    def __post_init__(self) -> None:
        if not (math.isfinite(self.speed) and self.speed > 0):
            raise ValueError(f"speed must be a positive number, got {self.speed}")

    def now(self, wall: float) -> float:
        if self.paused_at is not None:
            wall = self.paused_at
        return self.offset + (wall - self.start) * self.speed

    def pause(self, wall: float) -> None:
        if self.paused_at is None:
            self.paused_at = wall

    def resume(self, wall: float) -> None:
        if self.paused_at is not None:
            self.offset = self.now(wall)
            self.start, self.paused_at = wall, None


@dataclass(frozen=True)
class Snapshot:
    """What one frame shows: the scene and the gesture hints at source time ``t``.

    ``seq`` grows by one for each change of the scene or the overlay, so a renderer can skip
    a frame identical to the last one; ``input_t`` is the time of the newest sample behind it
    (the latency benchmark measures from there)."""

    t: float
    seq: int
    scene: Scene
    overlay: Overlay
    state: str
    input_t: float | None = None


@dataclass
class Driver:
    """Feeds a ``Session`` from a transport (polled up to a time) and from pushed contacts.

    ``on_contact`` sees every sample that reaches the session (the recorder); ``on_status``
    gets the one-line reports of a lost / returning device (the window shows them)."""

    session: Session
    transport: Any = None
    on_contact: Callable[[Contact], None] | None = None
    on_status: Callable[[str], None] | None = None
    seq: int = 0
    samples: int = 0
    connected: bool = True
    last_input_t: float | None = None
    settled: bool = False
    _last: tuple[Any, Any] | None = field(default=None, repr=False)

    def start(self) -> None:
        if self.transport is not None:
            self.transport.start()

    def stop(self) -> None:
        if self.transport is not None:
            self.transport.stop()

    @property
    def finished(self) -> bool:
        """The source is a log and every sample of it has been fed (live devices never finish)."""
        return bool(getattr(self.transport, "finished", False))

    def push(self, contacts: Iterable[Contact]) -> None:
        """Samples from the window (mouse emulation), already in time order."""
        for c in contacts:
            self._feed(c)

    def advance(self, t: float) -> None:
        """Everything up to source time ``t``: poll the transport, then tick the session."""
        if self.transport is not None and not self.settled:
            for item in self.transport.poll(t):
                if is_status(item):
                    self._status(item)
                else:
                    self._feed(item)
        self.session.tick(t)
        if self.finished and not self.settled and self.last_input_t is not None \
                and t >= self.last_input_t + SETTLE_S:
            self.settled = True

    def settle(self) -> None:
        """The log is over: let every hold expire (as ``Session.feed`` does at its end)."""
        last = self.last_input_t if self.last_input_t is not None else 0.0
        self.session.tick(last + SETTLE_S)
        self.settled = True

    def snapshot(self, t: float) -> Snapshot:
        scene = self.session.scene
        overlay = self.session.overlay()
        if self._last is None or self._last[0] is not scene or self._last[1] != overlay:
            self.seq += 1
            self._last = (scene, overlay)
        return Snapshot(t, self.seq, scene, overlay, self.session.state, self.last_input_t)

    def _feed(self, c: Contact) -> None:
        self.samples += 1
        self.last_input_t = c.t
        self.session.push(c)
        if self.on_contact is not None:
            self.on_contact(c)

    def _status(self, item: Any) -> None:
        if item.kind == "lost" and self.connected:
            self.connected = False
            self.session.cancel(item.t)
        elif item.kind == "back" and not self.connected:
            self.connected = True
        else:
            return
        if self.on_status is not None:
            self.on_status(status_line(item))


# -- key moments ------------------------------------------------------------------------------

SHOWN_STATES = ("Translate", "Zoom", "BoxPlace", "BoxDrag", "PlaneDrag", "Trackball", "RotateZ")
"""Gestures worth a frame in the headless replay, in the order they are preferred."""


def key_moments(transitions: list[tuple[float, str]], end: float, count: int = 5) -> list[tuple[float, str]]:
    """Up to ``count`` (time, state) pairs: the midpoint of the first long enough stretch of each
    state in ``SHOWN_STATES`` (a 0.1 s tap of Trackball shows nothing), in time order.

    ``transitions`` are (t, state entered) in time order; ``end`` closes the last stretch."""
    stretches: dict[str, tuple[float, float]] = {}
    for i, (t, state) in enumerate(transitions):
        until = transitions[i + 1][0] if i + 1 < len(transitions) else end
        if state in SHOWN_STATES and state not in stretches and until - t >= 0.25:
            stretches[state] = (t, until)
    chosen = [s for s in SHOWN_STATES if s in stretches][:count]
    # the end of a stretch shows the gesture's full effect while its hints are still drawn
    moments = [(stretches[s][0] + 0.8 * (stretches[s][1] - stretches[s][0]), s) for s in chosen]
    return sorted(moments)
