"""The explorer window (kivy): input events in, the render thread's frames out.

Per kivy frame (``_tick``, on the Clock at 60 Hz) the window does only cheap things: source
time from the ``ReplayClock``, ``Driver.advance`` (poll the device or the log, pipeline,
gestures, scene), a ``Snapshot`` to the render thread, and the newest finished image into the
texture (``gl_bridge``). Everything slow is on the render thread (``worker``).

Input. With the mouse (``--device mouse``, or ``auto`` without a digitizer) kivy's mouse events
go through ``devices.mouse.MouseEmulator`` (left = one finger, right click = a held second
finger; kivy's own red-dot emulation is switched off), kivy touch events (a touch screen SDL
knows) go in as contacts directly. With a HID or serial device, or a replay, kivy's touch and
mouse events are ignored: on Linux the hidraw backend leaves the kernel's touchscreen driver
active, so the same touches would also arrive through SDL, twice and with other ids.

A replay starts when the first frame is on screen (so its start is seen), at ``--speed``.
``ExploreOptions.snapshots`` (tests, docs) holds the replay at given source times until the
frame of exactly that time, at full detail, is on screen, and saves the window's pixels.
"""

from __future__ import annotations

import dataclasses
import json
import os
import sys
import threading
import time
from pathlib import Path
from typing import Any

from touchframe.app import keys
from touchframe.app.frames import DEFAULT_RENDERER, FrameMaker
from touchframe.app.loop import Driver, ReplayClock
from touchframe.app.options import ExploreOptions, auto_device
from touchframe.app.pointer import pointer_contacts
from touchframe.app.worker import RenderWorker
from touchframe.camera import Camera
from touchframe.commands import ToggleSelection
from touchframe.events import DOWN, MOVE, UP, Contact
from touchframe.replay import Session
from touchframe.scene import Scene, apply
from touchframe.settings import Settings
from touchframe.surface import Surface

TICK_HZ = 60.0


def _configure_kivy(options: ExploreOptions) -> None:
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
    from touchframe.data.scene_file import load_scene

    spec = load_scene(options.scene)  # a bad scene is one line before any window opens
    bounds = spec.bounds(include_tractograms=False)
    transport, device = None, options.device
    if options.replay:
        from devices.logreplay import LogReplay

        transport, device = LogReplay.from_path(options.replay), f"replay:{options.replay}"
    else:
        if device == "auto":
            device = auto_device()
        if device != "mouse":
            from devices.open import open_device

            transport = open_device(device)
    device_t0 = None
    if transport is not None and not options.replay:
        transport.start()  # a device that cannot open: one line (DeviceError), before any window
        device_t0 = time.monotonic()  # it stamps its samples from here: the app's clock zero
    app = None
    try:
        _configure_kivy(options)
        app = _make_app(options, spec, bounds, transport, device, device_t0)
        app.run()
    finally:
        if app is not None:
            app.shutdown()
        elif device_t0 is not None:
            transport.stop()
    if app.failure:
        print(f"touchframe: error: {app.failure}", file=sys.stderr)
        return 1
    return 0


def _make_app(options: ExploreOptions, spec: Any, bounds: Any, transport: Any, device: str,
              device_t0: float | None) -> Any:
    from kivy.app import App
    from kivy.clock import Clock
    from kivy.core.window import Window
    from kivy.graphics import Color, Rectangle
    from kivy.uix.floatlayout import FloatLayout
    from kivy.uix.label import Label
    from kivy.uix.widget import Widget

    from touchframe.app.gl_bridge import FrameTexture

    settings = Settings()

    class Surface3D(Widget):
        """The picture; touches on it go to the app (which may ignore them, see module doc)."""

        def on_touch_down(self, touch: Any) -> bool:
            return app_ref.touch(touch, DOWN)

        def on_touch_move(self, touch: Any) -> bool:
            return app_ref.touch(touch, MOVE)

        def on_touch_up(self, touch: Any) -> bool:
            return app_ref.touch(touch, UP)

    class ExplorerApp(App):  # type: ignore[misc]
        """Not a dataclass: kivy's ``EventDispatcher`` must stay hashable and keep its __init__."""

        def __init__(self, options: ExploreOptions) -> None:
            super().__init__()
            self.options = options
            self.failure: str | None = None
            self.status_text, self.status_until = "", 0.0
            self.clock: ReplayClock | None = None
            self.recording: Any = None
            self.emulator: Any = None
            self.snapshots = sorted(options.snapshots)
            self._hold: float | None = None
            self._shot_wait = -1
            self._t0 = time.monotonic()
            self._shown_seq = -1
            self._shown_detail = ""
            self._tex = FrameTexture()
            self._event: Any = None
            self.first_frame_s: float | None = None
            """Seconds from the app's start to its first frame on screen, and to full detail."""
            self.full_detail_s: float | None = None
            self.title = "touchframe explore"
            mouse = transport is None
            surface = (transport.surface if transport is not None and transport.surface else
                       Surface(*Window.size))
            scene = Scene(bounds=bounds, aspect=surface.aspect)
            session = Session(settings, surface, scene, getattr(transport, "max_contacts", None))
            self.driver = Driver(session, transport, on_contact=self._record, on_status=self.say)
            if mouse:
                from devices.mouse import MouseEmulator

                self.emulator = MouseEmulator(surface, settings)
            maker = FrameMaker(spec, bounds, options.renderer or DEFAULT_RENDERER, settings,
                               keep_preview=options.moving_scale < 1.0)
            self.worker = RenderWorker(maker, tuple(Window.size), top_first=False,
                                       moving_scale=options.moving_scale)
            self.is_replay = bool(options.replay)

        # -- kivy ------------------------------------------------------------------------------
        def build(self) -> Widget:
            root = FloatLayout()
            self.picture = Surface3D()
            with self.picture.canvas:
                Color(1, 1, 1, 1)
                self.rect = Rectangle(pos=(0, 0), size=Window.size)
            root.add_widget(self.picture)
            self.info = Label(text="", color=(0.1, 0.1, 0.1, 1), font_size="14sp", halign="left",
                              valign="bottom", size_hint=(1, None), height=60, pos=(10, 4))
            self.info.bind(size=lambda w, s: setattr(w, "text_size", s))
            root.add_widget(self.info)
            self.help = Label(text=keys.help_text(self.emulator is not None), color=(0, 0, 0, 1),
                              font_name="RobotoMono-Regular", font_size="13sp", halign="left",
                              valign="top", opacity=0)
            self.help.bind(size=lambda w, s: setattr(w, "text_size", (s[0] - 40, s[1] - 40)))
            root.add_widget(self.help)
            Window.bind(on_key_down=self._key, on_resize=self._resized)
            return root

        def on_start(self) -> None:
            if device_t0 is not None:  # started by run_window; its samples count from device_t0
                self.clock = ReplayClock(1.0, device_t0)
            else:
                self.driver.start()  # a replay (its clock starts with the first frame) or nothing
                if not self.is_replay:
                    self.clock = ReplayClock(1.0, time.monotonic())
            if self.options.record:
                self._start_recording(Path(self.options.record))
            self.worker.start()
            self._event = Clock.schedule_interval(self._tick, 1.0 / TICK_HZ)
            if self.options.on_start is not None:
                self.options.on_start(self)

        def on_stop(self) -> None:
            self.shutdown()

        def shutdown(self) -> None:
            """Idempotent: render thread joined, device stopped, recording closed."""
            ev = getattr(self, "_event", None)
            if ev is not None:
                ev.cancel()
                self._event = None
            if self.recording is not None:
                self.say("touchframe: " + self.recording.close(self._now()))
                self.recording = None
            self.worker.close()
            self.driver.stop()

        # -- the frame loop --------------------------------------------------------------------
        def _now(self) -> float:
            return self.clock.now(time.monotonic()) if self.clock is not None else 0.0

        def _tick(self, _dt: float) -> None:
            started = time.perf_counter()
            t = self._now()
            if self.snapshots and t >= self.snapshots[0]:
                t = self._hold = self.snapshots[0]
                self.clock.pause(time.monotonic())  # type: ignore[union-attr]
            if self.options.seconds is not None and t >= self.options.seconds:
                self.stop()
                return
            self.driver.advance(t)
            snap = self.driver.snapshot(t)
            if self.options.on_tick is not None:
                self.options.on_tick(time.perf_counter() - started)
            self.worker.submit(snap, tuple(Window.size))
            rendered = self.worker.take()
            if rendered is not None:
                blit = self._tex.blit(rendered.image)
                self.rect.texture = self._tex.texture
                self.rect.size = Window.size
                self._shown_seq = rendered.snapshot.seq
                if self.first_frame_s is None:
                    self.first_frame_s = time.monotonic() - self._t0
                if self.full_detail_s is None and rendered.detail == "full detail":
                    self.full_detail_s = time.monotonic() - self._t0
                ready = rendered.detail == "full detail" or not self.options.wait_full_detail
                if self.clock is None and ready:
                    self.clock = ReplayClock(self.options.speed, time.monotonic())  # replay starts now
                if self.options.on_frame is not None and self.clock is not None:
                    self.options.on_frame(rendered, self._now(), blit)
                self._shown_detail = rendered.detail
            # the picture on screen is of exactly the held time when its scene is (same seq)
            if self._hold is not None and self._shot_wait < 0 and self._shown_seq == snap.seq \
                    and self._shown_detail == "full detail":
                self._shot_wait = 2  # kivy draws the canvas after this callback: wait 2 frames
            if self._shot_wait > 0:
                self._shot_wait -= 1
            elif self._shot_wait == 0:
                self._save_snapshot(self._hold)  # type: ignore[arg-type]
                self._shot_wait, self._hold = -1, None
                self.snapshots.pop(0)
                self.clock.resume(time.monotonic())  # type: ignore[union-attr]
            if self.worker.error:
                self.failure = self.worker.error
                self.stop()
                return
            if self.options.quit_after_replay and self.is_replay and self.driver.finished \
                    and not self.snapshots and self._shot_wait < 0:
                self.stop()
                return
            self._show_info()

        def _show_info(self) -> None:
            lines = []
            if not self.worker.maker.done or self.worker.progress.startswith("render error"):
                lines.append(self.worker.progress)
            if self.recording is not None:
                lines.append(f"● recording to {self.recording.path}")
            if self.is_replay and self.clock is not None:
                paused = " (paused)" if self.clock.paused_at is not None and self._hold is None else ""
                shown = self._hold if self._hold is not None else self._now()
                lines.append(f"replay {shown:.1f} s x{self.options.speed:g}{paused}")
            if self.status_text and time.monotonic() < self.status_until:
                lines.append(self.status_text)
            text = "\n".join(lines)
            if self.info.text != text:
                self.info.text = text

        def say(self, line: str) -> None:
            print(line, file=sys.stderr, flush=True)
            self.status_text, self.status_until = line.removeprefix("touchframe: "), time.monotonic() + 4.0

        # -- input -----------------------------------------------------------------------------
        def touch(self, touch: Any, kind: str) -> bool:
            if self.driver.transport is not None or self.clock is None:
                return True  # a device or a replay is the input (see the module docstring)
            w, h = Window.size
            is_mouse = "button" in touch.profile or touch.device == "mouse"
            out = pointer_contacts(self.emulator, is_mouse, getattr(touch, "button", "left"), int(touch.uid),
                                   kind, touch.x / max(w, 1), 1.0 - touch.y / max(h, 1), self._now())
            self.driver.push(out)
            return True

        def _key(self, _window: Any, key: int, _scancode: int, codepoint: str | None, _mods: list) -> bool:
            from kivy.core.window import Keyboard

            name = codepoint or Keyboard.keycode_to_string(Keyboard, key) or ""
            action = keys.action_for(name) or keys.action_for(Keyboard.keycode_to_string(Keyboard, key) or "")
            if action is None:
                return False
            getattr(self, f"action_{action}")()
            return True

        def _resized(self, _window: Any, width: int, height: int) -> None:
            if self.emulator is None or not (width and height):
                return
            # the mouse's surface is the window: thresholds and the aspect follow its size
            from devices.mouse import MouseEmulator

            surface = Surface(width, height)
            scene = dataclasses.replace(self.driver.session.scene, aspect=surface.aspect)
            self.driver.push(self.emulator.clear(self._now()))
            self.driver.session = Session(settings, surface, scene, None)
            self.emulator = MouseEmulator(surface, settings)

        # -- actions (keys.BINDINGS) -----------------------------------------------------------
        def action_help(self) -> None:
            self.help.opacity = 0 if self.help.opacity else 1

        def action_reset(self) -> None:
            session = self.driver.session
            session.scene = dataclasses.replace(session.scene, camera=Camera())

        def action_selection(self) -> None:
            session = self.driver.session
            session.scene = apply(session.scene, ToggleSelection(), settings)

        def action_print(self) -> None:
            out = Path(self.options.out_dir)
            path = out / time.strftime("explore-%Y%m%d-%H%M%S.png")

            def done(image: Any, error: str | None) -> None:
                if error is not None:
                    Clock.schedule_once(lambda _dt: self.say(f"touchframe: print image failed: {error}"))
                    return
                from renderers.png import write_png

                try:
                    out.mkdir(parents=True, exist_ok=True)
                    write_png(path, image, dpi=300.0)
                    line = f"touchframe: saved the print image {path} ({image.shape[1]}x{image.shape[0]})"
                except OSError as exc:
                    line = f"touchframe: cannot write {path}: {exc.strerror or exc}"
                Clock.schedule_once(lambda _dt: self.say(line))

            self.worker.request_print(self.driver.snapshot(self._now()), done, tuple(Window.size))

        def action_record(self) -> None:
            if self.recording is not None:
                self.say("touchframe: " + self.recording.close(self._now()))
                self.recording = None
                return
            out = Path(self.options.out_dir)
            try:
                out.mkdir(parents=True, exist_ok=True)
            except OSError as exc:
                self.say(f"touchframe: cannot record into {out}: {exc.strerror or exc}")
                return
            self._start_recording(out / time.strftime("recording-%Y%m%d-%H%M%S.jsonl"))

        def action_pause(self) -> None:
            if self.clock is None or not self.is_replay:
                return
            now = time.monotonic()
            (self.clock.resume if self.clock.paused_at is not None else self.clock.pause)(now)

        def action_quit(self) -> None:
            self.stop()

        # -- recording -------------------------------------------------------------------------
        def _start_recording(self, path: Path) -> None:
            from touchframe.app.recording import Recording

            try:
                self.recording = Recording(path, self.driver.session.surface, self._now(),
                                           {"spec": device})
            except OSError as exc:
                self.say(f"touchframe: cannot record to {path}: {exc.strerror or exc}")
                return
            self.say(f"touchframe: recording to {path}")

        def _record(self, c: Contact) -> None:
            if self.recording is not None:
                self.recording.write(c)

        def _save_snapshot(self, t: float) -> None:
            import numpy as np
            from kivy.graphics.opengl import GL_RGB, GL_UNSIGNED_BYTE, glReadPixels

            from renderers.png import write_png

            w, h = Window.size
            data = glReadPixels(0, 0, w, h, GL_RGB, GL_UNSIGNED_BYTE)
            image = np.frombuffer(data, dtype=np.uint8).reshape(h, w, 3)[::-1]
            folder = Path(self.options.snapshot_dir or self.options.out_dir)
            folder.mkdir(parents=True, exist_ok=True)
            write_png(folder / f"snap-{t:06.2f}.png", image)
            snap = self.driver.snapshot(t)  # what the picture shows, for whoever checks it
            (folder / f"snap-{t:06.2f}.json").write_text(json.dumps(snap.scene.to_json(snap.state)))

    app_ref = ExplorerApp(options)
    return app_ref


def leaked_threads() -> list[str]:
    """Threads other than the main one still alive (the tests' clean-exit check)."""
    return [t.name for t in threading.enumerate() if t is not threading.main_thread() and t.is_alive()]
