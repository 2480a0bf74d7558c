"""``touchframe bench render``: ms per frame and per pass, next to floors measured in the same run.

    touchframe bench render [--size WxH] [--ssaa N] [--renderer NAME] [--runs R] [--json]

Why floors: "the SSAO pass takes 20 ms" says nothing until one knows what the same context
needs for a pass that does nothing. So on one EGL context, in one run, with the embedded
sample prepared once, this measures

- the whole frame: ``renderer.render`` plus the box down-sampling when ``ssaa > 1`` (what the
  app pays per frame; the read-back into numpy is ``image_ms``, separate);
- each pass the renderer exposes (see "Pass timings" below);
- the floors, at the render (supersampled) size: ``trivial`` (a full-screen pass writing one
  colour), ``fetch16`` (a full-screen pass with 16 ``texelFetch`` of an RGBA32F texture per
  fragment, an SSAO kernel's reads) and ``depth`` (a depth-only draw of the scene's meshes,
  the very buffers the renderer draws: the extractor's cache returns them), plus ``depth:NAME``
  per surface;
- the iso-surface extraction per grid stride (``touchframe.commands.bench.isosurface_trade.bench_isosurface``
  on the scene's own volumes).

Timing: every measurement is fenced by ``ctx.finish()`` before and after, wall clock, median of
``runs``. GL timer queries (``ctx.query(time=True)``) are not used: on Mesa llvmpipe a query
around a full-screen clear reports ~0.6 us while the fenced clear takes ~0.3 ms (llvmpipe
rasterises at the flush, after the query has ended), and the first query reads 2^32-1 (not
available).

Pass timings: through the one hook a renderer offers, its ``observer`` (``touchframe.instrument``:
each pass drawn inside ``observer.span("pass:NAME")``); here it is set to a fenced ``PassClock``
(``touchframe.commands.bench.clocks``).
Which floor a pass stands on is this module's knowledge, ``PASS_FLOORS`` (keyed by renderer and
pass name; without an entry a pass is compared to ``trivial``): illustrative ``gbuffer`` ->
``depth``, ``ssao`` / ``hatching`` / ``silhouettes`` -> ``fetch16``, ``fibers`` -> ``lines`` (the
same streamlines as plain line strips); shaded ``surfaces`` / ``translucent`` -> the depth-only
draw of the surfaces that pass draws (``depth:surfaces``, ``depth:translucent``), ``fibers`` ->
``trivial``. Passes and floors are timed interleaved, round by round (one frame's passes, then
each floor once), and a pass's ``ratio`` is the median over the rounds of its time over its
floor's in the same round: the load of a shared machine moves absolute times within seconds,
a ratio taken in one round much less. The per-pass rounds are separate from the
whole-frame runs, since the fences inside a frame cost time.
"""

from __future__ import annotations

import argparse
import json
import statistics
import time
from collections import defaultdict
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from touchframe.commands.bench import add_runs_and_json
from touchframe.commands.bench.clocks import PassClock, fenced_ms
from touchframe.commands.sizes import DEFAULT_SIZE_TEXT, add_size_argument, parse_size
from touchframe.console import UserError

FLOOR_TRIVIAL = "trivial"
FLOOR_FETCH16 = "fetch16"
FLOOR_DEPTH = "depth"
FLOOR_LINES = "lines"

PASS_FLOORS: dict[tuple[str, str], str] = {
    ("illustrative", "gbuffer"): FLOOR_DEPTH,
    ("illustrative", "ssao"): FLOOR_FETCH16,
    ("illustrative", "hatching"): FLOOR_FETCH16,
    ("illustrative", "silhouettes"): FLOOR_FETCH16,
    ("illustrative", "fibers"): FLOOR_LINES,
    ("shaded", "surfaces"): f"{FLOOR_DEPTH}:surfaces",
    ("shaded", "translucent"): f"{FLOOR_DEPTH}:translucent",
}
"""(renderer name, pass name) -> the floor that pass stands on; any other pass (and
``downsample``) -> ``trivial``. Geometry -> a depth-only draw of the same meshes; screen-space
passes with ~16 fetches per pixel -> the 16-fetch pass; the illustrative fibers -> the same
streamlines as plain line strips. The shaded renderer's fibers are compared to ``trivial``."""

DEPTH_SUBSETS: dict[str, Callable[[Any], bool]] = {
    f"{FLOOR_DEPTH}:surfaces": lambda surface: surface.color[3] >= 1.0,
    f"{FLOOR_DEPTH}:translucent": lambda surface: surface.color[3] < 1.0,
}
"""Floors that are a depth-only draw of some of the scene's surfaces: which ones (the shaded
renderer's ``surfaces`` pass draws the opaque ones, ``translucent`` the others)."""


@dataclass
class Floors:
    """The floor programs, drawn into the frame's own targets (``color``, ``depth``)."""

    gl: Any
    meshes: list[tuple[str, Any]]
    """(surface name, MeshBuffer) of the scene's surfaces."""
    _made: list[Any] = field(default_factory=list)

    def _keep(self, obj: Any) -> Any:
        self._made.append(obj)
        return obj

    def fullscreen(self, fetches: int) -> Callable[[], None]:
        import moderngl

        from renderers.shaders import DEFAULT as SHADERS

        ctx, targets = self.gl.ctx, self.gl.targets
        program = self._keep(SHADERS.program(ctx, "bench_fullscreen.glsl", {"FETCHES": fetches}))
        vao = self._keep(ctx.vertex_array(program, []))
        fbo = targets.framebuffer(("color",))
        if fetches:
            # not in the targets table: a probe of the bench, released with it
            source = self._keep(ctx.texture(targets.render_size, 4, dtype="f4"))
            source.filter = (moderngl.NEAREST, moderngl.NEAREST)
            rng = np.random.default_rng(0)
            w, h = targets.render_size
            source.write(rng.random((h, w, 4), dtype=np.float32).tobytes())
            program["u_source"].value = 0

        def draw() -> None:
            fbo.use()
            fbo.viewport = (0, 0, *targets.render_size)
            ctx.disable(moderngl.DEPTH_TEST | moderngl.BLEND)
            if fetches:
                source.use(location=0)
            vao.render(moderngl.TRIANGLES, vertices=3)

        return draw

    def depth(self, view: Any, names: set[str] | None = None) -> Callable[[], None]:
        """Depth-only draw of the meshes (all, or those named)."""
        import moderngl

        from renderers.shaders import DEFAULT as SHADERS

        ctx, targets = self.gl.ctx, self.gl.targets
        program = self._keep(SHADERS.program(ctx, "bench_depth.glsl"))
        for key, data in view.uniform_bytes().items():
            if key in program:
                program[key].write(data)
        chosen = [m for n, m in self.meshes if names is None or n in names]
        vaos = [(self._keep(ctx.vertex_array(program, [(m.vbo, "3f 4x", "in_position")])), m.vertex_count)
                for m in chosen]
        fbo = targets.framebuffer(("depth",))

        def draw() -> None:
            fbo.use()
            fbo.viewport = view.gl_viewport
            fbo.clear(depth=1.0)
            ctx.enable(moderngl.DEPTH_TEST)
            ctx.disable(moderngl.BLEND)
            ctx.depth_mask = True
            for vao, count in vaos:
                vao.render(moderngl.TRIANGLES, vertices=count)

        return draw

    def release(self) -> None:
        for obj in reversed(self._made):
            obj.release()
        self._made.clear()


def scene_meshes(gl: Any, scene: Any) -> list[tuple[str, Any]]:
    """The scene's surfaces as mesh buffers: the extractor's cache gives back the very buffers
    the renderer drew (same volume, iso and stride); triangle meshes are uploaded."""
    from renderers.base import TriangleMesh, VolumeSurface, upload_mesh
    from renderers.isosurface import extract

    out = []
    for s in scene.surfaces:
        if isinstance(s, VolumeSurface):
            out.append((s.name, extract(gl.ctx, s.data, s.affine, s.iso, s.stride)))
        elif isinstance(s, TriangleMesh):
            out.append((s.name, upload_mesh(gl.ctx, s.vertices, s.normals)))
    return out


class Resolve:
    """The frame's box down-sampling (``renderers.frame.Downsample``) into ``resolve``, without
    read-back: from the renderer's output target (``renderers.frame.output_target``: ``ink`` is
    expanded to RGB even at ssaa 1); without a renderer from ``color``."""

    def __init__(self, gl: Any, ssaa: int, renderer: Any = None) -> None:
        from renderers.frame import Downsample

        self.gl, self.ssaa, self.renderer = gl, ssaa, renderer
        self.downsample = Downsample(gl)

    @classmethod
    def wanted(cls, gl: Any, renderer: Any, ssaa: int) -> Resolve | None:
        """The resolve the frame runs for ``renderer`` (``renderers.frame.needs_resolve``), or None."""
        from renderers.frame import needs_resolve

        return cls(gl, ssaa, renderer) if needs_resolve(renderer, ssaa) else None

    def __call__(self) -> None:
        from renderers.frame import output_target

        source = output_target(self.renderer) if self.renderer is not None else "color"
        self.downsample(source, self.ssaa, self.gl.targets.output_size)

    def release(self) -> None:
        self.downsample.release()


def bench_render(size: tuple[int, int], ssaa: int = 1, renderer_name: str | None = None, runs: int = 10,
                 strides: tuple[int, ...] = (1, 2, 4), fibers: int = 0, full: bool = False,
                 mesh_triangles: int = 0) -> dict[str, Any]:
    """Everything ``touchframe bench render`` prints, as one dict (see the module docstring).

    ``fibers``: add a synthetic whole-brain tractogram of that many streamlines to the sample;
    ``full``: every feature on (the illustrative renderer unless one is named, the cutting
    planes through the centre, the sample's fibers, stipples, halos, thinning); with fibers, the
    frame while the view moves (the simplified level) is timed too (``moving_ms_median``);
    ``mesh_triangles``: the sample's surfaces replaced by a gyroid of about that many triangles
    (``touchframe.commands.bench.phantoms.gyroid_surface``), to compare with anchors quoted per triangle count
    (VTK's SSAO frame).
    """
    from renderers import registry
    from renderers.base import VolumeSurface
    from renderers.frame import OffscreenFrame
    from renderers.gl import GLContext
    from renderers.view import View
    from touchframe.camera import Camera, Projection
    from touchframe.commands.bench.isosurface_trade import bench_isosurface
    from touchframe.commands.bench.phantoms import IsoCase, gyroid_surface
    from touchframe.commands.scene_inputs import render_scene
    from touchframe.data.from_toml import load_scene
    from touchframe.settings import Settings

    width, height = size
    rw, rh = width * ssaa, height * ssaa
    spec = load_scene("sample")
    bounds = spec.bounds(include_tractograms=False)
    scene = render_scene(spec, bounds)
    if mesh_triangles:
        from dataclasses import replace as _with

        scene = _with(scene, surfaces=(gyroid_surface(mesh_triangles, bounds.center),))
    # fibers and the full feature set (touchframe/commands/bench/fiber_trade.py)
    from renderers.base import FrameState
    from touchframe.commands.bench.fiber_trade import with_synthetic_fibers

    scene = with_synthetic_fibers(scene, fibers) if fibers else scene
    state = FrameState(planes=tuple(float(c) for c in bounds.center)) if full else FrameState()  # type: ignore[arg-type]
    renderer_name = renderer_name or ("illustrative" if full else None)
    projection = Projection(Camera(), bounds.center, bounds.radius, width / height, Settings().fov_deg)
    name = renderer_name or registry.DEFAULT
    renderer = registry.create(name)
    gl = GLContext.create()
    floors_gl: Floors | None = None
    resolve: Resolve | None = None
    try:
        if max(rw, rh) > gl.max_size:
            raise UserError(f"render size {rw}x{rh} exceeds this context's largest target "
                            f"({gl.max_size} px); the bench does not tile: use a smaller --size or --ssaa")
        start = time.perf_counter()
        renderer.prepare(gl, scene)
        prepare_ms = 1e3 * (time.perf_counter() - start)
        gl.targets.resize((rw, rh), (width, height))
        renderer.resize(rw, rh)
        view = View.from_projection(projection, rw, rh, pixel_scale=ssaa, state=state)
        fbo = gl.targets.framebuffer(renderer.output_targets)
        resolve = Resolve.wanted(gl, renderer, ssaa)  # ink: a 1:1 copy to RGB at ssaa 1
        ctx = gl.ctx

        def frame() -> None:
            renderer.render(view, fbo)
            if resolve is not None:
                resolve()

        ms_frame = fenced_ms(ctx, frame, runs)
        moving_ms = None  # fibers: the frame while the view moves (simplified streamlines)
        if scene.fibers:
            from dataclasses import replace as _replace

            moving_view = View.from_projection(projection, rw, rh, pixel_scale=ssaa,
                                               state=_replace(state, moving=True))

            def moving_frame() -> None:
                renderer.render(moving_view, fbo)
                if resolve is not None:
                    resolve()

            moving_ms = fenced_ms(ctx, moving_frame, runs)

        # per pass and the floors, interleaved round by round: on a shared machine the load
        # changes within seconds (medians of back-to-back runs seen 1.6x apart), so each round
        # times one frame's passes and then every floor once, and a pass's ratio is the median
        # of its rounds' ratios
        clock = PassClock(ctx)
        hooked = hasattr(renderer, "observer")  # touchframe.instrument's hook
        if hooked:
            before, renderer.observer = renderer.observer, clock

        def timed_frame() -> None:
            clock.new_frame()
            renderer.render(view, fbo)
            if resolve is not None:
                with clock.span("downsample"):
                    resolve()

        if hooked:
            timed_frame()  # warm-up (skipped by medians); names the passes this scene runs
        meshes = scene_meshes(gl, scene)
        floors_gl = Floors(gl, meshes)
        draws: dict[str, Callable[[], None]] = {
            FLOOR_TRIVIAL: floors_gl.fullscreen(0), FLOOR_FETCH16: floors_gl.fullscreen(16),
            FLOOR_DEPTH: floors_gl.depth(view)}
        for surface_name, _ in meshes:
            draws[f"{FLOOR_DEPTH}:{surface_name}"] = floors_gl.depth(view, {surface_name})
        release_lines: Callable[[], None] | None = None
        if scene.fibers:  # fibers: the same streamlines as plain line strips (fiber_trade.lines_floor)
            from touchframe.commands.bench.fiber_trade import lines_floor

            draws[FLOOR_LINES], release_lines = lines_floor(gl, view, scene.fibers)
        ran = clock.frames[0] if hooked else {}
        pass_floor = {p: PASS_FLOORS.get((name, p), FLOOR_TRIVIAL) for p in ran}
        for floor in dict.fromkeys(pass_floor.values()):
            if floor in DEPTH_SUBSETS:  # the surfaces that pass draws, depth only
                chosen = {s.name for s in scene.surfaces if DEPTH_SUBSETS[floor](s)}
                draws[floor] = floors_gl.depth(view, chosen)
        floor_runs: dict[str, list[float]] = defaultdict(list)
        for draw in draws.values():
            draw()  # warm-up: llvmpipe compiles a variant at its first draw
        for _ in range(runs):
            if hooked:
                timed_frame()
            for key, draw in draws.items():
                floor_runs[key].append(fenced_ms(ctx, draw, 1, warmup=0))
        if hooked:
            renderer.observer = before
        if release_lines is not None:
            release_lines()
        passes = clock.medians() if hooked else {}
        floors = {key: statistics.median(ms) for key, ms in floor_runs.items()}
        rounds = clock.frames[1:]
        vs_floor = {}
        for p in passes:
            f = pass_floor.get(p, FLOOR_TRIVIAL)
            ratios = [r.get(p, 0.0) / floor_runs[f][i] for i, r in enumerate(rounds)]
            vs_floor[p] = {"floor": f, "floor_ms": floors[f], "ratio": statistics.median(ratios)}

        offscreen = OffscreenFrame(gl)
        image_ms = fenced_ms(ctx, lambda: offscreen.render(renderer, projection, (width, height), ssaa,
                                                           state=state),
                             max(1, min(runs, 3)))
        offscreen.release()

        triangles = sum(m.vertex_count // 3 for _, m in meshes)
        cases = [IsoCase(s.name, s.data, s.affine, s.iso) for s in scene.surfaces
                 if isinstance(s, VolumeSurface)]
        iso_rows = bench_isosurface(ctx, cases, strides, repeats=max(1, min(runs, 5)))
        memory = sum(e.bytes for e in gl.targets.memory())
        warnings = [*scene.warnings, *getattr(renderer, "warnings", [])]
        device = f"{ctx.info['GL_RENDERER']} (GL {ctx.version_code})"
    finally:
        if floors_gl is not None:
            floors_gl.release()
        if resolve is not None:
            resolve.release()
        renderer.release()
        gl.release()
    return {
        "size": [width, height], "ssaa": ssaa, "render_size": [rw, rh], "renderer": name, "runs": runs,
        "device": device, "timing": "wall ms between ctx.finish() fences, median",
        "triangles": triangles, "surfaces": {n: m.vertex_count // 3 for n, m in meshes},
        "fiber_points": sum(f.tractogram.n_points for f in scene.fibers),
        "streamlines": sum(f.tractogram.n_streamlines for f in scene.fibers),
        "prepare_ms": prepare_ms, "ms_median": ms_frame, "fps": 1e3 / ms_frame,
        "image_ms_median": image_ms, "baseline_ms_median": floors[FLOOR_TRIVIAL],
        "passes": passes, "passes_vs_floor": vs_floor, "floors": floors, "targets_bytes": memory,
        "isosurface": [{k: r[k] for k in ("volume", "stride", "triangles", "bytes", "ms_median", "passes",
                                          "error", "error_mean_mm", "error_max_mm", "area_vs_finest",
                                          "skimage_ms", "upload_ms")} for r in iso_rows],
        "warnings": warnings,
        "features": {"full": full, "planes": state.planes is not None, "synthetic_streamlines": fibers,
                     "fiber_sets": [f.name for f in scene.fibers]},
        "moving_ms_median": moving_ms,
    }


def triangle_counts(r: dict[str, Any]) -> str:
    """"N triangles (name n, ...)" of a bench result's ``triangles`` and ``surfaces``."""
    return f"{r['triangles']} triangles (" + ", ".join(f"{n} {t}" for n, t in r["surfaces"].items()) + ")"


def format_report(r: dict[str, Any]) -> str:
    from touchframe.commands.bench.isosurface_trade import format_table

    w, h = r["size"]
    lines = [
        f"bench render: {w}x{h} px, ssaa {r['ssaa']} (render {r['render_size'][0]}x{r['render_size'][1]}), "
        f"renderer {r['renderer']}, {r['runs']} runs, {r['device']}",
        f"scene: {triangle_counts(r)}, {r['fiber_points']} fiber points in {r['streamlines']} streamlines",
        f"prepare {r['prepare_ms']:.1f} ms (extraction, uploads, first compile)",
        f"frame   {r['ms_median']:8.2f} ms median ({r['fps']:.1f} fps); "
        f"with read-back {r['image_ms_median']:.2f} ms",
        "floors (same context, render size):",
    ]
    lines += [f"  {name:<22} {ms:8.2f} ms" for name, ms in r["floors"].items()]
    if r["passes"]:
        lines.append("passes (fenced each; interleaved with the floors, x = median of the rounds' ratios):")
        for name, ms in r["passes"].items():
            f = r["passes_vs_floor"][name]
            lines.append(f"  {name:<22} {ms:8.2f} ms   floor {f['floor']:<20} {f['floor_ms']:8.2f} ms   "
                         f"x{f['ratio']:.2f}")
    else:
        lines.append("passes: the renderer exposes none (no observer attribute)")
    lines.append("iso-surface extraction per stride:")
    lines.append(format_table(r["isosurface"]))
    if r.get("moving_ms_median") is not None:
        lines.insert(4, f"moving  {r['moving_ms_median']:8.2f} ms median (simplified fibers while moving)")
    lines += [f"warning: {x}" for x in r["warnings"]]
    return "\n".join(lines)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_size_argument(parser, "image size")
    parser.add_argument("--ssaa", type=int, default=1, help="supersampling factor 1-4 (default 1)")
    parser.add_argument("--renderer", default=None, help="renderer name (default: the registry's)")
    add_runs_and_json(parser, 10, per="frames per measurement")
    parser.add_argument("--fibers", type=int, default=0,
                        help="add a synthetic tractogram of N streamlines to the sample (e.g. 100000)")
    parser.add_argument("--full", action="store_true", help="every feature on: cut, fibers, stipples, halos")
    parser.add_argument("--mesh-triangles", type=int, default=0,
                        help="replace the sample's surfaces by a gyroid of about N triangles (e.g. 1000000)")


def run(args: argparse.Namespace) -> int:
    from renderers.frame import MAX_SSAA
    from touchframe.commands.bench.phantoms import GYROID_MIN_TRIANGLES

    size = parse_size(getattr(args, "size", DEFAULT_SIZE_TEXT))
    ssaa = getattr(args, "ssaa", 1)
    runs = getattr(args, "runs", 10)
    if not 1 <= ssaa <= MAX_SSAA:
        raise UserError(f"--ssaa must be 1..{MAX_SSAA}, got {ssaa}")
    if runs < 1:
        raise UserError(f"--runs must be at least 1, got {runs}")
    if (getattr(args, "fibers", 0) or 0) < 0:
        raise UserError(f"--fibers must be >= 0, got {args.fibers}")
    mesh_triangles = getattr(args, "mesh_triangles", 0) or 0
    if mesh_triangles and mesh_triangles < GYROID_MIN_TRIANGLES:
        raise UserError(f"--mesh-triangles must be at least {GYROID_MIN_TRIANGLES}, got {mesh_triangles}")
    result = bench_render(size, ssaa, getattr(args, "renderer", None), runs,
                          fibers=getattr(args, "fibers", 0) or 0, full=getattr(args, "full", False),
                          mesh_triangles=mesh_triangles)
    print(json.dumps(result) if getattr(args, "json", False) else format_report(result))
    return 0
