"""One render, as a function: a scene, a camera and the output options in, a PNG and what happened out.

Why one function: ``render``, the explorer's print key and each batch task must make the same
picture of the same scene. ``touchframe render`` (``touchframe.commands.render.run``) is a thin
argparse wrapper around ``render``; each ``touchframe batch`` task calls it in a worker process
with a ``RenderRequest`` it built from a manifest row, so a cohort's figures are exactly the
pictures ``render`` makes of the same scene with the same flags.

Each call creates its own GL context (``GLContext.create``: EGL, offscreen) and releases it before
it returns, so a process may call it again and again (a Dask worker does) without leaking GPU
memory or inheriting another context. Lines meant for the user (a replay's warnings, the
iso-value notes, the scene's and renderer's warnings) go to ``report`` as they happen, and come
back in the result as well, for a batch's ``results.json``.
"""

from __future__ import annotations

import json
import math
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from touchframe.commands.sizes import DEFAULT_SIZE
from touchframe.console import UserError
from touchframe.data.scene_args import SceneRequest

DEFAULT_SSAA = 2
DEFAULT_DPI = 300.0


@dataclass(frozen=True)
class RenderRequest:
    """Everything one picture depends on, as plain values (picklable: a batch ships it to a worker).

    ``scene`` carries the scene items, ``--labels`` and ``--view``; ``camera`` (the JSON of
    ``replay --final``) and ``replay`` (a touch log) exclude each other."""

    out: Path | None = None
    """The PNG to write; None: only the picture comes back (``render_image``, the Python API)."""
    scene: SceneRequest = field(default_factory=SceneRequest)
    size: tuple[int, int] = DEFAULT_SIZE
    ssaa: int = DEFAULT_SSAA
    dpi: float = DEFAULT_DPI
    bw: bool = False
    renderer: str | None = None
    camera: str | None = None
    replay: str | None = None
    tile: int | None = None
    anaglyph: bool = False

    def problem(self) -> str | None:
        """Why these options cannot make a picture (one line), or None; checked before any work."""
        from renderers.frame import MAX_SSAA

        if not 1 <= self.ssaa <= MAX_SSAA:
            return f"--ssaa must be 1..{MAX_SSAA}, got {self.ssaa}"
        if not (math.isfinite(self.dpi) and self.dpi > 0):
            return f"--dpi must be positive, got {self.dpi}"
        if self.tile is not None and self.tile < 16:
            return f"--tile must be at least 16 px, got {self.tile}"
        if self.camera and self.replay:
            return "--camera and --replay exclude each other"
        return None


@dataclass(frozen=True)
class RenderResult:
    """What one ``render`` made: the file, how long it took, and what the user should hear."""

    path: Path | None
    size: tuple[int, int]
    ssaa: int
    dpi: float
    bw: bool
    renderer: str
    tiles: int
    anaglyph: bool
    seconds: float
    warnings: tuple[str, ...] = ()
    """The replay's, the scene's and the renderer's warnings, in the order they came."""
    notes: tuple[str, ...] = ()
    """Informational lines (the iso-values chosen by Otsu, …)."""
    memory: tuple[Any, ...] = ()
    """Every GPU buffer and texture with its bytes (``renderers.gl.memory_report``)."""

    def summary(self) -> str:
        """The ``wrote …`` line ``touchframe render`` prints."""
        width, height = self.size
        return (f"wrote {self.path}: {width}x{height} px{' 1-bit' if self.bw else ''}, {self.dpi:g} dpi, "
                f"ssaa {self.ssaa}, renderer {self.renderer}, {self.tiles} tile{'s' * (self.tiles != 1)}, "
                f"{'anaglyph, ' * self.anaglyph}{self.seconds:.2f} s")


def available_memory() -> int | None:
    """Bytes this process may still take: the kernel's ``MemAvailable``, and within a cgroup
    (a container, a SLURM job) what its ``memory.max`` leaves; None where neither can be read."""
    found: list[int] = []
    try:
        for line in Path("/proc/meminfo").read_text().splitlines():
            if line.startswith("MemAvailable:"):
                found.append(int(line.split()[1]) * 1024)
    except (OSError, ValueError, IndexError):
        pass
    try:
        cgroup = Path("/sys/fs/cgroup")
        limit = (cgroup / "memory.max").read_text().strip()
        if limit != "max":
            found.append(int(limit) - int((cgroup / "memory.current").read_text()))
    except (OSError, ValueError):
        pass
    return max(0, min(found)) if found else None


def _bytes(n: float) -> str:
    for unit in ("bytes", "KB", "MB", "GB", "TB"):
        if n < 1000 or unit == "TB":
            return f"{n:.0f} {unit}" if unit == "bytes" else f"{n:.1f} {unit}"
        n /= 1000
    raise AssertionError


def memory_problem(request: RenderRequest, available: int | None = None) -> str | None:
    """Why the picture cannot fit in memory (one line naming the bytes, the largest size that
    fits and ``--tile``), or None; checked before any file is opened.

    Why up front: a size the machine cannot hold (``--size 40000x40000``) otherwise runs for
    minutes without a word and ends in the kernel's OOM killer. Without ``--tile`` the image is
    counted at its supersampled size (W·ssaa × H·ssaa × 3 bytes: what an untiled frame holds);
    with ``--tile`` only the finished image (W × H × 3), which the tiles are pasted into."""
    available = available_memory() if available is None else available
    if available is None:
        return None
    width, height = request.size
    scale = 1 if request.tile is not None else request.ssaa
    needed = width * height * 3 * scale * scale
    if needed <= available:
        return None
    shrink = math.sqrt(available / needed)
    fit_w, fit_h = max(1, int(width * shrink)), max(1, int(height * shrink))
    while fit_w * fit_h * 3 * scale * scale > available and min(fit_w, fit_h) > 1:
        fit_w, fit_h = max(1, fit_w - 1), max(1, fit_h - 1)
    what = (f"{width * scale}x{height * scale}x3 at --ssaa {request.ssaa}" if scale > 1
            else f"{width}x{height}x3")
    hint = ("; --tile PX renders it in tiles, holding only the finished image"
            if request.tile is None else "")
    return (f"--size {width}x{height} needs {needed:,} bytes ({_bytes(needed)}: {what}), "
            f"{_bytes(available)} available; the largest that fits is --size {fit_w}x{fit_h}"
            + (f" (at --ssaa {request.ssaa})" if scale > 1 else "") + hint)


def _stderr(line: str) -> None:
    print(line, file=sys.stderr)


def camera_from_json(obj: Any, source: str):
    """A ``Camera`` from ``replay --final`` output or its ``camera`` object."""
    from touchframe import camera

    if isinstance(obj, dict) and isinstance(obj.get("camera"), dict):
        obj = obj["camera"]
    try:
        return camera.camera_from_json(obj)
    except ValueError as exc:
        raise UserError(f"{source}: {exc}") from None


def _camera(request: RenderRequest, bounds, framed, warn: Callable[[str], None]):
    """(camera, final scene JSON or None): the JSON carries planes and boxes when given;
    ``framed()`` makes the start camera (``touchframe.view_framing.start_camera``) otherwise."""
    if request.camera:
        try:
            text = Path(request.camera).read_text(encoding="utf-8")
        except OSError as exc:
            raise UserError(f"{request.camera}: cannot read: {exc.strerror or exc}") from None
        lines = [line for line in text.splitlines() if line.strip()]
        try:  # replay --trace --final prints the final object last
            obj = json.loads(text) if len(lines) <= 1 else json.loads(lines[-1])
        except json.JSONDecodeError as exc:
            raise UserError(f"{request.camera}: not JSON: {exc}") from None
        return camera_from_json(obj, request.camera), obj if isinstance(obj, dict) else None
    if request.replay:
        from devices.logreplay import LogReplay
        from touchframe.commands.replay import header_choice
        from touchframe.replay import replay
        from touchframe.scene import SELECTIONS
        from touchframe.style_names import CLIP_MODES

        source = LogReplay.from_path(request.replay)
        for warning in source.log.warnings:
            warn(warning)
        log = source.log
        selection = header_choice(log, "selection", SELECTIONS, None, request.replay)
        clip = header_choice(log, "clip", CLIP_MODES, None, request.replay)
        source.start()
        _, final, _ = replay(source.poll(), source.surface, bounds=bounds, max_contacts=source.max_contacts,
                             selection=selection, camera=log.start_camera)
        return camera_from_json(final, request.replay), {**final, "clip": clip}
    return framed(), None


def with_final_clip(scene, final: dict | None, request: RenderRequest):
    """``scene`` with the partial selection a ``replay --final`` state or a touch log records
    (its ``clip``), unless the command line says ``--clip``: the picture of a replayed
    selection is the one the explorer showed."""
    import dataclasses

    from touchframe.style_names import override_problem

    clip = (final or {}).get("clip")
    if clip is None or "clip" in dict(request.scene.style):
        return scene
    problem = override_problem("clip", clip)
    if problem:
        raise UserError(f"{request.camera or request.replay}: {problem.lstrip('-')}")
    return dataclasses.replace(scene, style=dataclasses.replace(scene.style, clip=clip))


def frame_state(final: dict | None, bounds, source: str = "camera", render: Any = None,
                indexes: dict[str, Any] | None = None):
    """The ``FrameState`` (planes, boxes, selection mode) of ``replay --final`` JSON; without
    one (or where it lacks them), the start scene's: planes at the bounds' centre, two boxes.

    With ``render`` (the ``RenderScene``) and selection mode on, ``selected`` holds the fibers
    the regions select (``select_fibers``), so a replayed or saved selection draws only those,
    as the explorer does."""
    from renderers.base import FrameState
    from touchframe.camera import finite_number
    from touchframe.scene import AXES, SELECTIONS, Box, Scene, Sphere

    scene = Scene(bounds=bounds)
    planes, boxes, selection = scene.planes, scene.boxes, False
    spheres, shape = scene.spheres, scene.selection
    if final:
        p = final.get("planes")
        if isinstance(p, dict) and all(finite_number(p.get(a)) for a in AXES):
            planes = tuple(bounds.clamp(i, float(p[a])) for i, a in enumerate(AXES))
        b = final.get("boxes")
        if isinstance(b, list) and b:
            try:
                boxes = tuple(Box(tuple(map(float, x["center"])), tuple(map(float, x["size"]))) for x in b)
            except (KeyError, TypeError, ValueError):
                raise UserError(f"{source}: boxes must be a list of "
                                "{center: [x,y,z], size: [...]}") from None
        selection = bool(final.get("selection_mode", False))
        sp = final.get("spheres")
        if isinstance(sp, list) and sp:
            try:
                spheres = tuple(Sphere(tuple(map(float, x["center"])), float(x["radius"])) for x in sp)
            except (KeyError, TypeError, ValueError):
                raise UserError(f"{source}: spheres must be a list of "
                                "{center: [x,y,z], radius: r}") from None
        if final.get("selection") in SELECTIONS:
            shape = final["selection"]
    scene = Scene(bounds=bounds, planes=planes, boxes=boxes, selection_mode=selection, spheres=spheres,
                  selection=shape)
    selected = None
    if render is not None and indexes is None and scene.selection_mode:
        # one picture of a command: the index is built here, in the foreground, with the bar
        from contextlib import ExitStack

        from touchframe.fibers.index import FiberIndex
        from touchframe.progress import TerminalBar

        with ExitStack() as bars:
            indexes = {fs.name: FiberIndex(fs.tractogram,
                                           progress=bars.enter_context(TerminalBar(f"indexing {fs.name}")))
                       for fs in render.fibers}
            selected = select_fibers(scene, render, indexes)
    elif render is not None:
        selected = select_fibers(scene, render, {} if indexes is None else indexes)
    return FrameState.from_scene(scene, selected=selected, clipped=clip_fibers(scene, render, selected))


def select_fibers(scene, render, indexes: dict[str, Any], moving: bool = False,
                  approximate: list[str] | None = None) -> dict[str, Any] | None:
    """Streamline masks through every region in use (boxes or spheres: ``Scene.regions``), per
    fiber set, in selection mode (else None): what the explorer draws each frame and what
    ``render --camera/--replay`` draws of a saved selection.

    ``indexes`` caches one ``FiberIndex`` per set (built lazily by the first query, in the
    thread that calls this: never the window's). ``moving`` (a gesture runs): a big set is
    queried on its display prefix (``FiberIndex.select_moving``) and its name is appended to
    ``approximate``; the frame after the gesture asks again, exactly."""
    if not scene.selection_mode or not render.fibers:
        return None
    from touchframe.fibers.index import FiberIndex

    out = {}
    for fs in render.fibers:
        index = indexes.get(fs.name)
        if index is None:
            index = indexes[fs.name] = FiberIndex(fs.tractogram)
        if moving:
            out[fs.name], exact = index.select_moving(scene.regions or ())
            if not exact and approximate is not None:
                approximate.append(fs.name)
        else:
            out[fs.name] = index.select(scene.regions or ())
    return out


def clip_fibers(scene, render, selected: dict[str, Any] | None) -> dict[str, Any] | None:
    """The selected streamlines' pieces inside or between the regions (``[style] clip``), per
    fiber set, or None (whole fibers: ``clip = "none"``, or no selection). Compiled
    (``touchframe.fibers.clip_query``): it runs on every frame of a box drag."""
    if selected is None or render is None or render.style.clip == "none":
        return None
    from touchframe.fibers.clip_query import clip_compiled

    regions = scene.regions or ()
    return {fs.name: clip_compiled(fs.tractogram, selected[fs.name], regions, render.style.clip)[0]
            for fs in render.fibers if fs.name in selected}


def draw(frame, renderer, scene, projection, size: tuple[int, int], ssaa: int, state, *,
         tile: int | None = None, anaglyph: bool = False, progress: Callable[[float], None] | None = None):
    """The picture of a prepared renderer: supersampled, tiled past ``tile`` px, red/cyan when asked
    or when the scene's ``[style] anaglyph`` is on. The step ``render`` and the explorer's print key
    (``touchframe.commands.explorer.frames.FrameMaker.print_image``, which has the scene prepared already)
    share.

    ``frame``: a ``renderers.frame.OffscreenFrame`` on the renderer's context; ``scene``: the
    ``RenderScene`` it was prepared with; ``state``: the ``FrameState`` (planes, boxes);
    ``progress``: told the done fraction after each tile."""
    return frame.render(renderer, projection, size, ssaa, max_tile=tile, state=state,
                        anaglyph=bool(anaglyph or scene.style.anaglyph), progress=progress)


def render(request: RenderRequest, report: Callable[[str], None] | None = None) -> RenderResult:
    """Render ``request`` into its PNG (atomically: a finished file or none) and say how it went.

    Raises ``UserError`` (bad options, a renderer that cannot draw the scene) and the data
    layer's ``DataError`` (a missing or unreadable file), each one line for the user."""
    return render_image(request, report)[1]


def render_image(request: RenderRequest, report: Callable[[str], None] | None = None
                 ) -> tuple[Any, RenderResult]:
    """(picture, result) of ``request``: the (H, W, 3) uint8 picture (H x W bool with ``bw``)
    that ``render`` writes, written to ``request.out`` too when it names a file. The Python API
    (``touchframe.commands.api``) takes the picture; the commands take the file."""
    from renderers import registry
    from renderers.frame import OffscreenFrame
    from renderers.gl import GLContext, memory_report
    from renderers.png import to_bw, write_png
    from touchframe.camera import Projection
    from touchframe.commands.scene_inputs import iso_notes, render_scene
    from touchframe.data.from_toml import load_scene
    from touchframe.progress import TerminalBar
    from touchframe.settings import Settings
    from touchframe.view_framing import start_camera

    say = report or _stderr
    problem = request.problem() or memory_problem(request)
    if problem:
        raise UserError(problem)
    width, height = request.size
    out = None if request.out is None else Path(request.out)
    if out is not None and not out.parent.is_dir():
        raise UserError(f"{out}: folder {out.parent} does not exist")
    warnings: list[str] = []
    notes: list[str] = []

    def warn(text: str) -> None:
        warnings.append(text)
        say(f"touchframe: warning: {text}")

    started = time.perf_counter()
    spec = load_scene(request.scene)
    bounds = spec.bounds(include_tractograms=False)
    scene = render_scene(spec, bounds)
    settings = Settings()

    def framed():
        return start_camera(spec, bounds, width / height, settings)

    camera, final = _camera(request, bounds, framed, warn)
    scene = with_final_clip(scene, final, request)
    state = frame_state(final, bounds, request.camera or request.replay or "camera", scene)
    projection = Projection(camera, bounds.center, bounds.radius, width / height, settings.fov_deg)
    for note in iso_notes(spec):
        notes.append(note)
        say(f"touchframe: {note}")
    renderer = registry.create(request.renderer or registry.DEFAULT)
    gl = GLContext.create()
    try:
        renderer.prepare(gl, scene)
        frame = OffscreenFrame(gl)
        anaglyph = bool(request.anaglyph or scene.style.anaglyph)
        with TerminalBar(f"rendering {out.name if out else 'the picture'}") as bar:  # a step per tile
            image = draw(frame, renderer, scene, projection, (width, height), request.ssaa, state,
                         tile=request.tile, anaglyph=anaglyph, progress=bar)
        entries = memory_report(gl, renderer) + frame.memory()
        for warning in [*scene.warnings, *getattr(renderer, "warnings", [])]:
            warn(warning)
        frame.release()
        renderer.release()
    finally:
        gl.release()
    picture = to_bw(image) if request.bw else image
    if out is not None:
        write_png(out, picture, dpi=request.dpi)
    plan = frame.last_plan
    return picture, RenderResult(out, (width, height), request.ssaa, request.dpi, request.bw, renderer.name,
                        len(plan.origins()) if plan else 1, anaglyph, time.perf_counter() - started,
                        tuple(warnings), tuple(notes), tuple(entries))
