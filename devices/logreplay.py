"""Replay a recorded touch log as if it were a device.

``poll(until)`` returns the samples with ``t <= until`` that have not been returned yet, so
an app can replay at real speed (``until`` = elapsed wall time), faster, or all at once
(``until`` = infinity) — the logic downstream only ever sees the samples' own timestamps.
"""

from __future__ import annotations

import math
import os

from touchframe.events import Contact
from touchframe.touch_surface import Surface
from touchframe.touchlog import TouchLog, read_touchlog


class LogReplay:
    def __init__(self, log: TouchLog) -> None:
        self.log = log
        self._next = 0
        self._started = False

    @classmethod
    def from_path(cls, path: str | os.PathLike[str]) -> LogReplay:
        return cls(read_touchlog(path))

    @property
    def surface(self) -> Surface:
        return self.log.surface

    @property
    def max_contacts(self) -> int | None:
        return self.log.max_contacts

    @property
    def duration(self) -> float:
        return self.log.contacts[-1].t if self.log.contacts else 0.0

    def start(self) -> None:
        self._next = 0
        self._started = True

    def poll(self, until: float = math.inf) -> list[Contact]:  # never DeviceStatus: a file stays
        if not self._started:
            raise RuntimeError("LogReplay.poll before start()")
        contacts = self.log.contacts
        end = self._next
        while end < len(contacts) and contacts[end].t <= until:
            end += 1
        batch = list(contacts[self._next:end])
        self._next = end
        return batch

    @property
    def finished(self) -> bool:
        return self._next >= len(self.log.contacts)

    def stop(self) -> None:
        self._started = False
