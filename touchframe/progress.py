"""Progress of long work: a callback ``progress(fraction)`` and the one terminal bar for it.

Why a callback and not printing in the worker: the same read runs under ``touchframe render``
(a bar on stderr), in the explorer (its progress line) and in tests (nothing). The long
commands show the same bar: a tractogram's read (the conversion into packed points),
``touchframe batch`` (tasks), ``bench tradeoffs`` (trades), a tiled render (a step per
tile) and a selection index built in the foreground (``render`` of a saved selection: a third
per walk). The bar appears only once a task has taken
``DELAY_S`` (anything faster is not worth a line), only when the stream is a terminal, and is
cleared when the task ends, so piped output and logs stay clean. Lines that must stay (batch's
one line per finished task, which cluster logs read) go through ``TerminalBar.line``: written
always, on a terminal above the bar.

Why our own ~80 lines and not rich or tqdm: the bar is a handful of behaviours (delay, terminal
only, clear on close, lines above it) that the tests pin down exactly; rich is in the venv only
as a transitive dependency (declaring it would put a terminal toolkit, and its import time,
under every command for one line of output), tqdm is not installed, and neither would remove
the ``line`` rule, which is the one part with a reason of its own.
"""

from __future__ import annotations

import sys
import time
from collections.abc import Callable
from typing import TextIO

Progress = Callable[[float], None]
"""Called with the done fraction in [0, 1], now and then (at most every ~1 % of the work)."""

DELAY_S = 1.0
WIDTH = 30


class TerminalBar:
    """``label [#####.....]  42 %`` (or ``… 3/8 tasks`` with ``total``) on one stderr line,
    redrawn in place; ``close()`` (or leaving a ``with`` block) clears it."""

    def __init__(self, label: str, stream: TextIO | None = None, delay_s: float | None = None,
                 clock: Callable[[], float] | None = None, total: int | None = None,
                 unit: str = "") -> None:
        self.label = label
        self.stream = stream if stream is not None else sys.stderr
        self.delay_s = DELAY_S if delay_s is None else delay_s
        self.clock = clock or time.monotonic
        self.start = self.clock()
        self.total = total
        """With a count of things (tasks, tiles), the bar says ``done/total unit`` for the percent."""
        self.unit = unit
        self.shown = False
        self.last = -1
        self.drawn = ""
        self.fraction = 0.0

    @property
    def enabled(self) -> bool:
        isatty = getattr(self.stream, "isatty", None)
        return bool(isatty and isatty())

    def _text(self, fraction: float) -> str:
        percent = int(100 * fraction)
        filled = WIDTH * percent // 100
        if self.total:
            amount = f"{round(fraction * self.total)}/{self.total}{' ' * bool(self.unit)}{self.unit}"
        else:
            amount = f"{percent:3d} %"
        return f"{self.label} [{'#' * filled}{'.' * (WIDTH - filled)}] {amount}"

    def _step(self, fraction: float) -> int:
        return round(fraction * self.total) if self.total else int(100 * fraction)

    def __call__(self, fraction: float) -> None:
        self.fraction = fraction = min(max(fraction, 0.0), 1.0)
        step = self._step(fraction)
        if step == self.last or not self.enabled or self.clock() - self.start < self.delay_s:
            return
        self.last = step
        self._draw(self._text(fraction))

    def _draw(self, text: str) -> None:
        pad = " " * max(0, len(self.drawn) - len(text))
        self.stream.write(f"\r{text}{pad}")
        self.stream.flush()
        self.drawn = text
        self.shown = True

    def line(self, text: str) -> None:
        """A line that stays (written whether or not the stream is a terminal): on a terminal the
        bar is cleared first and redrawn under it."""
        shown = self.shown
        self.close()
        self.stream.write(text + "\n")
        self.stream.flush()
        if shown:
            self._draw(self._text(self.fraction))

    def close(self) -> None:
        if self.shown:
            self.stream.write("\r" + " " * len(self.drawn) + "\r")
            self.stream.flush()
            self.shown = False
            self.drawn = ""

    def __enter__(self) -> TerminalBar:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
