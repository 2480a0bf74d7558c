"""Renderer trade-offs: each knob against its error, its ms and its memory.

Each function returns a dict (``rows`` plus what the error is measured against); ``touchframe
bench tradeoffs`` (``touchframe.commands.bench.tradeoffs``, the one runner) turns them into the report.
Every table says its error measure and its reference:

- ``trade_supersampling``: factor 1/2/3/4 of the shaded renderer on the sample. Reference:
  the same view drawn at 8x the size (``pixel_scale`` 8) and box-averaged in float64 to the
  image size. Error: mean absolute difference in 8-bit levels (0..255, per channel) over all
  pixels, and over the edge pixels (those whose 64 reference samples are not all equal),
  where aliasing lives. ms: the frame (render + GPU box down-sampling), fenced median.
  MB: the frame's render targets (``RenderTargets.memory``).
- ``trade_position_bits``: the illustrative renderer's ``gb_texel`` view depth float32 vs float16 on a
  smooth sphere placed at world coordinates ~100 mm (where brain coordinates are) at high zoom;
  the G-buffer keeps only the view depth and the hatching rebuilds positions from it, so the
  precision that matters is float16's at the eye distance (~0.1-0.25 mm steps at 100-500 mm):
  strokes shift and break at the depth's terraces. Reference: the 32-bit render. Errors: the
  fraction of ink pixels (ink in either image) that differ, and the jaggedness = ink/paper 4-neighbour
  std/mean of the ink run lengths along rows and columns (a straight stroke has runs of one
  length; a wobbling one varies them). Memory is the same (the G-buffer is one RG32UI texel
  either way; 16 bits only rounds the depth): the table shows what 16 bits would cost in quality.
- ``trade_ssao_samples``: SSAO samples 4..64 against two references. (1) The SAME estimator
  with 256 samples (self-convergence: the sampling error of the Vogel spiral). Error: mean
  |AO - AO_256| (AO in 0..1) over surface pixels, and the fraction of surface pixels whose
  cross-hatching decision (AO < ``cross_below``) differs from the reference's. (2) Ray-traced
  range-limited AO of the same mesh and view (``touchframe.commands.bench.ao_reference``, same radius R):
  mean |AO - AO_ray| and the correlation, i.e. bias + sampling; screen-space AO does not
  converge to it, so this error levels off where the sampling error stops mattering.
- ``trade_hatching``: each distance function with and without AO-widened strokes: the hatching
  pass's ms and the ink it lays (no error: a style choice).

Scenes: the embedded sample (``sample_scene``) unless one is given; position precision on
``touchframe.commands.bench.phantoms.far_sphere_scene``. Timing: ``touchframe.commands.bench.clocks``
(wall ms between ``ctx.finish()`` fences, median; per pass through the renderers' ``observer`` hook).
"""

from __future__ import annotations

from dataclasses import replace
from typing import Any

import numpy as np

from renderers.gl import GLContext
from renderers.view import View
from touchframe.camera import Camera, Projection
from touchframe.commands.bench.clocks import fenced_ms, pass_medians
from touchframe.commands.bench.render import Resolve

REFERENCE_SSAA = 8
REFERENCE_SAMPLES = 256


def _read_color(fbo: Any, size: tuple[int, int]) -> np.ndarray:
    w, h = size
    data = fbo.read(viewport=(0, 0, w, h), components=3, alignment=1)
    return np.frombuffer(data, dtype=np.uint8).reshape(h, w, 3)[::-1]


def _draw(gl: GLContext, renderer: Any, projection: Projection, size: tuple[int, int],
          ssaa: int) -> tuple[View, Any, Resolve | None]:
    """Size the targets, make the view, draw once; returns what a timed frame needs."""
    w, h = size
    gl.targets.resize((w * ssaa, h * ssaa), (w, h))
    renderer.resize(w * ssaa, h * ssaa)
    view = View.from_projection(projection, w * ssaa, h * ssaa, pixel_scale=ssaa)
    fbo = gl.targets.framebuffer(renderer.output_targets)
    renderer.render(view, fbo)
    return view, fbo, (Resolve(gl, ssaa, renderer) if ssaa > 1 else None)  # from its output target


def _pass_ms(gl: GLContext, renderer: Any, view: Any, fbo: Any, runs: int) -> dict[str, float]:
    """Median ms of each pass over ``runs`` frames (one warm-up), through the renderer's hook."""
    return pass_medians(gl.ctx, renderer, lambda: renderer.render(view, fbo), runs)


def _targets_mb(gl: GLContext) -> float:
    return sum(e.bytes for e in gl.targets.memory()) / 1e6


def sample_scene(stride: int = 1) -> tuple[Any, Projection]:
    """The embedded sample (its surfaces and fibers, iso-surfaces at voxel ``stride``: 2 is the
    explorer's level while moving) and the default view of it, aspect 1."""
    from touchframe.commands.scene_inputs import render_scene
    from touchframe.data.from_toml import load_scene
    from touchframe.settings import Settings

    spec = load_scene("sample")
    bounds = spec.bounds(include_tractograms=False)
    return render_scene(spec, bounds, stride=stride), Projection(Camera(), bounds.center, bounds.radius, 1.0,
                                                  Settings().fov_deg)


# -- 1. supersampling ------------------------------------------------------------------------

def trade_supersampling(gl: GLContext, size: tuple[int, int] = (220, 180),
                        factors: tuple[int, ...] = (1, 2, 3, 4), runs: int = 5, scene: Any = None,
                        projection: Projection | None = None,
                        renderer_name: str = "shaded") -> dict[str, Any]:
    from renderers import registry

    if scene is None or projection is None:
        scene, projection = sample_scene()
    w, h = size
    projection = replace(projection, aspect=w / h)
    renderer = registry.create(renderer_name)
    try:
        renderer.prepare(gl, scene)
        k = REFERENCE_SSAA
        _, fbo, _ = _draw(gl, renderer, projection, size, k)
        big = _read_color(fbo, (w * k, h * k)).astype(np.float64).reshape(h, k, w, k, 3)
        reference = big.mean(axis=(1, 3))
        edges = np.any(big.std(axis=(1, 3)) > 0, axis=-1)
        rows = []
        for f in factors:
            view, fbo, resolve = _draw(gl, renderer, projection, size, f)
            if resolve is not None:
                resolve()
                image = _read_color(gl.targets.framebuffer(("resolve",)), size)
            else:
                image = _read_color(fbo, size)
            diff = np.abs(image.astype(np.float64) - reference)

            def frame(view=view, fbo=fbo, resolve=resolve) -> None:
                renderer.render(view, fbo)
                if resolve is not None:
                    resolve()

            ms = fenced_ms(gl.ctx, frame, runs)
            mb = _targets_mb(gl)
            if resolve is not None:
                resolve.release()
            rows.append({"ssaa": f, "error_all": float(diff.mean()), "error_edges": float(diff[edges].mean()),
                         "ms": ms, "targets_mb": mb})
    finally:
        renderer.release()
        gl.targets.release()
    return {"table": "supersampling", "renderer": renderer_name, "size": [w, h],
            "reference": f"same view at {k}x ({w * k}x{h * k}, pixel_scale {k}), box-averaged in float64",
            "error": "mean |image - reference| in 8-bit levels per channel; 'edges': pixels whose "
                     f"{k * k} reference samples differ ({int(edges.sum())} of {w * h})",
            "rows": rows}


# -- 2. G-buffer position precision ----------------------------------------------------------

def jaggedness(ink: np.ndarray) -> float:
    """Coefficient of variation (std / mean) of the lengths of the ink runs along rows and along
    columns (runs touching the border left out). A straight stroke of one slope has runs of
    (nearly) one length; strokes wobbling by a pixel vary them. 0 for no runs."""
    lengths: list[np.ndarray] = []
    for grid in (ink, ink.T):
        for row in grid:
            edges = np.flatnonzero(np.diff(np.r_[0, row.astype(np.int8), 0]))
            starts, ends = edges[::2], edges[1::2]
            keep = (starts > 0) & (ends < len(row))
            lengths.append((ends - starts)[keep])
    runs = np.concatenate(lengths) if lengths else np.zeros(0)
    return float(runs.std() / runs.mean()) if runs.size else 0.0


def trade_position_bits(gl: GLContext, size: tuple[int, int] = (256, 256), zoom: float = 16.0,
                        runs: int = 5, scene: Any = None) -> dict[str, Any]:
    from renderers.illustrative import IllustrativeRenderer
    from touchframe.commands.bench.phantoms import far_sphere_scene

    scene = scene if scene is not None else far_sphere_scene()
    b = scene.bounds
    w, h = size
    # Zoom onto the sphere's upper-right limb: smooth, curved, hatched.
    projection = Projection(Camera(pan=(0.15 * b.radius, 0.15 * b.radius), zoom=zoom), b.center, b.radius,
                            w / h, 30.0)
    images, rows = {}, []
    for bits, label in ((32, "32 (again)"), (32, "32"), (16, "16")):
        renderer = IllustrativeRenderer(position_bits=bits)
        try:
            renderer.prepare(gl, scene)
            view, fbo, _ = _draw(gl, renderer, projection, size, 1)
            image = _read_color(fbo, size)
            ms = fenced_ms(gl.ctx, lambda r=renderer, v=view, f=fbo: r.render(v, f), runs)
            pos = [e for e in gl.targets.memory() if e.name.startswith("target:gb_texel")]
            images[label] = np.all(image == 0, axis=2)
            rows.append({"bits": label, "ms": ms, "targets_mb": _targets_mb(gl),
                         "position_mb": sum(e.bytes for e in pos) / 1e6})
        finally:
            renderer.release()
            gl.targets.release()
    ref = images["32"]
    for row in rows:
        ink = images[row["bits"]]
        either = ink | ref
        row["ink_px"] = int(ink.sum())
        row["differ_fraction"] = float((ink ^ ref).sum() / max(1, int(either.sum())))
        row["jaggedness"] = jaggedness(ink)
    rows = [rows[1], rows[0], rows[2]]
    return {"table": "position_bits", "size": [w, h], "zoom": zoom,
            "scene": "icosphere r=30 mm (5 subdivisions) centred at (100, 90, 80) mm",
            "reference": "the 32-bit (R32F depth) render of the same view",
            "error": "differ = |ink xor ink_32| / |ink or ink_32|; jagged = std/mean of ink run lengths "
                     "along rows and columns",
            "rows": rows}


# -- 3. SSAO samples --------------------------------------------------------------------------

def trade_ssao_samples(gl: GLContext, size: tuple[int, int] = (220, 180),
                       samples: tuple[int, ...] = (4, 8, 16, 32, 64), runs: int = 5, scene: Any = None,
                       projection: Projection | None = None, ray_directions: int = 64) -> dict[str, Any]:
    """``ray_directions`` 0: no ray-traced reference (seconds instead of a minute on the sample)."""
    from renderers.illustrative import HatchStyle, IllustrativeRenderer
    from renderers.illustrative.gbuffer import read_ao

    if scene is None or projection is None:
        scene, projection = sample_scene()
    w, h = size
    projection = replace(projection, aspect=w / h)
    results: dict[int, tuple[np.ndarray, float, float]] = {}
    surface = np.zeros((h, w), bool)
    cross_below = HatchStyle().cross_below
    for n in (REFERENCE_SAMPLES, *samples):
        renderer = IllustrativeRenderer()
        renderer.ssao = replace(renderer.ssao, samples=n)
        try:
            renderer.prepare(gl, scene)
            view, fbo, _ = _draw(gl, renderer, projection, size, 1)
            ao = read_ao(gl, w, h)[0]  # stipple dots read as the AO around them
            if n == REFERENCE_SAMPLES:
                from renderers.illustrative.gbuffer import read_depth

                surface = read_depth(gl, w, h) > 0
            ms = fenced_ms(gl.ctx, lambda r=renderer, v=view, f=fbo: r.render(v, f), runs)
            results[n] = (ao, ms, _pass_ms(gl, renderer, view, fbo, runs)["ssao"])
        finally:
            renderer.release()
            gl.targets.release()
    ref = results[REFERENCE_SAMPLES][0]
    ray: dict[str, Any] = {}
    if ray_directions > 0:
        from touchframe.commands.bench import ao_reference

        ray = ao_reference.ssao_against_reference(gl, scene, projection, size, (*samples, REFERENCE_SAMPLES),
                                                  ray_directions)
    rows = []
    for n in (*samples, REFERENCE_SAMPLES):
        ao, ms, ssao_ms = results[n]
        row = {"samples": n, "error_mean": float(np.abs(ao - ref)[surface].mean()),
               "cross_differ": float(((ao < cross_below) != (ref < cross_below))[surface].mean()),
               "ms": ms, "ssao_ms": ssao_ms}
        if ray:
            row["ray_mae"] = ray["rows"][n]["mae"]
            row["ray_correlation"] = ray["rows"][n]["correlation"]
        rows.append(row)
    return {"table": "ssao_samples", "size": [w, h], "surface_px": int(surface.sum()),
            "ray_reference": (f"ray-traced range-limited AO, {ray_directions} cosine-weighted directions, "
                              f"R = {ray['radius_mm']:.2f} mm, mean {ray['mean_reference']:.3f} "
                              f"({ray['seconds']:.1f} s)") if ray else "not computed",
            "reference": f"the same SSAO estimator with {REFERENCE_SAMPLES} samples (self-convergence, "
                         "NOT ray-traced AO)",
            "error": f"mean |AO - AO_{REFERENCE_SAMPLES}| (0..1) over surface pixels; cross = fraction of "
                     f"surface pixels whose cross-hatching choice (AO < {cross_below}) differs",
            "rows": rows}


# -- 4. hatching: distance functions and AO-widened strokes ------------------------------------

def trade_hatching(gl: GLContext, size: tuple[int, int] = (220, 180), runs: int = 5, scene: Any = None,
                   projection: Projection | None = None) -> dict[str, Any]:
    """Each distance function (``styles.DISTANCES``) with and without AO-widened strokes: the
    hatching pass's ms and the ink it lays on the sample. No error column: the look is the choice;
    the tests check spacing and continuity (tests/test_hatching_styles.py)."""
    from renderers.illustrative import HatchStyle, IllustrativeRenderer
    from renderers.illustrative.styles import DISTANCES

    if scene is None or projection is None:
        scene, projection = sample_scene()
    w, h = size
    projection = replace(projection, aspect=w / h)
    rows = []
    for distance in DISTANCES:
        for wide in (0.0, 1.0):
            renderer = IllustrativeRenderer(hatch=HatchStyle(distance=distance, wide_px=wide))
            try:
                renderer.prepare(gl, scene)
                view, fbo, _ = _draw(gl, renderer, projection, size, 1)
                ink = float(np.all(_read_color(fbo, size) == 0, axis=2).mean())
                rows.append({"distance": distance, "wide_px": wide, "ink": ink,
                             "hatching_ms": _pass_ms(gl, renderer, view, fbo, runs)["hatching"]})
            finally:
                renderer.release()
                gl.targets.release()
    return {"table": "hatching", "size": [w, h], "rows": rows,
            "error": "none (a style choice); ink = fraction of black pixels"}
