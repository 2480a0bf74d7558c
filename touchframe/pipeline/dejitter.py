"""Stage 4: dejitter by hysteresis.

A resting finger on a camera board wanders by a pixel or two; a trackball would turn the
brain with it.  A ``move`` is passed on only when it lies more than ``jitter_mm`` from the
last position passed on (kivy's dejitter post-processor does the same).  The ``up`` is
reported at the last position passed on, so a release never adds a jump of its own.
Consequence: motion is quantized to about ``jitter_mm``, far below what a finger can aim.
"""

from __future__ import annotations

import math

from touchframe.events import DOWN, MOVE, UP, TouchEvent, record
from touchframe.settings import Thresholds


class Dejitter:
    next_deadline = math.inf  # no holds: this stage only ever answers to incoming events

    def __init__(self, th: Thresholds) -> None:
        self.w = th.width_mm
        self.h = th.height_mm
        self.limit_sq = th.settings.jitter_mm ** 2
        self.last: dict[int, tuple[float, float]] = {}
        self.suppressed = 0

    def reset(self) -> None:
        self.last.clear()

    def feed(self, events: list[TouchEvent], t: float) -> list[TouchEvent]:
        out: list[TouchEvent] = []
        for e in events:
            te, ident, kind, x, y = e  # one unpack: cheaper than reading the fields by name
            if kind == MOVE:
                last = self.last.get(ident)
                if last is not None:
                    dx = (x - last[0]) * self.w
                    dy = (y - last[1]) * self.h
                    if dx * dx + dy * dy <= self.limit_sq:
                        self.suppressed += 1
                        continue
                self.last[ident] = (x, y)
            elif kind == DOWN:
                self.last[ident] = (x, y)
            elif kind == UP:
                last = self.last.pop(ident, None)
                if last is not None and last != (x, y):
                    e = record(TouchEvent, (te, ident, UP, last[0], last[1]))
            out.append(e)
        return out
