"""Stage 3: retain-touch debounce, and tap / double-tap detection.

Both answer the same question about a lift: is it the end of a touch, or a glitch inside a
gesture?  So they live in one stage and share one rule.

**Retain-touch.**  A finger dragging across a wall often loses contact for a few frames.
When a touch lifts, its ``up`` is held back; a new touch within ``retain_mm`` of the lift
point before the hold expires continues the *same* touch (same id, a ``move``), and the
gesture never notices.  When the hold expires, the ``up`` is emitted (stamped at the expiry:
that is the latency a real release pays)::

    raw     ────────┐  40 ms ┌────────        ──► one touch, no up/down
    out     ─────────────────────────

    raw     ────────┐                         ──► up at t_lift + retain_s
    out     ────────────────┐

**Taps.**  A double tap *is* a lift followed by a touch at the same place, so retain-touch
alone would swallow it.  They are told apart by what came before the lift: retain-touch only
holds a touch that was part of a gesture — down longer than ``tap_max_s`` or moved more than
``tap_max_mm``.  A *tap-like* touch (short and still) is held only ``tap_gap_s`` (30 ms, less
than any human lift-and-retouch, so only device renumbering glitches are merged), then it
ends and, if no other finger was down meanwhile, it is a ``tap``.  Any other touch ending in
between (a swipe) forgets the first tap.  A second tap that starts
within ``double_tap_gap_s`` of the first one's lift and within ``double_tap_mm`` of it is a
``double_tap`` (emitted at its release, instead of a second ``tap``)::

    raw     ─┐ 80 ms ┌─        tap-like (120 ms, still)
    out     ──┐      ┌──┐ + double_tap       the 80 ms gap is NOT retained

A touch that comes down *away* from every held lift while no finger is down ends the held
touches at once: the user has moved on, and a held touch would make the new one look like a
second finger.

The cost: an accidental lift during the first ``tap_max_s`` of a touch that has not moved
yet is not absorbed; the touch restarts at the same place, which no gesture minds (nothing
has happened yet).
"""

from __future__ import annotations

import math
from typing import NamedTuple

from touchframe.events import DOUBLE_TAP, DOWN, MOVE, TAP, UP, TouchEvent, record
from touchframe.settings import Thresholds


class _Track:
    """What the tap rule needs to know about a touch: when and where it started, how far it
    has been from there (``travel``, mm) and whether it was the only finger down (``solo``)."""

    __slots__ = ("solo", "t0", "travel", "x0", "y0")

    def __init__(self, t0: float, x: float, y: float, solo: bool) -> None:
        self.t0 = t0
        self.x0 = x
        self.y0 = y
        self.travel = 0.0
        self.solo = solo


class _Held(NamedTuple):
    """A lift whose ``up`` is held back until ``deadline``, in case the touch comes back."""

    deadline: float
    t_lift: float
    x: float
    y: float
    """Where the finger lifted: a new touch near here continues the track."""
    track: _Track
    tap_like: bool
    """Held only ``tap_gap_s`` (a tap), not ``retain_s`` (part of a gesture)."""


class Retain:
    def __init__(self, th: Thresholds, per_person: bool = False) -> None:
        """``per_person``: several people share the wall, so a tap or a double tap is one
        person's: only touches within ``reach_mm`` (where they went down) make it no tap."""
        s = th.settings
        self.reach_mm = s.reach_mm if per_person else math.inf
        self.th = th
        self.w = th.width_mm
        self.h = th.height_mm
        self.s = s
        self.active: dict[int, _Track] = {}
        self.alias: dict[int, int] = {}
        self.held: dict[int, _Held] = {}  # by track id
        self.next_deadline = math.inf
        self.last_tap: tuple[float, float, float] | None = None  # (t_lift, x, y)
        self.retained = 0

    def reset(self) -> None:
        self.active.clear()
        self.alias.clear()
        self.held.clear()
        self.next_deadline = math.inf
        self.last_tap = None

    def _is_tap_like(self, track: _Track, t_lift: float) -> bool:
        return t_lift - track.t0 <= self.s.tap_max_s and track.travel <= self.s.tap_max_mm

    def _expire(self, t: float, out: list[TouchEvent], everything: bool = False) -> None:
        """Emit the ups whose hold ended by ``t`` (all of them if ``everything``: stamped at
        ``t`` when their hold had not ended yet)."""
        for ident, (deadline, t_lift, x, y, track, tap_like) in sorted(
            self.held.items(), key=lambda kv: kv[1].deadline
        ):
            if deadline > t and not everything:
                break
            stamp = min(deadline, t)
            del self.held[ident]
            out.append(record(TouchEvent, (stamp, ident, UP, x, y)))
            if not (tap_like and track.solo and not self._near(x, y)):
                last = self.last_tap
                if last is not None and self._within_reach(x, y, last[1], last[2]):
                    self.last_tap = None  # a swipe between two taps: no double tap
                continue
            last = self.last_tap
            if (last is not None and track.t0 - last[0] <= self.s.double_tap_gap_s
                    and math.hypot((x - last[1]) * self.w, (y - last[2]) * self.h)
                    <= self.s.double_tap_mm):
                out.append(record(TouchEvent, (stamp, ident, DOUBLE_TAP, x, y)))
                self.last_tap = None
            else:
                out.append(record(TouchEvent, (stamp, ident, TAP, x, y)))
                self.last_tap = (t_lift, x, y)
        self.next_deadline = min((h.deadline for h in self.held.values()), default=math.inf)

    def _within_reach(self, x0: float, y0: float, x1: float, y1: float) -> bool:
        if self.reach_mm == math.inf:
            return True
        return self.th.distance_mm(x0, y0, x1, y1) <= self.reach_mm

    def _near(self, x: float, y: float) -> list[_Track]:
        """The touches down that may be the same person's as one at (x, y): all of them,
        unless several people share the wall."""
        if self.reach_mm == math.inf:
            return list(self.active.values())
        return [a for a in self.active.values() if self._within_reach(x, y, a.x0, a.y0)]

    def _continue_held(self, e: TouchEvent) -> int | None:
        """The id of a held lift that this new touch continues, if any (nearest wins)."""
        best, best_d = None, self.s.retain_mm
        for ident, h in self.held.items():
            d = math.hypot((e.x - h.x) * self.w, (e.y - h.y) * self.h)
            if d <= best_d:
                best, best_d = ident, d
        return best

    def feed(self, events: list[TouchEvent], t: float) -> list[TouchEvent]:
        if len(events) == 1 and t < self.next_deadline:  # most samples: a drag's move
            te, eid, kind, x, y = events[0]
            if kind == MOVE and te < self.next_deadline and eid not in self.alias:
                track = self.active.get(eid)
                if track is not None:  # nothing held, no alias: passed on as it is
                    if track.travel <= self.s.tap_max_mm:  # still a tap, if it stops here
                        travel = math.hypot((x - track.x0) * self.w, (y - track.y0) * self.h)
                        track.travel = travel if travel > track.travel else track.travel
                    return events
        out: list[TouchEvent] = []
        tap_max_mm = self.s.tap_max_mm
        for e in events:
            te, eid, kind, x, y = e  # one unpack: cheaper than reading the fields by name
            if te >= self.next_deadline:
                self._expire(te, out)
            if kind == MOVE:
                ident = self.alias.get(eid, eid)
                track = self.active.get(ident)
                if track is None:
                    continue
                if track.travel <= tap_max_mm:  # past it, the touch is no tap whatever follows
                    d = math.hypot((x - track.x0) * self.w, (y - track.y0) * self.h)
                    if d > track.travel:
                        track.travel = d
                out.append(e if ident == eid else record(TouchEvent, (te, ident, MOVE, x, y)))
            elif kind == DOWN:
                held = self._continue_held(e) if self.held else None
                if held is not None:
                    track = self.held.pop(held).track
                    self.next_deadline = min((h.deadline for h in self.held.values()),
                                             default=math.inf)
                    self.alias[eid] = held
                    self.active[held] = track
                    self.retained += 1
                    out.append(record(TouchEvent, (te, held, MOVE, x, y)))
                    continue
                if self.held and not self.active:
                    # Nothing is down and this touch continues no held lift: the held ones
                    # really ended.  Say so now, so the new touch starts a one-touch gesture
                    # instead of looking like a second finger for the rest of the hold.
                    self._expire(te, out, everything=True)
                near = self._near(x, y)
                solo = not near
                for other in near:
                    other.solo = False
                self.active[eid] = _Track(te, x, y, solo)
                out.append(e)
            elif kind == UP:
                ident = self.alias.pop(eid, eid)
                track = self.active.pop(ident, None)
                if track is None:
                    continue
                tap_like = self._is_tap_like(track, te)
                hold = self.s.tap_gap_s if tap_like else self.s.retain_s
                deadline = te + hold
                self.held[ident] = _Held(deadline, te, x, y, track, tap_like)
                self.next_deadline = min(self.next_deadline, deadline)
            else:
                out.append(e)
        if t >= self.next_deadline:
            self._expire(t, out)
        return out
