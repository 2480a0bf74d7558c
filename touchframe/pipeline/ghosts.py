"""Stage 2: drop ghost contacts.

Camera-based boards (the SMART Board's DViT) triangulate two fingers from two cameras, which
also admits the two *other* intersections of the sight lines: ghosts.  They show up as extra
contacts, or as short-lived second contacts.  Two rules, each cheap:

* more than ``max_contacts`` at once: the extra one is a ghost (dropped with all its samples);
* a contact that appears while another is down is held back for ``ghost_s``; if it lifts
  before that, it was a ghost::

      touch A ──────────────────────────
      ghost      ┌─┐ (20 ms)              dropped
      finger B        ┌──── ... ──        announced ghost_s after its down, at its
                      └ down at t0          first position, then a move to the current one

The first touch is never held (a single touch cannot have a ghost), so one-finger gestures
have no added latency.  A re-touch where a finger lifted less than ``retain_s`` ago is not
held either: it is the retain stage's accidental-lift case and must reach it in time.
"""

from __future__ import annotations

import math

from touchframe.events import DOWN, MOVE, UP, TouchEvent, record
from touchframe.settings import Thresholds


class Ghosts:
    def __init__(self, th: Thresholds, max_contacts: int | None = None) -> None:
        s = th.settings
        self.w = th.width_mm
        self.h = th.height_mm
        self.ghost_s = s.ghost_s
        self.retain_s = s.retain_s
        self.retain_mm = s.retain_mm
        self.max_contacts = max_contacts if max_contacts is not None else s.max_contacts
        self.active: set[int] = set()
        self.pending: dict[int, list[float]] = {}  # id -> [deadline, x0, y0, x, y]
        self.ghosted: set[int] = set()
        self.lifts: list[tuple[float, float, float]] = []  # (t, x, y) of recent lifts
        self.next_deadline = math.inf
        self.ghosts = 0

    def reset(self) -> None:
        self.active.clear()
        self.pending.clear()
        self.ghosted.clear()
        self.lifts.clear()
        self.next_deadline = math.inf

    def _release(self, t: float, out: list[TouchEvent]) -> None:
        for ident, (deadline, x0, y0, x, y) in sorted(self.pending.items(), key=lambda kv: kv[1][0]):
            if deadline > t:
                break
            del self.pending[ident]
            self.active.add(ident)
            out.append(record(TouchEvent, (deadline, ident, DOWN, x0, y0)))
            if (x, y) != (x0, y0):
                out.append(record(TouchEvent, (deadline, ident, MOVE, x, y)))
        self.next_deadline = min((p[0] for p in self.pending.values()), default=math.inf)

    def _near_recent_lift(self, t: float, x: float, y: float) -> bool:
        self.lifts = [lift for lift in self.lifts if t - lift[0] < self.retain_s]
        return any(math.hypot((x - lx) * self.w, (y - ly) * self.h) <= self.retain_mm
                   for _, lx, ly in self.lifts)

    def feed(self, events: list[TouchEvent], t: float) -> list[TouchEvent]:
        if len(events) == 1 and t < self.next_deadline:  # most samples: one finger's move
            _, ident, kind, _, _ = events[0]
            if kind == MOVE and ident in self.active:
                return events  # passed on as it is (the lists are never changed)
        out: list[TouchEvent] = []
        for e in events:
            if e.t >= self.next_deadline:
                self._release(e.t, out)
            ident = e.id
            kind = e.type
            if kind == MOVE:
                if ident in self.active:
                    out.append(e)
                elif ident in self.pending:
                    p = self.pending[ident]
                    p[3] = e.x
                    p[4] = e.y
            elif kind == DOWN:
                count = len(self.active) + len(self.pending)
                if count and self.ghost_s > 0 and self._near_recent_lift(e.t, e.x, e.y):
                    # A finger coming back where one just lifted is real, even when a ghost
                    # took its slot meanwhile: the newest pending contacts give way.
                    while self.pending and count >= self.max_contacts:
                        del self.pending[max(self.pending, key=lambda i: self.pending[i][0])]
                        self.ghosts += 1
                        count -= 1
                    self.next_deadline = min((p[0] for p in self.pending.values()),
                                             default=math.inf)
                    self.active.add(ident)
                    out.append(e)
                elif count >= self.max_contacts:
                    self.ghosted.add(ident)
                    self.ghosts += 1
                elif count == 0 or self.ghost_s <= 0:
                    self.active.add(ident)
                    out.append(e)
                else:
                    deadline = e.t + self.ghost_s
                    self.pending[ident] = [deadline, e.x, e.y, e.x, e.y]
                    self.next_deadline = min(self.next_deadline, deadline)
            elif kind == UP:
                if ident in self.active:
                    self.active.discard(ident)
                    self.lifts.append((e.t, e.x, e.y))
                    out.append(e)
                elif ident in self.pending:
                    del self.pending[ident]
                    self.next_deadline = min((p[0] for p in self.pending.values()),
                                             default=math.inf)
                    self.ghosts += 1
                else:
                    self.ghosted.discard(ident)
            else:
                out.append(e)
        if t >= self.next_deadline:
            self._release(t, out)
        return out
