"""Stand-ins for devices that cannot exist here, playing a fixed script of samples."""

from __future__ import annotations

import math

from devices.base import DeviceStatus
from touchframe.events import Contact


class ScriptedTransport:
    """A transport (devices.base.Transport) that plays ``script`` by the items' own times.
    Subclasses set ``script`` (and ``surface`` / ``max_contacts``) in ``__init__``."""

    surface = None
    max_contacts: int | None = 2
    script: list[Contact | DeviceStatus]

    def __init__(self) -> None:
        self.started = self.stopped = False

    def start(self) -> None:
        self.started = True

    def poll(self, until: float = math.inf) -> list[Contact | DeviceStatus]:
        batch = [item for item in self.script if item.t <= until]
        self.script = self.script[len(batch):]
        return batch

    def stop(self) -> None:
        self.stopped = True
