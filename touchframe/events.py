"""The values that flow through the input side: raw contact samples and clean touch events.

Both are small immutable tuples (``NamedTuple``) rather than dataclasses because millions of
them are made per second in replay and benchmarks, and tuple construction is the cheapest
immutable record CPython has.  Coordinates are normalized to the display surface
(x right, y down, origin top-left, both in [0, 1]); time is float seconds from log start.
"""

from __future__ import annotations

from typing import NamedTuple

DOWN = "down"
MOVE = "move"
UP = "up"
CONTACT_TYPES = (DOWN, MOVE, UP)

TAP = "tap"
DOUBLE_TAP = "double_tap"
CANCEL = "cancel"

record = tuple.__new__
"""``record(TouchEvent, (t, id, type, x, y))`` is ``TouchEvent(t, id, type, x, y)`` in half the
time: calling a ``NamedTuple`` class first runs its Python-level ``__new__`` (which takes
keywords and defaults), then makes the same tuple.  The pipeline stages and the gesture
machine build a record or two per sample, the core's hottest loop, and use this; everything
else calls the class.  The values go in the class's field order."""


class Contact(NamedTuple):
    """One raw sample from a device or a log, *before* debounce.

    ``id`` is the device's contact id: it may be reused after an ``up``, and a two-camera
    board may swap or renumber it mid-touch. ``user`` is who touched, where the device itself
    knows (a TUIO 2.0 pointer's user id, a pen vs a finger on a dual-user board), else None.
    """

    t: float
    id: int
    type: str
    x: float
    y: float
    user: int | None = None


class TouchEvent(NamedTuple):
    """A cleaned touch event for the gesture machine.

    ``type`` is ``down``/``move``/``up`` for a touch with a stable ``id`` (pipeline ids,
    unrelated to device ids), or ``tap``/``double_tap`` (emitted after the release that
    completes them; ``id`` is the touch that completed it), or ``cancel`` (the source
    ended every active touch: disconnect or read error).
    """

    t: float
    id: int
    type: str
    x: float
    y: float
