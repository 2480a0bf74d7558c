"""The explorer window (kivy): input events in, the render thread's frames out.

Per kivy frame (``kivy_app.ExplorerApp._tick``, on the Clock at 60 Hz) the window does only
cheap things: source time from the ``ReplayClock``, ``Driver.advance`` (poll the device or the
log, pipeline, gestures, scene), a ``Snapshot`` to the render thread, and the newest finished
image into the texture (``gl_bridge``). Everything slow is on the render thread (``worker``).

Input. With the mouse (``--device mouse``, or ``auto`` without a digitizer) kivy's mouse events
go through ``devices.mouse.MouseEmulator`` (left = one finger, right click = a held second
finger; kivy's own red-dot emulation is switched off), kivy touch events (a touch screen SDL
knows) go in as contacts directly. With a HID or serial device, or a replay, kivy's touch and
mouse events are ignored: on Linux the hidraw backend leaves the kernel's touchscreen driver
active, so the same touches would also arrive through SDL, twice and with other ids.

A replay starts when the first frame is on screen (so its start is seen), at ``--speed``.
``ExploreOptions.snapshots`` (tests, docs) holds the replay at given source times until the
frame of exactly that time, at full detail, is on screen, and saves the window's pixels
(``hold.SnapshotHold``).

The parts: this module opens what can fail with one line before any window (the scene, the
device), configures kivy and only then imports ``kivy_app`` (the App and its widget; importing
it opens the window), builds the collaborators (``explorer.build``: kivy-free) and runs the App
with them. Nothing here imports kivy at module level, so ``--help``, the headless path and the
bench's option parsing never load it.
"""

from __future__ import annotations

import os
import sys
import threading
import time
from typing import Any

from touchframe.commands.explorer.explorer import Explorer, build
from touchframe.commands.explorer.options import ExploreOptions, auto_device


def configure_kivy(options: ExploreOptions) -> None:
    """Before kivy's window exists: size, fullscreen, quiet log, no red-dot emulation."""
    os.environ.setdefault("KIVY_NO_ARGS", "1")
    os.environ.setdefault("KIVY_NO_FILELOG", "1")
    os.environ.setdefault("KIVY_NO_CONFIG", "1")
    os.environ.setdefault("KIVY_LOG_MODE", "MIXED")  # else kivy swallows sys.stderr (our error lines)
    if not os.environ.get("TOUCHFRAME_DEBUG"):  # kivy logs its optional probes (mtdev) as errors
        os.environ.setdefault("KIVY_NO_CONSOLELOG", "1")
    from kivy.config import Config

    Config.set("kivy", "log_level", "warning")
    Config.set("kivy", "exit_on_escape", "0")
    Config.set("graphics", "width", str(options.size[0]))
    Config.set("graphics", "height", str(options.size[1]))
    Config.set("graphics", "fullscreen", "auto" if options.fullscreen else "0")
    Config.set("input", "mouse", "mouse,disable_multitouch")


def run_window(options: ExploreOptions) -> int:
    """Open the window and run it until it is closed (or the options say stop); the exit status."""
    from touchframe.data.from_toml import load_scene

    spec = load_scene(options.scene)  # a bad scene is one line before any window opens
    bounds = spec.bounds(include_tractograms=False)
    transport, device = None, options.device
    if options.replay:
        from devices.logreplay import LogReplay

        transport, device = LogReplay.from_path(options.replay), f"replay:{options.replay}"
    else:
        if device == "auto":
            device = auto_device()
        from devices.open import given_options, open_device

        if device == "mouse":
            given_options(options.device_options, lambda name: False, "the mouse")
        else:
            transport = open_device(device, **options.device_options)
    device_t0 = None
    if transport is not None and not options.replay:
        transport.start()  # a device that cannot open: one line (DeviceError), before any window
        device_t0 = time.monotonic()  # it stamps its samples from here: the app's clock zero
    explorer: Explorer | None = None
    app: Any = None
    try:
        configure_kivy(options)
        from touchframe.commands.explorer import kivy_app  # opens the window

        explorer = build(options, spec, bounds, transport, device, device_t0, kivy_app.window_size())
        app = kivy_app.ExplorerApp(explorer)
        app.run()
    finally:
        if app is not None:
            app.shutdown()
        elif explorer is not None:
            explorer.close(time.monotonic())
        elif device_t0 is not None:
            transport.stop()
    if app.failure:
        print(f"touchframe: error: {app.failure}", file=sys.stderr)
        return 1
    return 0


def leaked_threads() -> list[str]:
    """Threads other than the main one still alive (the tests' clean-exit check)."""
    return [t.name for t in threading.enumerate() if t is not threading.main_thread() and t.is_alive()]
