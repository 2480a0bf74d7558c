"""Frames of the explorer, offscreen on EGL: progressive preparation, one image per snapshot.

Why progressive: extracting the sample's iso-surfaces at full resolution takes ~1.1 s on
llvmpipe (2 cores), reading its volumes ~0.7-1.4 s. The first frame should not wait for all
of it, so ``FrameMaker.stages`` first prepares the scene at voxel stride 2 (an 8x smaller
grid: ~0.6 s), then at full detail; ``prepare_next`` runs one stage at a time and whoever drives
it (the render thread, the headless replay) draws frames in between.

Big tractograms: their points are read during the first stage with the read's
progress in ``on_progress`` (the window's progress line); the selection index of each fiber set
is built in a background thread started after the first frame (``start_indexes``; numpy
releases the GIL, so the explorer stays usable while it builds), and a selection asked for
before it is done waits for that build with ``index_progress`` on the progress line.

One frame (``frame``) is the renderer's picture at 1x plus the gesture hints drawn over it by
``renderers.overlay`` (the frame band, icons, plane lines, boxes), unless the window draws them
itself at input rate (``overlay_in_frames``, ``window_overlay``);
the print image (``print_image``) is ``touchframe render``'s: 2x supersampling, no hints.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from renderers import registry
from renderers.base import FrameState, RendererError, RenderScene
from renderers.frame import OffscreenFrame
from renderers.gl import GLContext
from renderers.overlay import OverlayPainter
from renderers.view import View
from touchframe.camera import Projection
from touchframe.commands.explorer.hold import FULL_DETAIL
from touchframe.commands.explorer.loop import Snapshot
from touchframe.commands.render_job import clip_fibers, draw, select_fibers
from touchframe.commands.scene_inputs import render_scene
from touchframe.commands.sizes import DEFAULT_SIZE
from touchframe.data.from_toml import SceneSpec
from touchframe.instrument import HINTS, NULL, READBACK, Observer
from touchframe.scene import Bounds, Scene
from touchframe.settings import Settings

PREVIEW_STRIDE = 2
"""Voxel stride of the first, quick preparation (full detail follows)."""


PARTS = ("select", "render", "hints+read")
"""The last frame's parts that ``FrameMaker.frame`` times in ``FrameMaker.timings``
(``worker.Rendered.parts``): the render thread's frame, part by part."""


class Abandoned(Exception):
    """A frame given up between two passes (``FrameMaker.frame(abandon=...)``)."""


class _PassGate:
    """The renderer's observer: before each pass it asks ``abandon`` whether the frame is still
    wanted, and raises ``Abandoned`` if not. Why through the observer: it is the one hook a
    renderer already calls at each pass boundary, where GL state is between passes, so no
    renderer needs to know about abandoning (the print path's frames are never abandoned)."""

    def __init__(self, maker: FrameMaker) -> None:
        self.maker = maker

    @contextmanager
    def span(self, name: str) -> Iterator[None]:
        abandon = self.maker.abandon
        if abandon is not None and abandon():
            raise Abandoned(name)
        with self.maker.observer.span(name):
            yield
            self.maker.settle()  # the pass's pixels done, the GIL free meanwhile

    def mark(self, name: str, **values: Any) -> None:
        self.maker.observer.mark(name, **values)


class IndexStopped(Exception):
    """A background index build given up because the frame maker is being released."""


@dataclass
class FrameMaker:
    """A renderer on its own EGL context, drawing snapshots of one scene spec."""

    spec: SceneSpec
    bounds: Bounds
    renderer_name: str = registry.DEFAULT
    settings: Settings = field(default_factory=Settings)
    stages: tuple[int, ...] = (PREVIEW_STRIDE, 1)
    gl: GLContext | None = None
    renderer: Any = None
    keep_preview: bool = False
    """Keep the preview level's renderer for frames during a gesture (``frame(coarse=True)``)."""
    preview: Any = None
    painter: Any = None
    render_scene: RenderScene | None = None
    stage: int = 0
    """How many of ``stages`` are prepared (0: nothing to draw yet)."""
    timings: dict[str, float] = field(default_factory=dict)
    """Seconds per preparation stage (``prepare:stride2``, …) and of the last frame's parts."""
    _indexes: dict[str, Any] = field(default_factory=dict)
    _print_frame: OffscreenFrame | None = None
    on_progress: Callable[[str], None] | None = None
    """Told what a long step is doing (reading a tractogram: its percentage); the worker puts it
    on the progress line."""
    _index_threads: dict[str, threading.Thread] = field(default_factory=dict)
    _index_stop: threading.Event = field(default_factory=threading.Event)
    """Set by ``release``: the background index builds give up at their next step (``_build_index``)."""
    approximate: tuple[str, ...] = ()
    """Fiber sets whose last frame's selection came from a display prefix (``select_fibers``)."""
    overlay_in_frames: bool = True
    """Draw the overlay into each frame (``explore --headless``, tests); the window draws it
    itself at input rate (``window_overlay``), so its frames skip that pass."""
    software: bool = False
    """The context is a software rasterizer (llvmpipe): ``settle`` waits with the GIL released."""
    _settling: bool = False
    """The frame being drawn is a moving one on a software rasterizer (``settle``)."""
    observer: Observer = NULL
    """Told the frame's stages (``touchframe.instrument``): the renderer's passes (it is the
    renderers' observer too), the hints, the read-back."""
    abandon: Callable[[], bool] | None = None
    """While a frame that may be given up is drawn (``frame(abandon=...)``): true when it is no
    longer wanted (a gesture started), asked before each pass."""
    pending_style: dict[str, str] | None = None
    """``[style]`` keys the window's keys set (``fibers``, ``clip``), applied on the render
    thread before its next frame (``restyle``): one assignment from the window's thread."""

    def _create_renderer(self) -> Any:
        renderer = registry.create(self.renderer_name)
        if hasattr(renderer, "observer"):  # a renderer from an entry point may offer no hook
            renderer.observer = _PassGate(self)
        return renderer

    def open(self) -> None:
        """The context and the renderer (an unknown name is a one-line ``RendererError``)."""
        from renderers.isosurface.cpu import software_rasterizer

        self.renderer = self._create_renderer()
        self.gl = GLContext.create()
        self.painter = OverlayPainter(self.gl)
        self.software = software_rasterizer(self.gl.ctx.info.get("GL_RENDERER", ""))

    def settle(self) -> None:
        """In a moving frame on a software rasterizer, wait for the GL work queued so far with
        the GIL released (``renderers.gl.finish_without_gil``): after each pass and before the
        read-back, so that the wait for the rasterizer threads, which the next pass's first call
        or the read-back would sit out holding the GIL, lets the window thread tick (its 2-D
        previews, the input). The same work in the same order: the same pixels.

        Why moving frames only: a finish per pass gives up the overlap of one pass's CPU work
        with the previous one's rasterization. Measured beside a 60 Hz ticking thread (load
        3-4): a moving frame (440x360, coarse) 61-71 ms either way, the ticks' median gap 25 ->
        17 ms; a full-detail frame (880x720) 1-5 % slower (215 -> 218, 398 -> 416 ms), and
        ``still_frame_ms`` must not grow, so still frames wait as before. On a GPU nothing (a
        finish per pass would stall its pipeline)."""
        if self._settling and self.gl is not None:
            self.gl.finish_released()

    @property
    def detail(self) -> str:
        if self.stage == 0:
            return "loading"
        stride = self.stages[self.stage - 1]
        return FULL_DETAIL if stride == 1 else f"preview (voxel stride {stride})"

    @property
    def done(self) -> bool:
        return self.stage >= len(self.stages)

    def prepare_next(self) -> str:
        """Prepare the next stage; returns what it did (for the progress line)."""
        assert self.gl is not None, "open() first"
        stride = self.stages[self.stage]
        started = time.perf_counter()
        self._report_reads()
        scene = render_scene(self.spec, self.bounds, stride=stride)
        loaded = time.perf_counter()
        if self.keep_preview and self.stage > 0 and self.preview is None:
            # the coarse level stays for frames during a gesture; the full one is a second renderer
            self.preview, self.renderer = self.renderer, self._create_renderer()
        self.renderer.prepare(self.gl, scene)
        if self.preview is not None and self.stage == 1 and hasattr(self.preview, "index_meshes"):
            self.preview.index_meshes()  # its frames are the moving ones: the G-buffer's vertex work / ~2
        self.gl.ctx.finish()
        self.render_scene = scene
        self.stage += 1
        made = sum(getattr(s, "made_s", 0.0) for s in (*scene.surfaces, scene.slice_surface))  # lazy voxels
        self.timings[f"load:stride{stride}"] = loaded - started + made
        self.timings[f"prepare:stride{stride}"] = time.perf_counter() - loaded - made
        return f"iso-surfaces ready ({self.detail}) in {time.perf_counter() - started:.1f} s"

    def _report_reads(self) -> None:
        """Route each tractogram file's read progress to ``on_progress`` (once per file)."""
        if self.on_progress is None:
            return
        for t in self.spec.tractograms:
            opened = self.spec.tractogram_file(t.path)
            if opened.progress is None and not opened.loaded:
                opened.progress = lambda f, name=t.path.name, say=self.on_progress: say(
                    f"reading {name}: {100 * f:.0f} %")

    def start_indexes(self) -> None:
        """Build each fiber set's selection index in a background thread (once per set)."""
        if self.render_scene is None:
            return
        from touchframe.fibers.index import FiberIndex

        for fs in self.render_scene.fibers:
            if fs.name in self._indexes or not fs.tractogram.n_streamlines:
                continue
            index = self._indexes[fs.name] = FiberIndex(fs.tractogram, progress=self._check_index_stop)
            thread = threading.Thread(target=self._build_index, args=(index,),
                                      name=f"touchframe-index-{fs.name}", daemon=True)
            self._index_threads[fs.name] = thread
            thread.start()

    def _check_index_stop(self, fraction: float) -> None:
        """The indexes' ``progress``: told after each of a grid build's walks, it ends the build
        (``IndexStopped``, before the grid is saved) once ``release`` asked the builds to stop."""
        if self._index_stop.is_set():
            raise IndexStopped(fraction)

    def _build_index(self, index: Any) -> None:
        """A background thread's work: ``FiberIndex.build_all``, unless ``release`` stops it."""
        try:
            index.build()
            if not self._index_stop.is_set():
                index.build_all()  # the display prefix's index (the grid is built: no second build)
        except IndexStopped:
            pass

    def stop_indexes(self) -> None:
        """Stop the background index builds and wait for their threads: a short session (a
        replay of a few seconds) ends before the sample's indexes are built, and a thread left
        running at exit would still be writing the grid's cache file, or be killed mid-walk."""
        self._index_stop.set()
        for thread in self._index_threads.values():
            thread.join()
        self._index_threads.clear()
        self._index_stop.clear()  # a stopped index builds on its first query, should one come

    @property
    def index_progress(self) -> str | None:
        """The progress line while a selection index builds in the background, else None."""
        building = [name for name, t in self._index_threads.items() if t.is_alive()]
        if not building:
            return None
        n = sum(self._indexes[name].tractogram.n_streamlines for name in building)
        return f"building the selection index ({n:,} streamlines; a selection waits for it)…"

    def projection(self, scene: Scene, size: tuple[int, int]) -> Projection:
        return Projection(scene.camera, self.bounds.center, self.bounds.radius, size[0] / size[1],
                          self.settings.fov_deg)

    def restyle(self) -> None:
        """Apply ``pending_style``: the spec's style, and the fiber sets redone for a new
        ``fibers`` (only they: the surfaces stay prepared), on every prepared renderer."""
        import dataclasses

        from touchframe.commands.scene_inputs import fiber_sets
        from touchframe.data.from_toml import with_style

        pending, self.pending_style = self.pending_style, None
        if not pending:
            return
        self.spec = with_style(self.spec, pending)
        if self.render_scene is None or self.gl is None:
            return
        scene = self.render_scene
        fibers = tuple(fiber_sets(self.spec, scene.surfaces)) if "fibers" in pending else scene.fibers
        style = dataclasses.replace(scene.style, clip=self.spec.style.clip)  # clip: pieces per frame
        self.render_scene = dataclasses.replace(scene, fibers=fibers, style=style)
        for renderer in (self.renderer, self.preview):
            if renderer is not None:
                renderer.prepare(self.gl, self.render_scene)

    def state(self, snap: Snapshot, hints: bool = True) -> FrameState:
        assert self.render_scene is not None
        if self.pending_style:
            self.restyle()
        t0 = time.perf_counter()
        waiting = self.index_progress
        if waiting is not None and snap.scene.selection_mode and self.on_progress is not None:
            self.on_progress(waiting)
        moving = snap.state != "Idle"
        approximate: list[str] = []
        selected = select_fibers(snap.scene, self.render_scene, self._indexes, moving, approximate)
        clipped = clip_fibers(snap.scene, self.render_scene, selected)
        self.timings["select"] = time.perf_counter() - t0
        if self.on_progress is not None and bool(approximate) != bool(self.approximate):
            # the hint, once per gesture, until the exact answer (said once too)
            self.on_progress(f"selection approximate while moving ({', '.join(approximate)}: the "
                             "first streamlines of the display order); exact on release"
                             if approximate else "selection exact")
        self.approximate = tuple(approximate)
        return FrameState.from_scene(snap.scene, overlay=snap.overlay if hints else None, selected=selected,
                                     moving=hints and moving, clipped=clipped,  # a gesture runs
                                     approximate=hints and bool(approximate))

    def frame(self, snap: Snapshot, size: tuple[int, int], top_first: bool = True, coarse: bool = False,
              abandon: Callable[[], bool] | None = None) -> np.ndarray | None:
        """(H, W, 3) uint8: the snapshot at 1x with the gesture hints; rows top first, or in GL's
        order (bottom first, what a kivy texture takes without a copy) with ``top_first=False``.
        ``coarse``: draw the preview level when there is one (during a gesture). ``abandon``:
        asked before each pass; when it says so the frame is given up and None comes back."""
        self.abandon = abandon
        self._settling = self.software and coarse
        try:
            return self._frame(snap, size, top_first, coarse)
        except Abandoned:
            return None
        finally:
            self.abandon, self._settling = None, False

    def _frame(self, snap: Snapshot, size: tuple[int, int], top_first: bool, coarse: bool) -> np.ndarray:
        assert self.gl is not None and self.render_scene is not None, "prepare_next() first"
        w, h = size
        state = self.state(snap)
        t0 = time.perf_counter()
        renderer = self.preview if coarse and self.preview is not None else self.renderer
        targets = self.gl.targets
        targets.resize((w, h), (w, h))
        renderer.resize(w, h)
        view = View.from_projection(self.projection(snap.scene, size), w, h, 1.0, state)
        framebuffer = targets.framebuffer(renderer.output_targets)
        try:
            renderer.render(view, framebuffer)
        except RendererError:
            if renderer is self.renderer:
                raise
            self.preview = None  # its meshes were evicted from the extractor's cache: full level only
            renderer.release()
            return self._frame(snap, size, top_first, False)
        t1 = time.perf_counter()
        framebuffer, _ = self._offscreen().resolved(renderer, framebuffer, 1, size)  # one-channel ink -> RGB
        if self.painter is not None and self.overlay_in_frames:
            with self.observer.span(HINTS):
                self.painter.draw(view, framebuffer)
        data = bytearray(w * h * 3)  # writable: kivy's blit_buffer takes a writable buffer only
        with self.observer.span(READBACK):
            self.settle()
            framebuffer.read_into(data, viewport=(0, 0, w, h), components=3, alignment=1)
        t2 = time.perf_counter()
        self.timings["render"] = t1 - t0
        self.timings["hints+read"] = t2 - t1
        self.start_indexes()  # after the first frame: the index never delays it
        image = np.frombuffer(data, dtype=np.uint8).reshape(h, w, 3)
        return image[::-1] if top_first else image

    def print_image(self, snap: Snapshot, size: tuple[int, int] = DEFAULT_SIZE, ssaa: int = 2) -> np.ndarray:
        """``touchframe render``'s picture of the snapshot: supersampled, without hints, red/cyan
        when the scene's ``[style] anaglyph`` asks for it: ``touchframe.commands.render_job.draw``, the step
        of
        ``touchframe render`` after loading and preparing (both eyes through ``OffscreenFrame.render``,
        so they share the cyclopean decisions)."""
        assert self.gl is not None and self.render_scene is not None, "prepare_next() first"
        return draw(self._offscreen(), self.renderer, self.render_scene, self.projection(snap.scene, size),
                    size, ssaa, self.state(snap, hints=False))

    def _offscreen(self) -> OffscreenFrame:
        """The frame that resolves a picture (``frame``) and draws the print image, made on first use."""
        if self._print_frame is None:
            self._print_frame = OffscreenFrame(self.gl)
        return self._print_frame

    def warnings(self) -> list[str]:
        scene_warnings = self.render_scene.warnings if self.render_scene is not None else []
        return list(dict.fromkeys([*scene_warnings, *getattr(self.renderer, "warnings", [])]))

    def release(self) -> None:
        self.stop_indexes()
        if self._print_frame is not None:
            self._print_frame.release()
            self._print_frame = None
        if self.painter is not None:
            self.painter.release()
            self.painter = None
        if self.renderer is not None:
            self.renderer.release()
        if self.preview is not None:
            self.preview.release()
            self.preview = None
        if self.gl is not None:
            self.gl.release()
            self.gl = None
