"""The display-budget trade: segments drawn per image pixel vs time, GPU memory and what is lost.

Why measure it: a big tractogram is drawn from a display subset
(``touchframe.fibers.display_subset``, ``FiberStyle.display_density`` segments per image px); drawing
more costs time (llvmpipe rasterises the halo strips on the CPU) and GPU memory, drawing fewer
loses lines. The reference is the frame drawing every streamline (``display_density=None``), on
the same synthetic whole-brain tractogram (``touchframe.commands.bench.tractogram_synth``), the same view and
the
same context. Per density: streamlines and segments drawn, ``ms_per_frame`` (fenced, median),
``fiber_gpu_mb`` (the fiber buffers), ``ink`` (share of ink pixels), ``image_diff`` (share of
pixels that differ from the reference; the reference of a whole brain is mostly ink, so this
counts the paper a subset lets through as much as lines it drops) and ``coverage`` (share of the
2 mm voxels the whole tractogram reaches that the subset still reaches: the bundles' extent).
"""

from __future__ import annotations

from typing import Any

from renderers.illustrative.fibers import FiberStyle
from touchframe.commands.sizes import DEFAULT_SIZE

DEFAULT_DENSITY = FiberStyle.display_density
REFERENCE = "every streamline drawn (display_density None)"
DENSITIES = (0.125, 0.25, 0.5, 1.0, 2.0, None)


def trade_rows(gl: Any, n_streamlines: int = 20_000, size: tuple[int, int] = DEFAULT_SIZE, runs: int = 2,
               densities: tuple[float | None, ...] = DENSITIES) -> list[dict[str, Any]]:
    """One row per density (None last: the reference), see the module."""
    import numpy as np

    from renderers.base import FiberSet, RenderScene
    from renderers.illustrative.renderer import IllustrativeRenderer
    from renderers.view import View
    from touchframe.camera import Camera, Projection
    from touchframe.commands.bench.clocks import fenced_ms
    from touchframe.commands.bench.tractogram_synth import MNI_BOUNDS, synthetic_tractogram
    from touchframe.fibers.display_subset import coverage
    from touchframe.scene import Bounds

    tractogram = synthetic_tractogram(n_streamlines, seed=0)
    width, height = size
    bounds = Bounds(MNI_BOUNDS)
    projection = Projection(Camera(), bounds.center, bounds.radius, width / height, 30.0)
    gl.targets.resize((width, height), (width, height))
    view = View.from_projection(projection, width, height)
    images: dict[float | None, np.ndarray] = {}
    rows = []
    for density in (None, *[d for d in densities if d is not None]):
        renderer = IllustrativeRenderer(fibers=FiberStyle(moving_tolerance_mm=None, display_density=density))
        try:
            renderer.prepare(gl, RenderScene(bounds, fibers=(FiberSet("synthetic", tractogram),)))
            renderer.resize(width, height)
            fbo = gl.targets.framebuffer(renderer.output_targets)
            ms = fenced_ms(gl.ctx, lambda r=renderer, f=fbo: r.render(view, f), runs)
            image = np.frombuffer(fbo.read(components=3), np.uint8).reshape(height, width, 3)
            images[density] = ink = image.min(axis=2) < 128
            b = renderer.fiber_layer.sets[0]
            drawn = b.full.tractogram if b.display is None else b.full.tractogram.subset(
                np.arange(b.full.draws.count))
            gpu = sum(e.bytes for e in renderer.memory() if e.name.startswith("fibers:")) / 1e6
        finally:
            renderer.release()
        rows.append({"density": "all" if density is None else density, "streamlines": drawn.n_streamlines,
                     "segments": drawn.n_points - drawn.n_streamlines, "ms_per_frame": ms,
                     "fiber_gpu_mb": gpu, "ink": float(ink.mean()),
                     "image_diff": float((ink != images[None]).mean()),
                     "coverage": 1.0 if density is None else coverage(tractogram, drawn)})
    return rows[1:] + rows[:1]
