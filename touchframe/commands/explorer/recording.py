"""Start / stop recording in the explorer: the samples that reach the session, as a touch log v1.

Why the samples and not the events: a log holds raw contacts *before* debounce (docs/architecture.md),
so a recording made in the app replays through the same pipeline into the same gestures.
Times are shifted to start at 0 at the moment recording starts; touches still down when it
stops get their ``up`` (a log that ends with a finger down would replay into a gesture that
never ends). Every line is flushed as it is written (``TouchLogWriter``). ``Recorder`` is the
window's switch (the record key, ``--record``), kivy-free so it is tested without a window.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from touchframe.events import Contact
from touchframe.touch_surface import Surface
from touchframe.touchlog import LogRecorder, TouchLogWriter, make_header


class Recording:
    def __init__(self, path: str | Path, surface: Surface, t0: float, device: dict[str, Any] | None = None,
                 extra: dict[str, Any] | None = None) -> None:
        self.path = Path(path)
        self.t0 = t0
        header = make_header(surface, device=device or {}, recorded_by="touchframe explore", **(extra or {}))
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


class Recorder:
    """The window's record switch: at most one ``Recording`` at a time, every outcome one line.

    ``write`` is the ``Driver``'s ``on_contact`` (it sees every sample that reaches the session);
    ``say`` shows a line in the window (and on stderr). A folder or file that cannot be written
    is said, not raised: the explorer keeps running without the recording."""

    def __init__(self, device: str, say: Callable[[str], None],
                 header: Callable[[], dict[str, Any]] | None = None) -> None:
        self.device = device
        """The device spec the header names (``--device``, or ``replay:LOG``)."""
        self.say = say
        self.header = header
        """The scene's keys a replay needs (``selection``, ``clip``), asked when a recording
        starts: the log then replays into the picture the window showed."""
        self.recording: Recording | None = None

    @property
    def active(self) -> bool:
        return self.recording is not None

    def write(self, c: Contact) -> None:
        if self.recording is not None:
            self.recording.write(c)

    def start(self, path: Path, surface: Surface, t: float) -> None:
        try:
            self.recording = Recording(path, surface, t, {"spec": self.device},
                                       self.header() if self.header else None)
        except OSError as exc:
            self.say(f"touchframe: cannot record to {path}: {exc.strerror or exc}")
            return
        self.say(f"touchframe: recording to {path}")

    def stop(self, t: float) -> None:
        if self.recording is not None:
            self.say("touchframe: " + self.recording.close(t))
            self.recording = None

    def toggle(self, out_dir: Path, surface: Surface, t: float) -> None:
        """The record key: stop a running recording, else start one in ``out_dir`` named by the
        wall-clock time."""
        if self.recording is not None:
            self.stop(t)
            return
        try:
            out_dir.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            self.say(f"touchframe: cannot record into {out_dir}: {exc.strerror or exc}")
            return
        self.start(out_dir / time.strftime("recording-%Y%m%d-%H%M%S.jsonl"), surface, t)
