"""The contract every transport keeps, so the app can swap a SMART Board for a mouse or a log.

A transport turns a device's bytes into ``touchframe.events.Contact`` samples with times in
seconds since ``start()``.  Blocking reads happen in the transport's own thread behind a
queue; ``poll()`` never blocks.  When the device goes away (unplug, read error) ``poll()``
returns a ``DeviceStatus("lost", …)`` after the last samples; the caller cancels the active
touches (``Pipeline.cancel``) and says so in one line; a transport that can reconnect later
returns ``DeviceStatus("back", …)``.  Nothing here raises for a lost device: only ``start()``
raises ``DeviceError`` when the device cannot be opened at all.
"""

from __future__ import annotations

import math
from typing import Any, NamedTuple, Protocol, runtime_checkable

from touchframe.console import UserError
from touchframe.events import Contact
from touchframe.touch_surface import Surface

LOST = "lost"
BACK = "back"


class DeviceError(UserError):
    """A device that cannot be opened or understood; ``str()`` is one line for the user."""


class DeviceStatus(NamedTuple):
    t: float
    kind: str
    """``lost`` or ``back``."""
    message: str


@runtime_checkable
class Transport(Protocol):
    @property
    def surface(self) -> Surface | None:
        """The surface size when the device declares it (physical extents), else None."""

    @property
    def max_contacts(self) -> int | None: ...

    def start(self) -> None: ...

    def poll(self, until: float = math.inf) -> list[Contact | DeviceStatus]:
        """Samples (and status changes) that arrived since the last poll, in time order."""

    def stop(self) -> None: ...


def due(items: list[Any], until: float) -> tuple[list[Any], list[Any]]:
    """(the items with ``t <= until``, the later ones), of items in time order: a transport's
    ``poll`` hands out the first and holds the others for a later poll, so a replay paced by a
    clock never sees a sample from its future."""
    cut = next((index for index, item in enumerate(items) if item.t > until), len(items))
    return items[:cut], items[cut:]
