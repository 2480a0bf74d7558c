"""What the explorer window drives, without kivy: its collaborators, and every action that draws
nothing.

``build`` makes them before the kivy App exists, from what ``window.run_window`` opened (the
scene spec, the transport or none): the ``loop.Driver`` (session, pipeline, gestures, scene),
the ``worker.RenderWorker`` (frames without the overlay: the window draws it), the
mouse emulator when the mouse is the input (``pointer``), the ``recording.Recorder``, the
``hold.SnapshotHold`` and the status line. ``kivy_app.ExplorerApp`` gets the ``Explorer`` and is
left with what needs kivy: widgets, the Clock, window events, the texture, reading its pixels.

Why split so: the App's classes used to be made inside one closure, capturing the settings, the
transport and the device, so none of this could be built, read or tested without a window. Here
the time is always an argument (``wall``: ``time.monotonic()`` seconds, read by the caller), so
the actions are plain functions of their inputs, as in ``loop``.
"""

from __future__ import annotations

import dataclasses
import json
import math
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from renderers import registry
from touchframe.camera import Camera
from touchframe.commands.explorer.frames import FrameMaker
from touchframe.commands.explorer.hold import SnapshotHold
from touchframe.commands.explorer.loop import Driver, ReplayClock
from touchframe.commands.explorer.options import ExploreOptions
from touchframe.commands.explorer.pointer import pointer_contacts
from touchframe.commands.explorer.recording import Recorder
from touchframe.commands.explorer.worker import RenderWorker
from touchframe.commands.people_args import surface_of, transport_collaborates
from touchframe.data.from_toml import SceneSpec
from touchframe.replay import Session
from touchframe.scene import Bounds, Scene
from touchframe.settings import Settings
from touchframe.touch_surface import Surface
from touchframe.view_framing import start_camera

STATUS_S = 4.0
"""How long a status line (a saved image, a lost device) stays on screen."""

PRINT_DPI = 300.0


class StatusLine:
    """The newest one-line report: on stderr at once, in the window for ``STATUS_S``."""

    def __init__(self) -> None:
        self.text = ""
        self.until = 0.0

    def say(self, line: str) -> None:
        print(line, file=sys.stderr, flush=True)
        self.text, self.until = line.removeprefix("touchframe: "), time.monotonic() + STATUS_S

    def current(self, wall: float) -> str:
        """The line to show at ``wall`` (monotonic seconds), or ``""`` once it has expired."""
        return self.text if self.text and wall < self.until else ""


@dataclass
class Explorer:
    """The window's collaborators and its state that is not kivy's."""

    options: ExploreOptions
    settings: Settings
    driver: Driver
    worker: RenderWorker
    hold: SnapshotHold
    recorder: Recorder
    status: StatusLine
    emulator: Any = None
    """``devices.mouse.MouseEmulator`` when the window's mouse is the input, else None."""
    device_t0: float | None = None
    """``time.monotonic()`` when ``run_window`` started the device (its samples count from there)."""
    start_camera: Camera = field(default_factory=Camera)
    """The first view (framed, or where a replayed log was recorded): the reset key goes back to it."""
    clock: ReplayClock | None = None
    """Wall -> source time; None until it starts (a replay starts with its first frame on screen)."""

    @property
    def is_replay(self) -> bool:
        return bool(self.options.replay)

    def now(self, wall: float) -> float:
        """Source time at ``wall``; 0 before the clock starts."""
        return self.clock.now(wall) if self.clock is not None else 0.0

    # -- start and stop ------------------------------------------------------------------------
    def start(self, wall: float) -> None:
        """The window exists: the clock of a live input, ``--record``, the render thread."""
        if self.device_t0 is not None:  # started by run_window; its samples count from device_t0
            self.clock = ReplayClock(1.0, self.device_t0)
        else:
            self.driver.start()  # a replay (its clock starts with the first frame) or nothing
            if not self.is_replay:
                self.clock = ReplayClock(1.0, wall)
        if self.options.record:
            self.recorder.start(Path(self.options.record), self.driver.session.surface, self.now(wall))
        self.worker.start()

    def start_replay(self, wall: float) -> None:
        """The first frame a replay waits for is on screen: its clock starts now, at ``--speed``."""
        if self.clock is None:
            self.clock = ReplayClock(self.options.speed, wall)

    def close(self, wall: float) -> None:
        """Recording closed, render thread joined, device stopped (again is harmless)."""
        self.recorder.stop(self.now(wall))
        self.worker.close()
        self.driver.stop()

    # -- input ---------------------------------------------------------------------------------
    def pointer(self, is_mouse: bool, button: str, uid: int, kind: str, x: float, y: float,
                wall: float) -> None:
        """A window mouse or touch event at surface position (x, y) (y down, 0..1).

        Ignored while a device or a replay is the input (``window``'s docstring says why), and
        before the clock runs."""
        if self.driver.transport is not None or self.clock is None:
            return
        self.driver.push(pointer_contacts(self.emulator, is_mouse, button, uid, kind, x, y, self.now(wall)))

    def resize_mouse(self, width: int, height: int, wall: float) -> None:
        """The mouse's surface is the window: thresholds and the aspect follow its size (a held
        finger is lifted first, on the old surface)."""
        if self.emulator is None or not (width and height):
            return
        from devices.mouse import MouseEmulator

        surface = Surface(width, height)
        scene = dataclasses.replace(self.driver.session.scene, aspect=surface.aspect)
        self.driver.push(self.emulator.clear(self.now(wall)))
        self.driver.session = Session(self.settings, surface, scene, None)
        self.emulator = MouseEmulator(surface, self.settings)

    # -- actions (keys.BINDINGS; help and quit are the window's) --------------------------------
    def reset_view(self) -> None:
        session = self.driver.session
        session.scene = dataclasses.replace(session.scene, camera=self.start_camera)

    def toggle_selection(self) -> None:
        session = self.driver.session  # for everyone at the wall
        session.set_selection_mode(not session.scene.selection_mode)

    def cycle_style(self, key: str) -> str:
        """The next value of the ``[style]`` key ``key`` (``fibers``, ``clip``), drawn from the next
        frame on; returns it (the status line says it)."""
        from touchframe.style_names import OVERRIDES

        maker = self.worker.maker
        values = OVERRIDES[key]
        pending = dict(maker.pending_style or {})
        current = pending.get(key, getattr(maker.spec.style, key, values[0]))
        pending[key] = values[(values.index(current) + 1) % len(values)]
        maker.pending_style = pending
        self.status.say(f"{key}: {pending[key]}")
        return pending[key]

    def toggle_pause(self, wall: float) -> None:
        """Pause / resume a replay (a live input has no pause)."""
        if self.clock is None or not self.is_replay:
            return
        (self.clock.resume if self.clock.paused_at is not None else self.clock.pause)(wall)

    def toggle_record(self, wall: float) -> None:
        self.recorder.toggle(Path(self.options.out_dir), self.driver.session.surface, self.now(wall))

    def request_print(self, wall: float, size: tuple[int, int], report: Callable[[str], None]) -> None:
        """A print image of the scene now, rendered and written on the render thread; ``report``
        gets its one line there (the window hands it to its own thread)."""
        out = Path(self.options.out_dir)
        path = out / time.strftime("explore-%Y%m%d-%H%M%S.png")

        def done(image: np.ndarray | None, error: str | None) -> None:
            report(write_print(path, image, error))

        self.worker.request_print(self.driver.snapshot(self.now(wall)), done, size)

    def write_snapshot(self, t: float, image: np.ndarray) -> None:
        """The window's pixels (H, W, 3, top row first) held at source time ``t``, and the scene
        they show, for whoever checks them: ``snap-<t>.png`` and ``snap-<t>.json``."""
        from renderers.png import write_png

        folder = Path(self.options.snapshot_dir or self.options.out_dir)
        folder.mkdir(parents=True, exist_ok=True)
        write_png(folder / f"snap-{t:06.2f}.png", image)
        snap = self.driver.snapshot(t)
        (folder / f"snap-{t:06.2f}.json").write_text(json.dumps(snap.scene.to_json(snap.state)))

    # -- the info line -------------------------------------------------------------------------
    def info_text(self, wall: float) -> str:
        """The lines at the window's bottom: preparation progress or a render error, the
        recording, the replay's time, what each person at a shared wall does (``1: zoom ·
        2: plane x``, ``Crowd.activity_line``), the newest status line."""
        lines = []
        if not self.worker.maker.done or self.worker.progress.startswith("render error"):
            lines.append(self.worker.progress)
        elif self.worker.maker.index_progress is not None:  # the index builds behind
            lines.append(self.worker.maker.index_progress)
        if self.recorder.recording is not None:
            lines.append(f"● recording to {self.recorder.recording.path}")
        if self.is_replay and self.clock is not None:
            held = self.hold.held
            paused = " (paused)" if self.clock.paused_at is not None and held is None else ""
            # Running, the time in whole seconds: a label whose text changes is a re-rendered
            # texture and a redraw of the whole window, which on a software rasterizer costs the
            # renderer 9-14 ms of its cores each (ten a second at 0.1 s). Held or paused, the
            # exact time of the picture on screen.
            shown = held if held is not None else self.now(wall)
            when = f"{shown:.1f}" if held is not None or paused else f"{math.floor(shown):d}"
            lines.append(f"replay {when} s x{self.options.speed:g}{paused}")
        crowd = self.driver.session.crowd
        people = crowd.activity_line() if crowd is not None else ""
        if people:
            lines.append(people)
        status = self.status.current(wall)
        if status:
            lines.append(status)
        return "\n".join(lines)


def write_print(path: Path, image: np.ndarray | None, error: str | None) -> str:
    """Write a print image (300 dpi PNG); the one line that says how it went."""
    if error is not None or image is None:
        return f"touchframe: print image failed: {error}"
    from renderers.png import write_png

    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        write_png(path, image, dpi=PRINT_DPI)
    except OSError as exc:
        return f"touchframe: cannot write {path}: {exc.strerror or exc}"
    return f"touchframe: saved the print image {path} ({image.shape[1]}x{image.shape[0]})"


def log_style(scene: Scene, maker: FrameMaker) -> dict[str, Any]:
    """What a recording's header says of the scene (``touchframe replay``'s ``log_selection`` and
    ``log_clip`` read it, and every replay starts from its ``camera``): the selection regions,
    the partial selection in use and the camera when recording starts, so the log replays into
    the pictures the window showed."""
    return {"selection": scene.selection,
            "clip": (maker.pending_style or {}).get("clip", maker.spec.style.clip),
            "camera": scene.camera.to_json()}


def build(options: ExploreOptions, spec: SceneSpec, bounds: Bounds, transport: Any, device: str,
          device_t0: float | None, window_size: tuple[int, int]) -> Explorer:
    """The collaborators for a window of ``window_size`` px: the input is ``transport`` (a device
    ``run_window`` started at ``device_t0``, or a log replay), or the window's mouse when None."""
    settings = Settings()
    status = StatusLine()
    recorder = Recorder(device, status.say, header=lambda: log_style(driver.session.scene, maker))
    surface = surface_of(transport.surface if transport is not None else None, options.surface_mm,
                         Surface(*window_size))
    replayed = getattr(transport, "log", None) if options.replay else None  # starts where it was recorded
    first = options.start_camera or start_camera(spec, bounds, surface.aspect, settings, log=replayed)
    scene = Scene(bounds=bounds, aspect=surface.aspect, camera=first,
                  selection=spec.style.selection)
    session = Session(settings, surface, scene, getattr(transport, "max_contacts", None),
                      collaborate=transport_collaborates(options.users, transport))
    driver = Driver(session, transport, on_contact=recorder.write, on_status=status.say)
    emulator = None
    if transport is None:
        from devices.mouse import MouseEmulator

        emulator = MouseEmulator(surface, settings)
    maker = FrameMaker(spec, bounds, options.renderer or registry.DEFAULT, settings,
                       keep_preview=options.moving_scale < 1.0, observer=options.observer,
                       overlay_in_frames=False)  # the window draws it at input rate (window_overlay)
    worker = RenderWorker(maker, tuple(window_size), top_first=False, moving_scale=options.moving_scale)
    return Explorer(options, settings, driver, worker, SnapshotHold(options.snapshots), recorder, status,
                    emulator, device_t0, scene.camera)
