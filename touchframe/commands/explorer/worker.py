"""The render thread: the newest snapshot in, the newest image out; never blocks the window.

Why a thread with its own EGL context (and not kivy's): every slow thing the explorer does is
GL or numpy work — reading volumes (~1 s), GPU marching cubes (~1.1 s at full detail on
llvmpipe), building a fiber index, a frame (~80-190 ms at 880x720) — and in the window's thread
each would stop input for that long. Here the window thread only hands over snapshots
(``submit``) and picks up finished images (``take``). moderngl keeps the GIL during a GL call,
so the window thread still waits for the odd long call, but for a fraction of what the same
work in the window's thread would stop it.

Only the newest snapshot is kept: when frames are slower than input, intermediate states are
skipped, never queued (the latency stays one frame, not a growing backlog). An image carries
the snapshot it shows, so the window (and ``bench app``) know which time it is of.
"""

from __future__ import annotations

import dataclasses
import os
import threading
import time
import traceback
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from touchframe.commands.explorer.frames import PARTS, FrameMaker
from touchframe.commands.explorer.loop import Snapshot
from touchframe.commands.sizes import DEFAULT_SIZE
from touchframe.instrument import WAIT


@dataclass(frozen=True)
class Rendered:
    snapshot: Snapshot
    image: np.ndarray
    size: tuple[int, int]
    detail: str
    done_at: float
    """``time.perf_counter()`` when the image was read back."""
    render_s: float
    """Seconds of the whole frame (selection, render, hints, read-back)."""
    parts: dict[str, float] = field(default_factory=dict)
    """Seconds of its parts: ``select`` (fiber selection), ``render``, ``hints+read``."""
    approximate: tuple[str, ...] = ()
    """Fiber sets whose selection in this frame came from a display prefix (a finger moves on a
    big tractogram): the window's overlay marks the regions "≈" while this frame is up."""
    reused: bool = False
    """The last frame's image again, for a snapshot whose picture is the same (only the overlay,
    which the window draws itself, changed): nothing was rendered, nothing needs a blit."""


@dataclass
class RenderWorker:
    """Owns a ``FrameMaker`` in a daemon-free thread; ``close()`` joins it."""

    maker: FrameMaker
    size: tuple[int, int] = DEFAULT_SIZE
    top_first: bool = True
    """Row order of the images (False: GL's, for a kivy texture)."""
    moving_scale: float = 1.0
    """Below 1: while a gesture runs (the state is not Idle), render at this fraction of the size
    with the preview level's meshes (``FrameMaker.keep_preview``); when the hand stops, full size
    and detail. Measured on llvmpipe (sample, 880x720, loaded 2-core machine): 1200 ms a full
    frame, 450 ms at 0.5 size, 220 ms at 0.5 size with the stride-2 meshes: ~5x the fps while
    dragging, and the still picture is always the full one."""
    progress: str = "starting"
    error: str | None = None
    frames: int = 0
    abandoned: int = 0
    """Full-detail frames given up between passes because a gesture started: a still frame must
    not stand between a finger and its first moving frame."""
    trackball_points: np.ndarray | None = None
    """Scene points the window's trackball preview fits its map to (``trackball``), set on the
    render thread after the first frame (reading them must not delay it); None until then."""
    _pending: Snapshot | None = None
    _pending_size: tuple[int, int] | None = None
    _print_requests: list[tuple[Snapshot, Any, tuple[int, int]]] = field(default_factory=list)
    _result: Rendered | None = None
    _last_drawn: tuple[int, tuple[int, int], str] | None = None
    _published: Rendered | None = None
    """The last frame handed to ``take`` (whether taken or not): what ``_same_picture`` compares."""
    _cond: threading.Condition = field(default_factory=threading.Condition)
    _stop: bool = False
    _thread: threading.Thread | None = None

    def start(self) -> None:
        self._thread = threading.Thread(target=self._run, name="touchframe-render")
        self._thread.start()

    def submit(self, snap: Snapshot, size: tuple[int, int] | None = None) -> None:
        """The snapshot to draw next (replaces one not yet drawn)."""
        with self._cond:
            self._pending = snap
            if size is not None:
                self._pending_size = size
            self._cond.notify()

    def request_print(self, snap: Snapshot, done: Any, size: tuple[int, int] | None = None) -> None:
        """A print image of ``snap`` at ``size`` (default: the frames' size); ``done(image or None,
        error or None)`` is called from the render thread."""
        with self._cond:
            self._print_requests.append((snap, done, size or self._pending_size or self.size))
            self._cond.notify()

    def take(self) -> Rendered | None:
        """The newest finished image not taken yet."""
        with self._cond:
            result, self._result = self._result, None
            return result

    def wait_idle(self, seq: int, timeout: float = 30.0) -> bool:
        """Wait until an image of a snapshot ``>= seq`` at full detail exists (tests, bench)."""
        deadline = time.monotonic() + timeout
        with self._cond:
            while True:
                drawn = self._last_drawn
                # nothing left to draw: no snapshot pending, or the pending one is the drawn one
                # (the same ``seq`` submitted again stays pending, and is never drawn twice)
                if self.error or (drawn is not None and drawn[0] >= seq and self.maker.done
                                  and not self._wanted()):
                    return self.error is None
                left = deadline - time.monotonic()
                if left <= 0:
                    return False
                self._cond.wait(min(left, 0.05))

    @property
    def alive(self) -> bool:
        return self._thread is not None and self._thread.is_alive()

    def close(self, timeout: float = 10.0) -> None:
        with self._cond:
            self._stop = True
            self._cond.notify_all()
        if self._thread is not None:
            self._thread.join(timeout)

    # -- the thread --------------------------------------------------------------------------

    def _run(self) -> None:
        maker = self.maker
        try:
            self.progress = "opening OpenGL (EGL) and reading the scene…"
            maker.on_progress = self._say
            maker.open()
            while not self._stop:
                if not maker.done:
                    stage = "full detail" if maker.stage else "preview"
                    self.progress = f"extracting iso-surfaces ({stage})…"
                    self.progress = maker.prepare_next()
                    self._last_drawn = None  # redraw the current snapshot with the new detail
                if not self._step(block=maker.done):
                    break
        except Exception as exc:  # reported in the window, one line; the app keeps its input
            if os.environ.get("TOUCHFRAME_DEBUG"):
                traceback.print_exc()
            self.error = f"{type(exc).__name__}: {str(exc).splitlines()[0] if str(exc) else ''}"
            self.progress = f"render error: {self.error}"
        finally:
            maker.release()
            with self._cond:
                self._cond.notify_all()

    def _say(self, text: str) -> None:
        """The maker's progress (a tractogram read, the index a selection waits for)."""
        self.progress = text

    def _step(self, block: bool) -> bool:
        """Draw what is pending (or wait for it); False when asked to stop."""
        with self._cond:
            with self.maker.observer.span(WAIT):  # the render thread idle until a snapshot comes
                while block and not self._stop and not self._print_requests and not self._wanted():
                    self._cond.wait(0.5)
            if self._stop:
                return False
            prints, self._print_requests = self._print_requests, []
            snap = self._pending if self._wanted() else None
            self._pending = None
            size = self._render_size(snap) if snap is not None else self.size
        for psnap, done, psize in prints:
            try:
                done(self.maker.print_image(psnap, psize), None)
            except Exception as exc:
                done(None, str(exc).splitlines()[0] if str(exc) else type(exc).__name__)
        if snap is not None and self._same_picture(snap, size):
            self._publish(dataclasses.replace(self._published, snapshot=snap, done_at=time.perf_counter(),
                                              reused=True), size)
            return True
        if snap is not None:
            started = time.perf_counter()
            moving = self._moving(snap)
            image = self.maker.frame(snap, size, top_first=self.top_first, coarse=moving,
                                     abandon=None if moving else self._gesture_pending)
            now = time.perf_counter()
            if image is None:  # a gesture started: the moving frame of its snapshot comes next
                self.abandoned += 1
                return True
            parts = {k: self.maker.timings[k] for k in PARTS if k in self.maker.timings}
            self._publish(Rendered(snap, image, size, self.maker.detail, now, now - started, parts,
                                   self.maker.approximate), size)
            if self.trackball_points is None:
                self.trackball_points = self._read_trackball_points()
        return True

    def _publish(self, rendered: Rendered, size: tuple[int, int]) -> None:
        with self._cond:
            self._result = self._published = rendered
            self._last_drawn = (rendered.snapshot.seq, size, self.maker.detail)
            self.frames += not rendered.reused
            self._cond.notify_all()

    def _same_picture(self, snap: Snapshot, size: tuple[int, int]) -> bool:
        """The last frame already is ``snap``'s picture: the frames carry no overlay (the window
        draws it) and the scene, its moving or still look, the size, the detail and the style are
        those of that frame. Why: a touch's hints change without the scene (a finger down on the
        band, an undecided gesture), and a frame drawn for them only delays the frame that moves."""
        last = self._published
        if last is None or self.maker.overlay_in_frames or self.maker.pending_style:
            return False
        still = (last.snapshot.state == "Idle") == (snap.state == "Idle")
        return (last.snapshot.scene == snap.scene and still and tuple(last.size) == tuple(size)
                and last.detail == self.maker.detail)

    def _read_trackball_points(self) -> np.ndarray:
        """``trackball.sample_points`` of what the scene shows (empty when that cannot be read:
        the trackball preview is then left out, the frames are not)."""
        from touchframe.commands.explorer.trackball import sample_points
        from touchframe.data.shown import shown_points

        try:
            return sample_points(shown_points(self.maker.spec))
        except (OSError, ValueError):
            return np.empty((0, 3))

    def _wanted(self) -> bool:
        snap = self._pending
        if snap is None:
            return False
        return self._last_drawn != (snap.seq, self._render_size(snap), self.maker.detail)

    def _gesture_pending(self) -> bool:
        """A full-detail frame in progress is in the way: a gesture's snapshot waits (or a stop)."""
        pending = self._pending
        return self._stop or (pending is not None and self._moving(pending))

    def _moving(self, snap: Snapshot) -> bool:
        return self.moving_scale < 1.0 and snap.state != "Idle"

    def _render_size(self, snap: Snapshot) -> tuple[int, int]:
        """The window's size, times ``moving_scale`` during a gesture (the window stretches it)."""
        w, h = self._pending_size or self.size
        if self._moving(snap):
            return max(16, round(w * self.moving_scale)), max(16, round(h * self.moving_scale))
        return w, h
