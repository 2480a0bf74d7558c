"""The simplification trade: Douglas-Peucker tolerance vs vertices, error and ms per frame.

Why measure it: without a GPU the fiber strips dominate the frame (llvmpipe rasterises ~1.7 M
halo strips a second at 880x720, measured), and a brain-wide tractogram has 10^7 segments. The
renderer draws the level simplified at ``FiberStyle.moving_tolerance_mm`` while the view moves
and the full streamlines when it stops; this table says what each tolerance costs in accuracy
(max and mean distance of the original points to the simplified polylines,
``touchframe.fibers.simplify``) and buys in time (the illustrative frame of the fibers alone,
fenced wall ms, median) on the same synthetic whole-brain tractogram and the same context.

``touchframe bench tradeoffs`` calls ``trade_rows``; ``DEFAULT_TOLERANCE_MM`` marks the
renderer's default moving level.
"""

from __future__ import annotations

import time
from typing import Any

from renderers.illustrative.fibers import FiberStyle

DEFAULT_TOLERANCE_MM = FiberStyle.moving_tolerance_mm
REFERENCE = "the unsimplified streamlines (tolerance 0)"


def trade_rows(gl: Any, tolerances: tuple[float, ...] = (0.0, 0.1, 0.5, 1.0),
               n_streamlines: int | None = None, quick: bool = True, size: tuple[int, int] | None = None,
               runs: int | None = None) -> list[dict[str, Any]]:
    """One row per tolerance: ``tolerance_mm``, ``vertices``, ``segments``, ``max_error_mm``,
    ``mean_error_mm``, ``ms_per_frame``, ``simplify_ms``; plus ``streamlines``, ``size``.

    ``gl``: a ``renderers.gl.GLContext`` (its targets are resized here). Quick: 2 000
    streamlines at 220x180, 2 runs (seconds); otherwise 100 000 at 880x720, 5 runs (minutes).
    """
    from renderers.base import FiberSet, RenderScene
    from renderers.illustrative.renderer import IllustrativeRenderer
    from renderers.view import View
    from touchframe.camera import Camera, Projection
    from touchframe.commands.bench.clocks import fenced_ms
    from touchframe.commands.bench.tractogram_synth import MNI_BOUNDS, synthetic_tractogram
    from touchframe.fibers.simplify import max_error_mm, mean_error_mm, simplify_tractogram
    from touchframe.scene import Bounds

    n = n_streamlines if n_streamlines is not None else (2_000 if quick else 100_000)
    width, height = size or ((220, 180) if quick else (880, 720))
    runs = runs or (2 if quick else 5)
    original = synthetic_tractogram(n, seed=0)
    bounds = Bounds(MNI_BOUNDS)
    projection = Projection(Camera(), bounds.center, bounds.radius, width / height, 30.0)
    gl.targets.resize((width, height), (width, height))
    view = View.from_projection(projection, width, height)
    rows = []
    for tol in tolerances:
        start = time.perf_counter()
        simplified = simplify_tractogram(original, tol) if tol > 0 else original
        simplify_ms = 1e3 * (time.perf_counter() - start)
        renderer = IllustrativeRenderer(fibers=FiberStyle(moving_tolerance_mm=None))
        try:
            renderer.prepare(gl, RenderScene(bounds, fibers=(FiberSet("synthetic", simplified),)))
            renderer.resize(width, height)
            fbo = gl.targets.framebuffer(renderer.output_targets)
            ms = fenced_ms(gl.ctx, lambda r=renderer, f=fbo: r.render(view, f), runs)
        finally:
            renderer.release()
        rows.append({
            "tolerance_mm": float(tol), "vertices": simplified.n_points,
            "segments": simplified.n_points - simplified.n_streamlines,
            "max_error_mm": max_error_mm(original, simplified) if tol > 0 else 0.0,
            "mean_error_mm": mean_error_mm(original, simplified) if tol > 0 else 0.0,
            "ms_per_frame": ms, "simplify_ms": simplify_ms if tol > 0 else 0.0,
            "streamlines": n, "size": [width, height],
        })
    return rows


def with_synthetic_fibers(scene: Any, n_streamlines: int, seed: int = 0) -> Any:
    """``scene`` plus a synthetic whole-brain tractogram (``touchframe bench render --fibers N``)."""
    from dataclasses import replace

    from renderers.base import FiberSet
    from touchframe.commands.bench.tractogram_synth import synthetic_tractogram

    if n_streamlines < 0:
        raise ValueError(f"--fibers must be >= 0, got {n_streamlines}")
    synthetic = FiberSet(f"synthetic_{n_streamlines}", synthetic_tractogram(n_streamlines, seed=seed),
                         (0.3, 0.3, 0.3, 1.0))
    return replace(scene, fibers=(*scene.fibers, synthetic))


def lines_floor(gl: Any, view: Any, fiber_sets: Any) -> tuple[Any, Any]:
    """The bench's floor of the fibers pass: the same streamlines as plain 1-px line strips
    (``shaded_lines.glsl``, depth-tested, one multi-draw per set) into the frame's own
    ``color`` + ``depth``. Returns (draw, release)."""
    import moderngl
    import numpy as np

    from renderers.fiber_draws import draw_commands
    from renderers.shaders import DEFAULT as SHADERS

    ctx, targets = gl.ctx, gl.targets
    program = SHADERS.program(ctx, "shaded_lines.glsl")
    matrices = view.uniform_bytes()
    for key in ("u_view", "u_proj"):
        program[key].write(matrices[key])
    program["u_color"].value = (0.0, 0.0, 0.0, 1.0)
    made: list[Any] = [program]
    draws = []
    for f in fiber_sets:
        tg = f.tractogram
        if not tg.n_streamlines:
            continue
        vbo = ctx.buffer(np.ascontiguousarray(tg.points, np.float32).tobytes())
        indirect = ctx.buffer(draw_commands(tg.offsets, None).tobytes())
        vao = ctx.vertex_array(program, [(vbo, "3f", "in_position")])
        made += [vao, vbo, indirect]
        draws.append((vao, indirect, tg.n_streamlines))
    fbo = targets.framebuffer(("color", "depth"))

    def draw() -> None:
        fbo.use()
        fbo.viewport = view.gl_viewport
        fbo.clear(1.0, 1.0, 1.0, 1.0, depth=1.0)
        ctx.enable(moderngl.DEPTH_TEST)
        for vao, indirect, count in draws:
            vao.render_indirect(indirect, moderngl.LINE_STRIP, count=count)
        ctx.disable(moderngl.DEPTH_TEST)

    def release() -> None:
        for obj in reversed(made):
            obj.release()

    return draw, release
