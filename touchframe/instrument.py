"""Instrumentation: the one hook through which the explorer's loop and the renderers say where
their time goes, for whoever measures (a bench, a test, a per-stage breakdown).

Why one observer and not a callback per number: each measurement used to add its own field to a
production type (a pass timer on every renderer, a frame callback and a tick callback on the
explorer's options), so production code carried what only a bench wanted, and two benches could
not share a hook. Here production code reports two kinds of thing to one object and knows
nothing of what is done with them:

- ``span(name)``: a context manager around a timed stage (the observer decides how to clock it:
  wall time, wall time between GL fences, not at all);
- ``mark(name, **values)``: a point event with what it is about (a frame went on screen).

Why in the core, stdlib only: the renderers, the explorer (application layer) and the benches
all report to or read from it, and the core is the one layer every other may import.

Cost when nobody measures: the default ``NULL`` returns one shared ``nullcontext`` from ``span``
and does nothing in ``mark``: an attribute read and a call.

Threads: the explorer's window thread (tick stages, frames shown) and its render thread (passes,
hints, read-back, the wait for a snapshot) report to the same observer; an observer that keeps
numbers from both guards what they share.
"""

from __future__ import annotations

import threading
from contextlib import AbstractContextManager, nullcontext
from typing import Any, Protocol

# -- stages (spans) ------------------------------------------------------------------------------
INPUT = "input"
"""The input up to the scene: poll the device or the log, debounce, gestures (``Driver.advance``)."""
SCENE = "scene"
"""The scene and hints a frame will show (``Driver.snapshot``)."""
PASS_PREFIX = "pass:"
"""``pass:NAME``: one pass of a renderer's plan (``pass:gbuffer``, ``pass:surfaces``, ...)."""
READBACK = "readback"
"""The finished frame's pixels read back from GL into memory."""
HINTS = "hints"
"""The gesture hints drawn over the renderer's picture."""
BLIT = "blit"
"""The frame uploaded into the window's texture."""
WAIT = "wait"
"""The render thread idle, waiting for a snapshot to draw."""
OVERLAY = "overlay"
"""The window's overlay of the newest snapshot made (and uploaded when its shapes changed)."""
TRACKBALL = "trackball"
"""Span: the trackball preview's map fitted in the window's tick (``explorer.trackball``).
Mark: the frame on screen went up moved by that approximate map to ``shows`` (a newer camera,
``t``: the source time); not a picture of that state (``bench app``'s latency ignores it)."""
STAGES = (INPUT, SCENE, PASS_PREFIX + "NAME", READBACK, HINTS, BLIT, WAIT)
"""The stages a per-stage breakdown reports, in the order a frame goes through them."""

# -- point events (marks) ------------------------------------------------------------------------
START = "start"
"""The explorer's window exists and its loop runs; ``app``: the running app."""
TICK = "tick"
"""A tick of the window's loop begins; ``t``: the source time it shows. An observer may stop
the app here (``app.stop()``): the tick then ends."""
FRAME = "frame"
"""A frame went on screen; ``rendered``: the render thread's image and its snapshot, ``t``: the
source time it went up (None before the clock runs: a replay waiting for its first frame),
``shows``: the snapshot whose scene the screen reflects (``rendered.snapshot``, or a newer one
when the frame went up moved in 2-D to it)."""
PREVIEW = "preview"
"""The frame on screen was moved in 2-D to a newer camera (``explorer.preview``) without a new
frame; ``shows``: that snapshot, ``t``: the source time."""


def pass_stage(name: str) -> str:
    """The span name of the pass ``name``: ``pass:NAME``."""
    return PASS_PREFIX + name


class Observer(Protocol):
    """What production code reports to (see the module docstring)."""

    def span(self, name: str) -> AbstractContextManager[Any]: ...

    def mark(self, name: str, **values: Any) -> None: ...


_NOTHING = nullcontext()


class NullObserver:
    """Sees nothing: the default of every hook. Subclass it to watch only some of the events."""

    def span(self, name: str) -> AbstractContextManager[Any]:
        return _NOTHING

    def mark(self, name: str, **values: Any) -> None:
        return None


NULL: Observer = NullObserver()


class EventLog(NullObserver):
    """Remembers what was reported, in order, as ``(kind, name)`` (kind ``span`` or ``mark``),
    without the values (a frame's image is not kept): what tests assert on."""

    def __init__(self) -> None:
        self.events: list[tuple[str, str]] = []
        self._lock = threading.Lock()

    def span(self, name: str) -> AbstractContextManager[Any]:
        with self._lock:
            self.events.append(("span", name))
        return _NOTHING

    def mark(self, name: str, **values: Any) -> None:
        with self._lock:
            self.events.append(("mark", name))

    def names(self, kind: str) -> list[str]:
        """The names of one kind, in the order they came (repeats kept)."""
        with self._lock:
            return [n for k, n in self.events if k == kind]
