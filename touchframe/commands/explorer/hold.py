"""Holding a replay at given source times until the window shows exactly that time (kivy-free).

``ExploreOptions.snapshots`` (the window tests, docs) asks for the window's own pixels at given
replay times. A frame on screen is of the held time only when three things are true: the replay
stopped there (the window pauses its clock while ``held`` is set), the picture on screen is of
the snapshot of that time (same ``seq``), and it is at full detail. Even then kivy draws its
canvas after the tick that put the texture there, so the pixels are read ``DRAW_TICKS`` ticks
later. One tick of the window, in order:

    t = hold.source_time(clock_t)        # the held time once the clock reached the next one
    ... advance, snapshot, newest frame to the texture ...
    shot = hold.after_frame(shown_seq, shown_detail, snapshot.seq)
    if shot is not None: save the pixels as of time shot, resume the clock

Why a class of its own: the timing is what the window tests stand on, and here it is tested
without a window (``tests/test_app_hold.py``).
"""

from __future__ import annotations

from collections.abc import Iterable

FULL_DETAIL = "full detail"
"""What a frame at full detail says it is (``FrameMaker.detail``); the hold waits for it."""


DRAW_TICKS = 2
"""Ticks between the one that finds the held frame on screen and the one that reads the pixels."""


class SnapshotHold:
    """The snapshot times still to take, the one held now, and the wait for kivy's draw."""

    def __init__(self, times: Iterable[float] = ()) -> None:
        self.times: list[float] = sorted(times)
        """Source times still to take, earliest first (the first is the held one while held)."""
        self.held: float | None = None
        """The source time the replay is held at, or None."""
        self._wait = -1  # ticks left before the pixels are read; -1: the held frame is not up yet

    @property
    def pending(self) -> bool:
        """Snapshots are still to take (``quit_after_replay`` waits for them)."""
        return bool(self.times)

    def source_time(self, t: float) -> float:
        """The time this tick shows: ``t``, or the next snapshot time once ``t`` reached it (held)."""
        if self.times and t >= self.times[0]:
            self.held = self.times[0]
            return self.held
        return t

    def after_frame(self, shown_seq: int, shown_detail: str, snapshot_seq: int) -> float | None:
        """Once per tick, after the newest frame went to the screen: the held time when its pixels
        are to be saved now (then the hold is over), else None."""
        if self.held is not None and self._wait < 0 and shown_seq == snapshot_seq \
                and shown_detail == FULL_DETAIL:
            self._wait = DRAW_TICKS
        if self._wait > 0:
            self._wait -= 1
            return None
        if self._wait == 0:
            t, self.held, self._wait = self.held, None, -1
            self.times.pop(0)
            return t
        return None
