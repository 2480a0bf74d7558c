"""Stipple trade-offs: density and tile depth vs density stability under zoom, blue-noise quality,
walk time (``touchframe bench tradeoffs`` reports them, with ``random_row`` as the baseline).

Per (density, depth): ``count_dev_pct`` — the largest deviation of dots per screen px^2 from
the asked density over an 8x zoom (1..8) of a slice seen face-on; ``nn_ratio`` and ``nn_cv`` —
nearest-neighbour statistics at zoom 2 (``touchframe.commands.bench.stipple_measure``; random points: 1.0 and
0.52); ``cpu_ms`` — median CPU time of one frame's walk over three 100 mm slice faces at
880x720, zoom 4; ``gpu_ms`` — the stipple pass (walk, upload, draw; finish-fenced, through the renderer's
``observer`` hook, ``touchframe.commands.bench.clocks``) on a sphere phantom;
``lost_dots`` — dots that vanish from one zoom step to the next over a sweep 1..8 (25 steps, two
subdivision switches) in a 20 mm square well inside the view: 0 when zooming only adds dots.
A depth too small for the zoom saturates: the tiles run out of points and the count falls.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from renderers.stipple.tiles import default_tiles
from touchframe.commands.bench.stipple_measure import (
    count_deviation,
    nn_stats,
    random_nn,
    screen_points,
    walk_ms,
    zoom_sweep,
)

DENSITIES = (0.006, 0.012, 0.024)
"""Dots per render px^2: half, once and twice the default (``StippleStyle.per_px2``)."""
DEPTHS = (1, 2, 3, 6)


def gpu_ms(densities: tuple[float, ...], size: tuple[int, int], repeat: int = 5,
           gl: Any = None) -> dict[float, float] | None:
    """Median ms of the stipple pass (walk + upload + draw, finish-fenced) per density, on a
    sphere phantom (radius 30 mm, gray-matter shell 18..27 mm) cut through its centre and seen
    at 45 degrees; None without an OpenGL context. ``gl``: a ``GLContext`` to use (else its own)."""
    from renderers.base import FrameState, RendererError, RenderScene, TissueMap, VolumeSurface
    from renderers.frame import OffscreenFrame
    from renderers.gl import GLContext
    from renderers.illustrative import IllustrativeRenderer
    from renderers.illustrative.slices import StippleStyle
    from renderers.view import View
    from touchframe import quaternion as qt
    from touchframe.camera import Camera, Projection
    from touchframe.commands.bench.clocks import pass_medians
    from touchframe.scene import Bounds

    own = gl is None
    if own:
        try:
            gl = GLContext.create()
        except RendererError:
            return None
    try:
        n, step = 50, 2.0
        g = (np.arange(n) - (n - 1) / 2) * step
        affine = np.diag([step, step, step, 1.0])
        affine[:3, 3] = g[0]
        x, y, z = np.meshgrid(g, g, g, indexing="ij")
        r = np.sqrt(x * x + y * y + z * z)
        bounds = Bounds(((-50.0, 50.0),) * 3)
        scene = RenderScene(bounds, (VolumeSurface("sphere", (r < 30).astype(np.float32), affine, 0.5),),
                            gray_matter=TissueMap("shell", ((r > 18) & (r < 27)).astype(np.float32), affine))
        q = qt.normalize(qt.multiply(qt.from_axis_angle((1.0, 0.0, 0.0), -0.9),
                                     qt.from_axis_angle((0.0, 0.0, 1.0), 0.6)))
        projection = Projection(Camera(rotation=q, zoom=2.0), bounds.center, bounds.radius,
                                size[0] / size[1], 30.0)
        state = FrameState(planes=(0.0, 0.0, 0.0))
        out = {}
        renderer = IllustrativeRenderer()
        renderer.prepare(gl, scene)
        frame = OffscreenFrame(gl)
        view = View.from_projection(projection, *size, state=state)
        for density in densities:
            renderer.stipple = StippleStyle(density=density / StippleStyle().per_px2)
            frame.render(renderer, projection, size, 1, state=state)  # targets, slice texture
            fbo = gl.targets.framebuffer(renderer.output_targets)
            # the stipple pass of whole frames, through the renderer's observer hook
            passes = pass_medians(gl.ctx, renderer, lambda f=fbo: renderer.render(view, f), repeat)
            out[density] = passes["stipple"]
        frame.release()
        renderer.release()
        return out
    finally:
        if own:
            gl.release()


def trade_rows(quick: bool = True, gpu: bool = True, gl: Any = None) -> list[dict]:
    """One row per (density, depth); ``quick``: a smaller window and fewer zoom steps;
    ``gpu``: time the stipple pass too (``gpu_ms``, the same for every depth of a density;
    None without a GL context); ``gl``: the ``GLContext`` to time it on (else its own, made and
    released here: a caller that goes on drawing on another context should pass its own, since
    releasing a second EGL context was seen to leave the first drawing without its hatching)."""
    tiles = default_tiles()
    size = (320, 240) if quick else (880, 720)
    zooms = (1.0, 2.0, 4.0, 8.0) if quick else (1.0, 1.4, 2.0, 2.8, 4.0, 5.7, 8.0)
    timed = gpu_ms(DENSITIES, size, gl=gl) if gpu else None
    rows = []
    for density in DENSITIES:
        for depth in DEPTHS:
            dev, _ = count_deviation(tiles, density, depth, zooms, size)
            pts = screen_points(tiles, 2.0, size, density, depth)
            nn = nn_stats(pts, size, 3.0 / density ** 0.5)
            ms, stats = walk_ms(tiles, density, depth, repeat=5 if quick else 15)
            _, lost = zoom_sweep(tiles, density, np.geomspace(1.0, 8.0, 25), 10.0, size, depth)
            rows.append({"density": density, "depth": depth, "count_dev_pct": round(dev, 2),
                         "nn_ratio": round(nn.nn_ratio, 3), "nn_cv": round(nn.nn_cv, 3),
                         "cpu_ms": round(ms, 3),
                         "gpu_ms": None if timed is None else round(timed[density], 3),
                         "tiles": stats.visited, "dots": stats.emitted, "lost_dots": sum(lost)})
    return rows


def random_row(density: float = DENSITIES[1], size: tuple[int, int] = (320, 240)) -> dict:
    """The baseline: uniform random points at the same density."""
    nn = random_nn(density, size)
    return {"density": density, "nn_ratio": round(nn.nn_ratio, 3), "nn_cv": round(nn.nn_cv, 3)}
