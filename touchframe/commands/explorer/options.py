"""What ``touchframe explore`` was asked to do (kivy-free: the CLI, tests and the bench build
it without loading kivy) and which input ``--device auto`` picks."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from touchframe.commands.sizes import DEFAULT_SIZE
from touchframe.instrument import NULL, Observer

DEFAULT_OUT = "touchframe-out"
"""Where the headless PNGs, print images and recordings go unless ``--out`` says otherwise."""

@dataclass
class ExploreOptions:
    scene: str = "sample"
    device: str = "auto"
    device_options: dict[str, Any] = field(default_factory=dict)
    """``open_device`` options beside ``device`` (``--tuio-allow``, ``--surface``; None = not given)."""
    renderer: str | None = None
    fullscreen: bool = False
    size: tuple[int, int] = DEFAULT_SIZE
    record: str | None = None
    replay: str | None = None
    speed: float = 1.0
    moving_scale: float = 0.5
    """Render size during a gesture, as a fraction of the window (``worker.RenderWorker``)."""
    out_dir: str = DEFAULT_OUT
    users: str = "auto"
    """``--users``: ``auto`` lets several people share a many-contact wall (``touchframe.crowd``)."""
    surface_mm: tuple[float, float] | None = None
    """``--surface``: the touch surface's size for a device that declares none."""
    snapshots: tuple[float, ...] = ()
    """Source times at which to hold a replay until its frame is on screen at full detail and save
    the window's pixels (``snapshot_dir``/``snap-<t>.png``): stills of a replay as the window
    showed them. Not an observer's: holding changes the replay's clock (``hold.SnapshotHold``)."""
    snapshot_dir: str | None = None
    quit_after_replay: bool = False
    """Stop the app once the replay is over and every snapshot is taken."""
    start_camera: Any = None
    """A ``touchframe.camera.Camera`` to start from instead of the scene's framed start view:
    ``bench app`` pins its tour's start, so a new start view does not move its numbers."""
    observer: Observer = NULL
    """Told the loop's stages and events (``touchframe.instrument``: the window thread's ticks,
    input, scene, blit and frames on screen, the render thread's passes, hints, read-back and
    waits): how benches and tests watch, or steer from ``START`` and ``TICK``, the app."""


def auto_device() -> str:
    """``auto``: the first attached HID digitizer, else the mouse."""
    try:
        from devices.hid.transport import enumerate_digitizers

        found = enumerate_digitizers()
    except Exception:  # no hidapi, no permission: the desktop case, not an error
        return "mouse"
    return f"hid:{found[0].path}" if found else "mouse"
