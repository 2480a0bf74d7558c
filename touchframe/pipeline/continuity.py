"""Stage 1: device contact ids -> stable track ids.

Devices number contacts their own way.  This stage gives every touch a fresh track id and
keeps it through the device's quirks:

* ID swap (two-camera boards): id 1 suddenly reports where id 2 was and vice versa.
  A sample that jumps more than ``swap_mm`` from its track, landing within ``swap_mm / 2``
  of another track (and closer to it than to its own), swaps the two device ids::

      device ids   id1: A1──A2──B3      id2: B1──B2──A3   (ids swapped at frame 3)
      tracks       T1:  A1──A2──A3      T2:  B1──B2──B3   (what the pipeline emits)

* a ``move`` for an unknown id is an implicit ``down``; a ``down`` for an id already down
  (a lost ``up``) is a ``move``; an ``up`` for an unknown id is dropped.
* an ``up`` away from the last sample is preceded by a ``move`` there (the lift point is
  where the finger last was);
* positions are clamped to [0, 1]; non-finite samples are dropped and counted.

Renumbering *with a gap* (up of id 1, down of id 3 at the same place) is the retain stage's job.
"""

from __future__ import annotations

import math

from touchframe.events import DOWN, MOVE, UP, Contact, TouchEvent, record
from touchframe.settings import Thresholds


class Continuity:
    def __init__(self, th: Thresholds) -> None:
        self.w = th.width_mm
        self.h = th.height_mm
        self.swap_mm = th.settings.swap_mm
        self.track_of: dict[int, int] = {}
        self.pos: dict[int, tuple[float, float]] = {}
        self.next_track = 1
        self.dropped = 0
        self.swaps = 0

    def reset(self) -> None:
        self.track_of.clear()
        self.pos.clear()

    def feed_contact(self, c: Contact) -> list[TouchEvent]:
        t, ident, kind, x, y, _user = c
        if x * 0.0 + y * 0.0 + t * 0.0 != 0.0:  # a NaN or an infinity makes it NaN: no calls
            self.dropped += 1
            return []
        x = 0.0 if x < 0.0 else 1.0 if x > 1.0 else x
        y = 0.0 if y < 0.0 else 1.0 if y > 1.0 else y
        track = self.track_of.get(ident)
        if kind == UP:
            if track is None:
                return []
            del self.track_of[ident]
            if self.pos.pop(track) != (x, y):  # the lift point is the last position too
                return [record(TouchEvent, (t, track, MOVE, x, y)), record(TouchEvent, (t, track, UP, x, y))]
            return [record(TouchEvent, (t, track, UP, x, y))]
        if track is None:
            track = self.next_track
            self.next_track += 1
            self.track_of[ident] = track
            self.pos[track] = (x, y)
            return [record(TouchEvent, (t, track, DOWN, x, y))]
        pos = self.pos
        if len(pos) > 1:
            px, py = pos[track]
            jump = math.hypot((x - px) * self.w, (y - py) * self.h)
            if jump > self.swap_mm:  # rare: only then look for the track it may belong to
                track = self._maybe_swap(ident, track, x, y, jump)
        pos[track] = (x, y)
        return [record(TouchEvent, (t, track, MOVE, x, y))]

    def _maybe_swap(self, ident: int, track: int, x: float, y: float, jump: float) -> int:
        """The track a sample of ``ident`` that jumped ``jump`` mm from ``track`` belongs to:
        another track it landed next to (the device swapped the ids), else its own."""
        best, best_d = None, 0.5 * min(self.swap_mm, jump)
        for other, (ox, oy) in self.pos.items():
            if other != track:
                d = math.hypot((x - ox) * self.w, (y - oy) * self.h)
                if d < best_d:
                    best, best_d = other, d
        if best is None:
            return track
        other_ident = next(i for i, tr in self.track_of.items() if tr == best)
        self.track_of[ident], self.track_of[other_ident] = best, track
        self.swaps += 1
        return best
