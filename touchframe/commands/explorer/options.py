"""What ``touchframe explore`` was asked to do (kivy-free: the CLI, tests and the bench build
it without loading kivy) and which input ``--device auto`` picks."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from touchframe.commands.sizes import DEFAULT_SIZE

DEFAULT_OUT = "touchframe-out"
"""Where the headless PNGs, print images and recordings go unless ``--out`` says otherwise."""

@dataclass
class ExploreOptions:
    scene: str = "sample"
    device: str = "auto"
    renderer: str | None = None
    fullscreen: bool = False
    size: tuple[int, int] = DEFAULT_SIZE
    record: str | None = None
    replay: str | None = None
    speed: float = 1.0
    moving_scale: float = 0.5
    """Render size during a gesture, as a fraction of the window (``worker.RenderWorker``)."""
    out_dir: str = DEFAULT_OUT
    snapshots: tuple[float, ...] = ()
    """Source times at which to save the window's pixels (``snapshot_dir``/``snap-<t>.png``)."""
    snapshot_dir: str | None = None
    quit_after_replay: bool = False
    """Stop the app once the replay is over and every snapshot is taken (tests, bench)."""
    seconds: float | None = None
    """Stop after this many source seconds (bench)."""
    on_frame: Callable[[Any, float, float], None] | None = None
    """Called with (``worker.Rendered``, source time it went on screen, blit seconds) (bench)."""
    wait_full_detail: bool = False
    """Start a replay at the first full-detail frame, not the first frame (bench)."""
    on_tick: Callable[[float], None] | None = None
    """Called with the seconds ``Driver.advance`` took, every tick (bench)."""
    on_start: Callable[[Any], None] | None = None
    """Called with the running app once its window exists (tests drive the mouse from here)."""



def auto_device() -> str:
    """``auto``: the first attached HID digitizer, else the mouse."""
    try:
        from devices.hid.transport import enumerate_digitizers

        found = enumerate_digitizers()
    except Exception:  # no hidapi, no permission: the desktop case, not an error
        return "mouse"
    return f"hid:{found[0].path}" if found else "mouse"
