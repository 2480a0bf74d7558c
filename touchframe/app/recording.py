"""Start / stop recording in the explorer: the samples that reach the session, as a touch log v1.

Why the samples and not the events: a log holds raw contacts *before* debounce (DESIGN.md),
so a recording made in the app replays through the same pipeline into the same gestures.
Times are shifted to start at 0 at the moment recording starts; touches still down when it
stops get their ``up`` (a log that ends with a finger down would replay into a gesture that
never ends). Every line is flushed as it is written (``TouchLogWriter``).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from touchframe.events import Contact
from touchframe.surface import Surface
from touchframe.touchlog import LogRecorder, TouchLogWriter, make_header


class Recording:
    def __init__(self, path: str | Path, surface: Surface, t0: float, device: dict[str, Any] | None = None
                 ) -> None:
        self.path = Path(path)
        self.t0 = t0
        header = make_header(surface, device=device or {}, recorded_by="touchframe explore")
        writer = TouchLogWriter(self.path, header)
        writer.open()  # OSError: the caller reports it in one line
        self.recorder = LogRecorder(writer, t0=t0, new_touches_only=True)

    @property
    def samples(self) -> int:
        return self.recorder.samples

    def write(self, c: Contact) -> None:
        self.recorder.write(c)

    def close(self, t: float) -> str:
        """Lift what is down, close the file; returns the one-line account."""
        end = max(self.recorder.close_touches(t), 0.0)
        self.recorder.writer.close()
        return f"recorded {self.samples} samples over {end:.1f} s to {self.path}"
