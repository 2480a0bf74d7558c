"""The kivy side of the explorer window: the App and its picture widget, at module level.

Importing this module *is* opening the window: kivy reads its ``Config`` and creates the
window when ``kivy.core.window`` is first imported. So only ``window.run_window`` imports it,
after ``window.configure_kivy`` has set the size and the rest, and nothing else in the package
does: the headless path, ``--help`` and the tests of the logic never load kivy. That is also why
the kivy imports stand at this module's top, not inside functions: the module boundary is the
lazy import, and the classes can be plain module-level classes that take their collaborators
(an ``explorer.Explorer``: loop, worker, recorder, snapshot hold, mouse emulator) as arguments.

What is left here needs kivy: the widgets, the 60 Hz Clock tick, window and key events, the
texture (``gl_bridge``) and reading the window's pixels for a snapshot.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Any

import numpy as np
from kivy.app import App
from kivy.clock import Clock
from kivy.core.window import Keyboard, Window
from kivy.graphics import Color, MatrixInstruction, PopMatrix, PushMatrix, Rectangle
from kivy.graphics.transformation import Matrix
from kivy.uix.floatlayout import FloatLayout
from kivy.uix.label import Label
from kivy.uix.widget import Widget

from touchframe.commands.explorer import keys
from touchframe.commands.explorer.explorer import Explorer
from touchframe.commands.explorer.gl_bridge import FrameTexture
from touchframe.commands.explorer.hold import FULL_DETAIL
from touchframe.commands.explorer.overlay_canvas import OverlayCanvas
from touchframe.commands.explorer.preview import Affine, Similarity, same_but_camera, scene_similarity
from touchframe.commands.explorer.trackball import scene_map
from touchframe.commands.explorer.window_overlay import WindowOverlay
from touchframe.events import DOWN, MOVE, UP
from touchframe.instrument import BLIT, FRAME, INPUT, OVERLAY, PREVIEW, SCENE, START, TICK, TRACKBALL

TICK_HZ = 60.0


def window_size() -> tuple[int, int]:
    """The window's size in px now (the configured one, or the screen's when fullscreen)."""
    return tuple(Window.size)  # type: ignore[return-value]


class Surface3D(Widget):  # type: ignore[misc]
    """The picture; its touches go to ``on_touch(touch, kind)`` (the app, which may ignore them)."""

    def __init__(self, on_touch: Callable[[Any, str], bool], **kwargs: Any) -> None:
        super().__init__(**kwargs)
        self._on_touch = on_touch

    def on_touch_down(self, touch: Any) -> bool:
        return self._on_touch(touch, DOWN)

    def on_touch_move(self, touch: Any) -> bool:
        return self._on_touch(touch, MOVE)

    def on_touch_up(self, touch: Any) -> bool:
        return self._on_touch(touch, UP)


class ExplorerApp(App):  # type: ignore[misc]
    """Not a dataclass: kivy's ``EventDispatcher`` must stay hashable and keep its __init__."""

    def __init__(self, explorer: Explorer) -> None:
        super().__init__()
        self.explorer = explorer
        self.options = explorer.options
        self.failure: str | None = None
        self.shown_seq = -1
        """``seq`` of the snapshot whose frame is on screen (-1: none yet)."""
        self.shown_detail = ""
        """``detail`` of the frame on screen (``""``: none yet)."""
        self._t0 = time.monotonic()
        self._tex = FrameTexture()
        self._event: Any = None
        self.first_frame_s: float | None = None
        """Seconds from the app's start to its first frame on screen, and to full detail."""
        self.full_detail_s: float | None = None
        self._frame: Any = None
        """The ``worker.Rendered`` on screen (None: none yet)."""
        self.preview: Similarity = Similarity()
        """The exact 2-D map the frame on screen is drawn with (identity: as rendered, or moved
        by the trackball's approximate map)."""
        self.trackball: Affine | None = None
        """The trackball preview's approximate map the frame is drawn with (None: none)."""
        self._drawn_map: tuple[Affine, tuple[int, int]] | None = None
        self._trackball_for: tuple[int, int] | None = None
        """(frame seq, snapshot seq) that ``trackball`` was fitted for: one fit per new pair."""
        self.overlay = WindowOverlay(explorer.worker.maker.bounds, explorer.settings.fov_deg)
        self.shows_seq = -1
        """``seq`` of the snapshot whose scene the screen reflects (the frame's, or a preview's)."""
        self.title = "touchframe explore"

    def now(self) -> float:
        """Source time now."""
        return self.explorer.now(time.monotonic())

    # -- kivy ----------------------------------------------------------------------------------
    def build(self) -> Widget:
        root = FloatLayout()
        self.picture = Surface3D(self.touch)
        with self.picture.canvas:
            Color(1, 1, 1, 1)
            PushMatrix()
            self._matrix = MatrixInstruction()  # the preview's 2-D map (identity: the frame as is)
            self.rect = Rectangle(pos=(0, 0), size=Window.size)
            PopMatrix()
        self.overlay_canvas = OverlayCanvas()  # the newest snapshot's hints, over the moved frame
        self.picture.canvas.add(self.overlay_canvas.context)
        Window.clearcolor = (1, 1, 1, 1)  # paper where a moved frame leaves the window uncovered
        root.add_widget(self.picture)
        self.info = Label(text="", color=(0.1, 0.1, 0.1, 1), font_size="14sp", halign="left",
                          valign="bottom", size_hint=(1, None), height=60, pos=(10, 4))
        self.info.bind(size=lambda w, s: setattr(w, "text_size", s))
        root.add_widget(self.info)
        self.help = Label(text=keys.help_text(self.explorer.emulator is not None), color=(0, 0, 0, 1),
                          font_name="RobotoMono-Regular", font_size="13sp", halign="left",
                          valign="top", opacity=0)
        self.help.bind(size=lambda w, s: setattr(w, "text_size", (s[0] - 40, s[1] - 40)))
        root.add_widget(self.help)
        Window.bind(on_key_down=self._key, on_resize=self._resized)
        return root

    def on_start(self) -> None:
        self.explorer.start(time.monotonic())
        self._event = Clock.schedule_interval(self._tick, 1.0 / TICK_HZ)
        self.options.observer.mark(START, app=self)

    def on_stop(self) -> None:
        self.shutdown()

    def shutdown(self) -> None:
        """Idempotent: render thread joined, device stopped, recording closed."""
        ev = getattr(self, "_event", None)
        if ev is not None:
            ev.cancel()
            self._event = None
        self.explorer.close(time.monotonic())

    # -- the frame loop ------------------------------------------------------------------------
    def _tick(self, _dt: float) -> None:
        ex, options, observer = self.explorer, self.options, self.options.observer
        t = ex.hold.source_time(self.now())
        if ex.hold.held is not None and ex.clock is not None:
            ex.clock.pause(time.monotonic())
        observer.mark(TICK, t=t)
        if self._event is None:  # the observer stopped the app (a bench's time limit)
            return
        with observer.span(INPUT):
            ex.driver.advance(t)
        with observer.span(SCENE):
            snap = ex.driver.snapshot(t)
        ex.worker.submit(snap, window_size())
        rendered = ex.worker.take()
        if rendered is not None and not rendered.reused:
            with observer.span(BLIT):
                self._tex.blit(rendered.image)
        if rendered is not None:
            self.rect.texture = self._tex.texture
            self.rect.size = Window.size
            self.shown_seq = rendered.snapshot.seq
            if self.first_frame_s is None:
                self.first_frame_s = time.monotonic() - self._t0
            if self.full_detail_s is None and rendered.detail == FULL_DETAIL:
                self.full_detail_s = time.monotonic() - self._t0
            self.shown_detail = rendered.detail
            self._frame = rendered
            ex.start_replay(time.monotonic())  # a replay starts now (else: already running)
        shows = self._move_frame(snap, rendered is not None)
        with observer.span(OVERLAY):
            self._draw_overlay(snap)
        if rendered is not None:
            observer.mark(FRAME, rendered=rendered, t=self.now() if ex.clock is not None else None,
                          shows=shows)
        elif shows is not None and ex.clock is not None:
            observer.mark(PREVIEW, shows=shows, t=self.now())
        shot = ex.hold.after_frame(self.shown_seq, self.shown_detail, snap.seq)
        if shot is not None:
            self.save_snapshot(shot)
            if ex.clock is not None:
                ex.clock.resume(time.monotonic())
        if ex.worker.error:
            self.failure = ex.worker.error
            self.stop()
            return
        if options.quit_after_replay and ex.is_replay and ex.driver.finished and not ex.hold.pending:
            self.stop()
            return
        text = ex.info_text(time.monotonic())
        if self.info.text != text:
            self.info.text = text

    def _move_frame(self, snap: Any, fresh: bool) -> Any:
        """Draw the frame on screen moved in 2-D to ``snap``'s camera: exactly when only a pan,
        zoom or turn about the view axis lies between them (``explorer.preview``), by the
        trackball's approximate map when the camera turned otherwise (``explorer.trackball``),
        else as rendered. Returns the snapshot the screen now reflects when that is newer, else
        None (``fresh``: the frame just came); a trackball preview reflects no state (marked
        ``TRACKBALL``)."""
        frame = self._frame
        if frame is None:
            return None
        sim = scene_similarity(frame.snapshot.scene, snap.scene, self.explorer.settings.fov_deg)
        target = snap if sim is not None else frame.snapshot  # back to the frame as it is: no newer state
        self.preview = sim if sim is not None else Similarity()
        mapping = self.preview.affine()
        self.trackball = self._trackball_map(frame.snapshot, snap) if sim is None else None
        if self.trackball is not None:
            mapping = self.trackball
        size = tuple(Window.size)
        if self._drawn_map != (mapping, size):
            m, matrix = mapping.pixels(*size), Matrix()  # frame px -> window px
            matrix.set(flat=[m[0, 0], m[1, 0], 0, 0, m[0, 1], m[1, 1], 0, 0,
                             0, 0, 1, 0, m[0, 2], m[1, 2], 0, 1])
            self._matrix.matrix = matrix  # column-major, as GL's
            self._drawn_map = (mapping, size)
        if target.seq == self.shows_seq or (target is frame.snapshot and not fresh):
            return None
        self.shows_seq = target.seq
        return target

    def _trackball_map(self, shown: Any, snap: Any) -> Affine | None:
        """The trackball preview's map from the frame's snapshot to ``snap`` (None: no turn
        off the view axis, or no points yet), fitted once per new pair and timed (``TRACKBALL``)."""
        if self._trackball_for == (shown.seq, snap.seq):
            return self.trackball
        self._trackball_for = (shown.seq, snap.seq)
        if shown.scene.camera == snap.scene.camera or not same_but_camera(shown.scene, snap.scene):
            return None  # no turn: nothing to fit (and nothing timed)
        ex = self.explorer
        with self.options.observer.span(TRACKBALL):
            mapping = scene_map(shown.scene, snap.scene, ex.settings.fov_deg, ex.worker.trackball_points)
        if mapping is not None and ex.clock is not None:
            self.options.observer.mark(TRACKBALL, shows=snap, t=self.now())
        return mapping

    def _draw_overlay(self, snap: Any) -> None:
        """The overlay of ``snap`` on top of the (moved) frame, re-uploaded when its shapes
        changed; its regions marked "≈" while the frame on screen selected approximately."""
        approximate = bool(self._frame is not None and self._frame.approximate)
        vertices = self.overlay.vertices(snap, window_size(), approximate)
        if vertices is not None:
            self.overlay_canvas.show(vertices, window_size())

    def save_snapshot(self, t: float) -> None:
        """The window's pixels as they are now, saved as the picture of source time ``t``."""
        from kivy.graphics.opengl import GL_RGB, GL_UNSIGNED_BYTE, glReadPixels

        w, h = Window.size
        data = glReadPixels(0, 0, w, h, GL_RGB, GL_UNSIGNED_BYTE)
        self.explorer.write_snapshot(t, np.frombuffer(data, dtype=np.uint8).reshape(h, w, 3)[::-1])

    # -- input ---------------------------------------------------------------------------------
    def touch(self, touch: Any, kind: str) -> bool:
        w, h = Window.size
        is_mouse = "button" in touch.profile or touch.device == "mouse"
        self.explorer.pointer(is_mouse, getattr(touch, "button", "left"), int(touch.uid), kind,
                              touch.x / max(w, 1), 1.0 - touch.y / max(h, 1), time.monotonic())
        return True  # taken even when ignored (a device or a replay is the input)

    def _key(self, _window: Any, key: int, _scancode: int, codepoint: str | None, _mods: list) -> bool:
        name = codepoint or Keyboard.keycode_to_string(Keyboard, key) or ""
        action = keys.action_for(name) or keys.action_for(Keyboard.keycode_to_string(Keyboard, key) or "")
        if action is None:
            return False
        ACTIONS[action](self)
        return True

    def _resized(self, _window: Any, width: int, height: int) -> None:
        self.explorer.resize_mouse(width, height, time.monotonic())

    # -- actions (keys.BINDINGS) ---------------------------------------------------------------
    def action_help(self) -> None:
        self.help.opacity = 0 if self.help.opacity else 1

    def action_reset(self) -> None:
        self.explorer.reset_view()

    def action_selection(self) -> None:
        self.explorer.toggle_selection()

    def action_fibers(self) -> None:
        self.explorer.cycle_style("fibers")

    def action_clip(self) -> None:
        self.explorer.cycle_style("clip")

    def action_print(self) -> None:
        say = self.explorer.status.say

        def report(line: str) -> None:  # on the render thread: say it on the window's
            Clock.schedule_once(lambda _dt: say(line))

        self.explorer.request_print(time.monotonic(), window_size(), report)

    def action_record(self) -> None:
        self.explorer.toggle_record(time.monotonic())

    def action_pause(self) -> None:
        self.explorer.toggle_pause(time.monotonic())

    def action_quit(self) -> None:
        self.stop()


ACTIONS: dict[str, Callable[[ExplorerApp], None]] = {
    "help": ExplorerApp.action_help,
    "reset": ExplorerApp.action_reset,
    "selection": ExplorerApp.action_selection,
    "fibers": ExplorerApp.action_fibers,
    "clip": ExplorerApp.action_clip,
    "print": ExplorerApp.action_print,
    "record": ExplorerApp.action_record,
    "pause": ExplorerApp.action_pause,
    "quit": ExplorerApp.action_quit,
}
"""``keys.BINDINGS``'s action -> the app's method that does it: one table a grep finds, held to
exactly the bindings' actions by the window test."""
