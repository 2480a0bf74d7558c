"""Progress of long reads: a callback ``progress(fraction)`` and a terminal bar for it.

Why a callback and not printing in the reader: the same read runs under ``touchframe render``
(a bar on stderr), in the explorer (its progress line) and in tests (nothing). The bar appears
only once a task has taken ``DELAY_S`` (anything faster is not worth a line), only on a
terminal, and is cleared when the task ends, so piped output and logs stay clean.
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
    """``label [#####.....]  42 %`` on one stderr line, redrawn in place; ``close()`` clears it."""

    def __init__(self, label: str, stream: TextIO | None = None, delay_s: float | None = None,
                 clock: Callable[[], float] | None = None) -> None:
        self.label = label
        self.stream = stream if stream is not None else sys.stderr
        self.delay_s = DELAY_S if delay_s is None else delay_s
        self.clock = clock or time.monotonic
        self.start = self.clock()
        self.shown = False
        self.last = -1

    @property
    def enabled(self) -> bool:
        isatty = getattr(self.stream, "isatty", None)
        return bool(isatty and isatty())

    def __call__(self, fraction: float) -> None:
        percent = int(100 * min(max(fraction, 0.0), 1.0))
        if percent == self.last or not self.enabled or self.clock() - self.start < self.delay_s:
            return
        self.last = percent
        filled = WIDTH * percent // 100
        self.stream.write(f"\r{self.label} [{'#' * filled}{'.' * (WIDTH - filled)}] {percent:3d} %")
        self.stream.flush()
        self.shown = True

    def close(self) -> None:
        if self.shown:
            self.stream.write("\r" + " " * (len(self.label) + WIDTH + 10) + "\r")
            self.stream.flush()
            self.shown = False
