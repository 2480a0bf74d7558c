"""``touchframe bench tradeoffs``: every speed/accuracy knob, measured here, in one report.

Each trade runs the measurement its own module already has (this file only picks sizes,
names the knob, its default, its reference and its error, and says from the numbers why the
default sits where it does):

    1 iso_stride       renderers.isosurface.bench.bench_isosurface   (+ a torus case here)
    2 ssao_samples     renderers.trades.trade_ssao_samples (ms) + renderers.ao_reference (error)
    3 supersampling    renderers.trades.trade_supersampling
    4 position_bits    renderers.trades.trade_position_bits
    5 selection        touchframe.fibers.bench.measure
    6 simplification   renderers.illustrative.fiber_trade.trade_rows   (optional)
    7 retain           touchframe.bench.input.retain_trade
    8 stipples         renderers.stipple.trade.trade_rows               (optional)

A trade whose module is not importable (or raises) is kept in the report as
``not available: <why>`` instead of failing the run. Sizes: ``full`` (realistic, minutes,
progress on stderr), ``quick`` (under 2 minutes on a 2-core llvmpipe machine) and ``tiny``
(the test suite's, seconds). This module is CLI-level wiring (like ``touchframe.cli``): it
imports renderers, lazily, inside the trades.
"""

from __future__ import annotations

import argparse
import importlib
import os
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from touchframe.console import UserError

MODES = ("tiny", "quick", "full")


@dataclass(frozen=True)
class Sizes:
    """What each mode measures (image sizes in px, grid sizes in voxels, repeats)."""

    runs: int
    iso_grid: int
    iso_brain: bool
    ao_size: tuple[int, int]
    ao_directions: int
    ss_size: tuple[int, int]
    pos_size: tuple[int, int]
    streamlines: tuple[int, ...]
    lift_episodes: int
    fiber_streamlines: int | None = None
    """The simplification trade's size (None: its own quick/full size)."""
    ao_scene: str = "sample"
    """The scene of the SSAO and supersampling trades: ``sample`` (the embedded brain) or
    ``spheres`` (two overlapping spheres: a crease, no files to load, no extraction)."""


SIZES = {
    "tiny": Sizes(1, 32, False, (48, 40), 32, (48, 40), (64, 64), (10_000,), 60, 300, "spheres"),
    "quick": Sizes(2, 64, True, (110, 90), 64, (110, 90), (128, 128), (100_000,), 400),
    "full": Sizes(7, 128, True, (220, 180), 128, (220, 180), (256, 256), (100_000, 1_000_000), 400),
}


def trade(key: str, title: str, knob: str, setting: str, default: Any, time_key: str, time_label: str,
          error_key: str, error_label: str, reference: str, error: str, columns: list[tuple[str, str]],
          rows: list[dict[str, Any]], why: str, default_ok: bool | None, series: str | None = None,
          **extra: Any) -> dict[str, Any]:
    """One trade as a JSON-ready dict: the report, the JSON and the plot read these keys."""
    return {"key": key, "title": title, "knob": knob, "setting": setting, "default": default,
            "time_key": time_key, "time_label": time_label, "error_key": error_key,
            "error_label": error_label, "reference": reference, "error": error,
            "columns": [list(c) for c in columns], "rows": rows, "series": series,
            "why_default": why, "default_ok": default_ok, "status": "ok", **extra}


def unavailable(key: str, title: str, why: str) -> dict[str, Any]:
    return {"key": key, "title": title, "status": f"not available: {why}", "rows": []}


def _row_at(rows: list[dict[str, Any]], key: str, value: Any) -> dict[str, Any]:
    return next(r for r in rows if r[key] == value)


# -- 1. iso-surface grid stride ----------------------------------------------------------------

def torus_case(n: int, major: float | None = None, minor: float | None = None) -> Any:
    """A signed distance field of a torus about z (major radius 0.3 n, minor 0.12 n), iso 0."""
    from renderers.isosurface.bench import BenchCase

    big = 0.3 * n if major is None else major
    small = 0.12 * n if minor is None else minor
    centre = np.array([(n - 1) / 2 + 0.23, (n - 1) / 2 - 0.11, (n - 1) / 2 + 0.05])

    def tube(q: np.ndarray) -> np.ndarray:
        """Distance of points (relative to the centre) to the torus's core circle."""
        return np.hypot(np.hypot(q[:, 0], q[:, 1]) - big, q[:, 2])

    def distance(p: np.ndarray) -> np.ndarray:
        return np.abs(tube(p - centre) - small)

    g = np.indices((n, n, n), dtype=np.float64).reshape(3, -1).T - centre
    data = small - tube(g)  # > 0 inside, like sphere_case
    return BenchCase(f"torus{n}", data.reshape(n, n, n).astype(np.float32), np.eye(4), 0.0, distance)


def iso_stride(gl: Any, sizes: Sizes) -> dict[str, Any]:
    from renderers.base import VolumeSurface
    from renderers.isosurface import STRIDES
    from renderers.isosurface.bench import bench_isosurface, brain_case, sphere_case

    n = sizes.iso_grid
    cases = [sphere_case(n, 0.39 * n), torus_case(n)] + ([brain_case()] if sizes.iso_brain else [])
    true_area = {cases[0].name: 4.0 * np.pi * (0.39 * n) ** 2,                 # the analytic areas
                 cases[1].name: 4.0 * np.pi ** 2 * (0.3 * n) * (0.12 * n)}
    wanted = (1, 2, 3, 4)
    strides = tuple(s for s in wanted if s in STRIDES)
    rows = []
    for r in bench_isosurface(gl.ctx, cases, strides, repeats=sizes.runs):
        area = r["area_mm2"] / true_area[r["volume"]] if r["volume"] in true_area else r["area_vs_finest"]
        rows.append({"volume": r["volume"], "stride": r["stride"], "triangles": r["triangles"],
                     "ms": r["ms_median"], "error_mean_mm": r["error_mean_mm"],
                     "error_max_mm": r["error_max_mm"], "error_kind": r["error"],
                     "area_error_pct": None if area is None else 100.0 * (area - 1.0),
                     "skimage_ms": r["skimage_ms"]})
    default = VolumeSurface.__dataclass_fields__["stride"].default
    missing = [s for s in wanted if s not in STRIDES]
    why, ok = _why_stride(rows, default, sizes.iso_brain)
    if missing:
        why += (f" Stride {', '.join(map(str, missing))} is not measured: the extractor supports "
                f"strides {STRIDES} only (renderers.isosurface.extract.STRIDES).")
    return trade(
        "iso_stride", "Iso-surface grid stride", "VolumeSurface.stride (marching-cubes cell = stride voxels)",
        "stride", default, "ms", "extraction ms (GPU, 4 passes, median)", "error_mean_mm",
        "mean distance to the reference surface (mm)",
        "sphere and torus: the analytic surface (signed distance fields, iso 0); sample brain mask: "
        "the stride-1 GPU mesh (exact point-to-triangle distance), and its area",
        "mean and max distance of every vertex to the reference surface (mm); area error (%) against "
        "the analytic area (sphere, torus) or the stride-1 area (brain)",
        [("volume", "volume"), ("stride", "stride"), ("triangles", "triangles"), ("ms", "ms"),
         ("error_mean_mm", "mean mm"), ("error_max_mm", "max mm"), ("area_error_pct", "area %"),
         ("skimage_ms", "skimage ms")],
        rows, why, ok, series="volume", strides_supported=list(STRIDES))


def _why_stride(rows: list[dict[str, Any]], default: int, brain: bool) -> tuple[str, bool]:
    volume = "brain_mask" if brain else rows[0]["volume"]
    mine = [r for r in rows if r["volume"] == volume]
    base = _row_at(mine, "stride", default)
    coarser = [r for r in mine if r["stride"] > default]
    if not coarser:
        return f"Stride {default} is the only one measured.", True
    nxt = coarser[0]
    speed = (f"Default {default}: on the {volume}, stride {nxt['stride']} extracts "
             f"{base['ms'] / nxt['ms']:.1f}x faster ({nxt['ms']:.0f} vs {base['ms']:.0f} ms) but ")
    live = (" Stride 1 stays the default; the coarser strides are for moving the threshold live "
            "(extraction is cached, so the default is paid once per iso-value).")
    if not brain:
        return (speed + f"its mean error grows from {base['error_mean_mm']:.3f} to "
                f"{nxt['error_mean_mm']:.3f} mm and its area by {nxt['area_error_pct']:+.1f} %." + live, True)
    ok = abs(nxt["area_error_pct"]) > 2.0
    text = (speed + f"its area is {nxt['area_error_pct']:+.1f} % off and its vertices "
            f"{nxt['error_mean_mm']:.2f} mm (max {nxt['error_max_mm']:.2f} mm) from the stride-1 surface: "
            + ("more than the few per cent the surface checks allow." if ok else
               "within the few per cent the surface checks allow, so stride 2 would do: CHECK the default."))
    return text + live, ok


# -- 2. SSAO samples ---------------------------------------------------------------------------

def ssao_samples(gl: Any, sizes: Sizes) -> dict[str, Any]:
    from renderers import trades
    from renderers.ao_reference import ssao_against_reference
    from renderers.illustrative.renderer import SsaoStyle

    samples = (4, 8, 16, 32, 64)
    scene, projection = trades._sample_scene() if sizes.ao_scene == "sample" else spheres_scene()
    # timing and self-convergence from renderers.trades (its own ray pass off: traced once, here)
    # (at least 5 frames per count: the SSAO pass is a few ms, the frame around it ~100x more)
    timed = trades.trade_ssao_samples(gl, sizes.ao_size, samples, runs=max(5, sizes.runs), scene=scene,
                                      projection=projection, ray_directions=0)
    ref = ssao_against_reference(gl, scene, projection, sizes.ao_size, (*samples, trades.REFERENCE_SAMPLES),
                                 sizes.ao_directions)
    rows = []
    for t in timed["rows"]:
        e = ref["rows"].get(t["samples"])
        rows.append({"samples": t["samples"], "ssao_ms": t["ssao_ms"], "frame_ms": t["ms"],
                     "mae": None if e is None else e["mae"],
                     "correlation": None if e is None else e["correlation"],
                     "mean_ssao": None if e is None else e["mean_ssao"],
                     "self_error": t["error_mean"], "cross_differ": t["cross_differ"]})
    default = SsaoStyle.samples
    why, ok = _why_samples([r for r in rows if r["samples"] in samples], default, ref["mean_reference"])
    return trade(
        "ssao_samples", "SSAO samples", "SsaoStyle.samples (Vogel-spiral samples per pixel)", "samples",
        default, "ssao_ms", "SSAO pass ms (GPU timer, median)", "mae",
        "mean |AO_ssao - AO_ray| over surface pixels",
        f"ray-traced range-limited AO of the same meshes and view (renderers.ao_reference: "
        f"{sizes.ao_directions} cosine-weighted directions per pixel, range R = the SSAO radius "
        f"{ref['radius_mm']:.2f} mm), mean {ref['mean_reference']:.3f}; also the same estimator at "
        f"{trades.REFERENCE_SAMPLES} samples (self = sampling error only)",
        "mae / correlation: SSAO against the ray-traced AO over the "
        f"{ref['surface_px']} surface pixels of the {sizes.ao_scene} at "
        f"{sizes.ao_size[0]}x{sizes.ao_size[1]}; "
        f"self: mean |AO - AO_{trades.REFERENCE_SAMPLES}|; cross: fraction of pixels whose cross-hatching "
        "choice differs from the 256-sample one",
        [("samples", "samples"), ("ssao_ms", "ssao ms"), ("frame_ms", "frame ms"), ("mae", "MAE vs ray"),
         ("correlation", "corr vs ray"), ("mean_ssao", "mean AO"), ("self_error", "self err"),
         ("cross_differ", "cross")],
        rows, why, ok, reference_seconds=ref["seconds"])


def spheres_scene() -> tuple[Any, Any]:
    """Two overlapping spheres (r 30 mm, centres 40 mm apart): a ring-shaped crease, in memory."""
    from renderers.base import RenderScene, TriangleMesh
    from renderers.meshes import icosphere
    from touchframe.camera import Camera, Projection
    from touchframe.scene import Bounds

    meshes = tuple(TriangleMesh(f"sphere{i}", *icosphere(30.0, (x, 0.0, 0.0), subdivisions=4))
                   for i, x in enumerate((-20.0, 20.0)))
    bounds = Bounds(((-55.0, 55.0), (-35.0, 35.0), (-35.0, 35.0)))
    camera = Camera(rotation=(0.9659258262890683, 0.25881904510252074, 0.0, 0.0))  # 30 deg about x
    return RenderScene(bounds, meshes), Projection(camera, bounds.center, bounds.radius, 1.0, 30.0)


def _why_samples(rows: list[dict[str, Any]], default: int, mean_ref: float) -> tuple[str, bool]:
    base = _row_at(rows, "samples", default)
    more = [r for r in rows if r["samples"] > default]
    best = min(more, key=lambda r: r["mae"]) if more else base
    gain = base["mae"] - best["mae"]
    top = rows[-1]
    ok = gain <= max(0.01, 0.1 * base["mae"])
    text = (f"Default {default}: against the ray-traced AO the error is {base['mae']:.3f} at {default} and "
            f"{top['mae']:.3f} at {top['samples']} samples (correlation {base['correlation']:.2f} vs "
            f"{top['correlation']:.2f}), while the SSAO pass goes from {base['ssao_ms']:.1f} to "
            f"{top['ssao_ms']:.1f} ms. The error left at {top['samples']} is the screen-space estimator's "
            f"own (it sees only the depth buffer; mean SSAO {top['mean_ssao']:.3f} vs ray-traced "
            f"{mean_ref:.3f}), which no sample count removes; the sampling error itself is "
            f"{base['self_error']:.3f} at {default} (the cross-hatching choice differs from the 256-sample "
            f"one on {100 * base['cross_differ']:.1f} % of the surface pixels).")
    if ok:
        text += (f" More samples buy at most {gain:.3f} of the error against the reference: {default} is "
                 "where the curve flattens.")
    else:
        text += (f" {best['samples']} samples still buy {gain:.3f} of the error against the reference "
                 f"(more than 10 %): the default of {default} looks LOW from these numbers.")
    return text, ok


# -- 3. supersampling --------------------------------------------------------------------------

def supersampling(gl: Any, sizes: Sizes) -> dict[str, Any]:
    from renderers import trades

    scene, projection = (None, None) if sizes.ao_scene == "sample" else spheres_scene()
    r = trades.trade_supersampling(gl, sizes.ss_size, runs=sizes.runs, scene=scene, projection=projection)
    rows = [dict(x) for x in r["rows"]]
    default = _cli_default("--ssaa")
    base = _row_at(rows, "ssaa", default)
    one = _row_at(rows, "ssaa", 1)
    top = rows[-1]
    ok = base["error_edges"] <= 0.5 * one["error_edges"] and top["targets_mb"] >= 2.5 * base["targets_mb"]
    why = (f"Default {default}: edge error {one['error_edges']:.1f} -> {base['error_edges']:.1f} levels "
           f"from 1x to {default}x ({100 * (1 - base['error_edges'] / one['error_edges']):.0f} % less), for "
           f"{base['targets_mb'] / one['targets_mb']:.1f}x the target memory; going on to {top['ssaa']}x "
           f"takes it to {top['error_edges']:.1f} for {top['targets_mb'] / base['targets_mb']:.1f}x the "
           f"memory of {default}x and {top['ms'] / base['ms']:.1f}x its ms. {default}x is the knee"
           + ("." if ok else " -- NOT clearly, from these numbers: see the table."))
    return trade("supersampling", "Supersampling", "touchframe render --ssaa", "ssaa", default, "ms",
                 "frame ms (render + GPU box down-sampling, fenced median)", "error_edges",
                 "edge error (8-bit levels)", r["reference"], r["error"],
                 [("ssaa", "ssaa"), ("ms", "ms"), ("targets_mb", "targets MB"), ("error_edges", "err edges"),
                  ("error_all", "err all")], rows, why, ok, size=r["size"])


def _cli_default(flag: str) -> Any:
    """A default of ``touchframe render``'s own parser (one source of truth)."""
    from renderers.render_cli import add_arguments

    parser = argparse.ArgumentParser()
    add_arguments(parser)
    return next(a.default for a in parser._actions if flag in a.option_strings)


# -- 4. G-buffer position precision ------------------------------------------------------------

def position_bits(gl: Any, sizes: Sizes) -> dict[str, Any]:
    from renderers import trades
    from renderers.illustrative import IllustrativeRenderer

    r = trades.trade_position_bits(gl, sizes.pos_size, runs=sizes.runs)
    rows = [dict(x) for x in r["rows"]]
    default = IllustrativeRenderer.__dataclass_fields__["position_bits"].default
    full, half = _row_at(rows, "bits", "32"), _row_at(rows, "bits", "16")
    ok = half["jaggedness"] > 1.2 * full["jaggedness"] or half["differ_fraction"] > 0.1
    why = (f"Default {default}: 16-bit positions save {full['position_mb'] - half['position_mb']:.2f} MB "
           f"here (half of the position target) and {full['ms'] - half['ms']:+.1f} ms, but make the strokes "
           f"jagged ({half['jaggedness']:.3f} vs {full['jaggedness']:.3f}) and move "
           f"{100 * half['differ_fraction']:.0f} % of the ink pixels at brain-like coordinates (~100 mm, "
           f"float16 steps 0.06 mm); the repeated 32-bit render differs by "
           f"{100 * _row_at(rows, 'bits', '32 (again)')['differ_fraction']:.0f} %, so the change is the "
           "precision, not noise."
           + ("" if ok else " From these numbers 16 bits would do: CHECK the default."))
    return trade("position_bits", "G-buffer position precision", "IllustrativeRenderer.position_bits",
                 "bits", str(default), "ms", "frame ms (fenced median)", "jaggedness",
                 "stroke jaggedness (std/mean of ink run lengths)", r["reference"], r["error"],
                 [("bits", "bits"), ("ms", "ms"), ("position_mb", "position MB"), ("targets_mb", "all MB"),
                  ("jaggedness", "jagged"), ("differ_fraction", "differ"), ("ink_px", "ink px")],
                 rows, why, ok, scene=r["scene"], size=r["size"])


# -- 5. fiber selection ------------------------------------------------------------------------

def selection(gl: Any, sizes: Sizes, progress: Callable[[str], None]) -> dict[str, Any]:
    from touchframe.fibers.bench import measure

    rows = []
    for n in sizes.streamlines:
        progress(f"  selection at {n:,} streamlines")
        m = measure(n, sizes.runs)
        v = m["vertex_only"]
        for mode, step, missed, of, index_ms, brute_ms in (
                ("exact", 1, 0, m["selected"], m["query_ms_median"], m["bruteforce_ms_median"]),
                ("vertex", 1, v["missed_1mm"], m["selected"], v["query_ms_median"], v["bruteforce_ms"]),
                ("exact", 5, 0, v["selected_segments_5mm"], None, v["bruteforce_ms_5mm"]),
                ("vertex", 5, v["missed_5mm"], v["selected_segments_5mm"], None,
                 v["bruteforce_vertex_ms_5mm"])):
            rows.append({"streamlines": n, "test": f"{mode} {step} mm", "mode": mode, "step_mm": step,
                         "selected": of - missed, "missed": missed,
                         "missed_pct": 100.0 * missed / of if of else 0.0,
                         "index_ms": index_ms, "bruteforce_ms": brute_ms})
    n = sizes.streamlines[-1]
    mine = [r for r in rows if r["streamlines"] == n]
    exact, vert, vert5 = mine[0], mine[1], mine[3]
    saved = exact["index_ms"] - vert["index_ms"]
    frame_ms = 1000.0 / 60.0
    ok = exact["index_ms"] <= frame_ms or (vert["missed"] == 0 and vert5["missed"] == 0)
    why = (f"Default exact (segment) test: at {n:,} streamlines and 1 mm steps the vertex-only test misses "
           f"{vert['missed']} of {exact['selected']} ({vert['missed_pct']:.1f} %) and saves {saved:.2f} ms "
           f"per drag query on the index ({exact['index_ms']:.2f} vs {vert['index_ms']:.2f} ms); at 5 mm "
           f"steps it misses {vert5['missed_pct']:.1f} %. "
           + (f"The exact drag query fits in a 60 Hz frame ({frame_ms:.1f} ms), so the fibers the vertex "
              "test loses buy nothing worth having." if ok else
              f"The exact drag query takes more than a 60 Hz frame ({frame_ms:.1f} ms): at this size the "
              "vertex-only test may be worth its misses while dragging -- CHECK the default."))
    return trade("selection", "Fiber selection: exact segment test vs vertex-only",
                 "FiberIndex.query(vertex_only=...)", "test", "exact 1 mm", "bruteforce_ms",
                 "query ms (numpy brute force; same data, same boxes)", "missed_pct",
                 "missed streamlines (% of the exact answer)",
                 "the exact segment-box test on the same curves (touchframe.fibers.select)",
                 "streamlines the exact test selects that the vertex-only one does not; two 20 mm boxes on "
                 "synthetic whole-brain tractograms (touchframe.fibers.synth), 5 mm = every 5th point",
                 [("streamlines", "streamlines"), ("test", "test"), ("selected", "selected"),
                  ("missed", "missed"), ("missed_pct", "missed %"), ("index_ms", "index drag ms"),
                  ("bruteforce_ms", "brute ms")], rows, why, ok, series="streamlines")


# -- 6, 8. the other helpers' trades (optional) --------------------------------------------

def _external(module_name: str, call: Callable[[Any], list[dict[str, Any]]]) -> tuple[Any, list[dict] | str]:
    """(module, rows) or (None, why not): a trade another module owns, if it is there yet."""
    try:
        module = importlib.import_module(module_name)
    except ImportError as exc:
        return None, f"{module_name} is not importable ({exc})"
    if not hasattr(module, "trade_rows"):
        return None, f"{module_name} has no trade_rows()"
    try:
        rows = call(module)
    except Exception as exc:  # a trade module that fails: report it, do not lose the other trades
        return None, f"{module_name}.trade_rows raised {type(exc).__name__}: {exc}"
    if not rows:
        return None, f"{module_name}.trade_rows returned no rows"
    return module, [dict(r) for r in rows]


def simplification(gl: Any, sizes: Sizes, quick: bool) -> dict[str, Any]:
    title = "Streamline simplification tolerance"
    module, rows = _external("renderers.illustrative.fiber_trade",
                             lambda m: m.trade_rows(gl, tolerances=(0.0, 0.1, 0.5, 1.0), quick=quick,
                                                    **({} if sizes.fiber_streamlines is None else
                                                       {"n_streamlines": sizes.fiber_streamlines})))
    if module is None:
        return unavailable("simplification", title, str(rows))
    assert isinstance(rows, list)
    default = getattr(module, "DEFAULT_TOLERANCE_MM", None)
    ok = None
    if default is None:
        why = "The module states no default tolerance (DEFAULT_TOLERANCE_MM), so none is marked."
    else:
        base = min(rows, key=lambda r: abs(r["tolerance_mm"] - default))
        full = min(rows, key=lambda r: r["tolerance_mm"])
        ok = base["max_error_mm"] <= 1.0
        share = 100 * base["vertices"] / max(1, full["vertices"])
        above = [r for r in rows if r["tolerance_mm"] > base["tolerance_mm"]]
        why = (f"Default {default} mm: {base['vertices']:,} of {full['vertices']:,} vertices drawn "
               f"({share:.0f} %), max error {base['max_error_mm']:.2f} mm "
               f"(mean {base['mean_error_mm']:.3f}), "
               f"{base['ms_per_frame']:.1f} vs {full['ms_per_frame']:.1f} ms per frame unsimplified"
               + ("" if ok else "; the error exceeds 1 mm (a voxel): CHECK it")
               + (f"; the next step ({above[0]['tolerance_mm']:g} mm) saves "
                  f"{base['ms_per_frame'] - above[0]['ms_per_frame']:.1f} ms more for a max error of "
                  f"{above[0]['max_error_mm']:.2f} mm" if above else "")
               + ". It is the level drawn while the view moves; the full streamlines come back when it "
               "stops.")
    return trade("simplification", title, "FiberStyle.moving_tolerance_mm (the level drawn while moving)",
                 "tolerance_mm", default,
                 "ms_per_frame", "ms per frame", "max_error_mm", "max geometric error (mm)",
                 getattr(module, "REFERENCE", "the unsimplified streamlines"),
                 "max and mean distance of the simplified polylines to the original (mm)",
                 [(k, k) for k in ("tolerance_mm", "vertices", "max_error_mm", "mean_error_mm",
                                   "ms_per_frame")],
                 rows, why, ok)


def stipples(gl: Any, sizes: Sizes, quick: bool) -> dict[str, Any]:
    title = "Stipple density and Wang-tile depth"
    module, rows = _external("renderers.stipple.trade", lambda m: m.trade_rows(quick=quick))
    if module is None:
        return unavailable("stipples", title, str(rows))
    assert isinstance(rows, list)
    for r in rows:
        r["setting"] = f"d{r['density']:g} t{r['depth']}"
    from renderers.illustrative.slices import StippleStyle

    density = getattr(module, "DEFAULT_DENSITY", StippleStyle.per_px2)
    depth = getattr(module, "DEFAULT_DEPTH", StippleStyle.depth)
    default = None if density is None or depth is None else f"d{density:g} t{depth}"
    ok = None
    if default is None:
        why = "The module states no DEFAULT_DENSITY / DEFAULT_DEPTH, so no default is marked."
    else:
        base = next((r for r in rows if r["setting"] == default), None)
        if base is None:
            why = f"The default {default} is not among the measured rows."
        else:
            ok = base["count_dev_pct"] <= 10.0
            why = (f"Default {default}: the stipple count stays within {base['count_dev_pct']:.1f} % under "
                   f"zoom (nearest-neighbour CV {base['nn_cv']:.2f}) for {base['cpu_ms']:.2f} ms CPU"
                   + ("" if base.get("gpu_ms") is None else f" and {base['gpu_ms']:.2f} ms GPU")
                   + ("." if ok else "; more than 10 %: CHECK the default."))
            shallower = [r for r in rows if r["density"] == base["density"] and r["depth"] < base["depth"]]
            worst = max(rows, key=lambda r: r["count_dev_pct"])
            if shallower:
                same = [r for r in shallower if r["count_dev_pct"] <= base["count_dev_pct"] + 0.5]
                if same:
                    why += (f" Depth {same[0]['depth']} already holds the count as well over this zoom range "
                            f"({same[0]['cpu_ms']:.2f} ms walk vs {base['cpu_ms']:.2f} ms at the default "
                            "depth): "
                            "the default is deeper than these zooms need, margin for stronger zoom.")
            why += (f" The worst row is {worst['setting']} ({worst['count_dev_pct']:.1f} %: too shallow a "
                    "tile set for the density and the zoom runs out of points).")
    gpu = all(r.get("gpu_ms") is not None for r in rows)
    return trade("stipples", title, "StippleStyle.per_px2 (dots per px^2) and StippleStyle.depth", "setting",
                 default, "gpu_ms" if gpu else "cpu_ms", "GPU ms" if gpu else "CPU ms (tile walk, one frame)",
                 "count_dev_pct", "count deviation under zoom (%)",
                 getattr(module, "REFERENCE", "the stipple count expected from the density at each zoom"),
                 "deviation of the stipple count from its expected value over a zoom sweep (%); "
                 "nn_cv: coefficient of variation of nearest-neighbour distances",
                 [(k, k) for k in ("setting", "density", "depth", "count_dev_pct", "nn_ratio", "nn_cv",
                                   "cpu_ms", "gpu_ms")], rows, why, ok, series="depth")


# -- 7. retain-touch time ----------------------------------------------------------------------

def retain(gl: Any, sizes: Sizes) -> dict[str, Any]:
    from touchframe.bench.input import retain_trade
    from touchframe.settings import Settings

    rows = [dict(r) for r in retain_trade(sizes.lift_episodes)]
    for r in rows:
        r["broken_pct"] = 100.0 * r["broken"] / max(1, r["accidental_lifts"])
    default = round(Settings().retain_s * 1000.0)
    base = min(rows, key=lambda r: abs(r["retain_ms"] - default))
    below = [r for r in rows if r["retain_ms"] < base["retain_ms"]]
    above = [r for r in rows if r["retain_ms"] > base["retain_ms"]]
    prev = below[-1] if below else None
    nxt = above[0] if above else None
    ok = base["broken_pct"] <= 5.0 and base["merged_with_next_touch"] == 0
    why = (f"Default {default} ms: {base['broken']} of {base['accidental_lifts']} accidental lifts still "
           f"break a gesture ({base['broken_pct']:.1f} %), no real release is merged with the next touch "
           f"({base['merged_with_next_touch']}), and a real release pays {base['release_latency_ms']:.0f} ms")
    if prev is not None:
        why += f"; at {prev['retain_ms']} ms {prev['broken_pct']:.1f} % break"
    if nxt is not None:
        why += f"; at {nxt['retain_ms']} ms {nxt['broken_pct']:.1f} % for {nxt['release_latency_ms']:.0f} ms"
    merging = next((r for r in above if r["merged_with_next_touch"] > 0), None)
    if merging is not None:
        why += (f"; at {merging['retain_ms']} ms {merging['merged_with_next_touch']} real releases merge "
                "with the next touch (the user's next gesture becomes part of the last)")
    why += "." if ok else ". From these numbers the default looks WRONG."
    return trade("retain", "Retain-touch time", "Settings.retain_s", "retain_ms", default,
                 "release_latency_ms", "added release latency (ms, median)", "broken_pct",
                 "gestures broken by accidental lifts (%)",
                 "labelled episodes (touchframe.bench.synth.labelled_lifts): each accidental lift and each "
                 "real release is known",
                 "broken: accidental lifts that reached the gesture machine as an up; merged: real releases "
                 "joined to the next touch",
                 [("retain_ms", "retain ms"), ("broken", "broken"), ("broken_pct", "broken %"),
                  ("merged_with_next_touch", "merged"), ("release_latency_ms", "latency ms")],
                 rows, why, ok)


# -- the run -----------------------------------------------------------------------------------

def run(mode: str = "quick", progress: Callable[[str], None] | None = None) -> dict[str, Any]:
    """Every trade at the sizes of ``mode``; the dict ``report.write`` turns into files."""
    from renderers.gl import GLContext

    if mode not in MODES:
        raise ValueError(f"mode must be one of {MODES}, got {mode!r}")
    say = progress or (lambda _msg: None)
    sizes = SIZES[mode]
    quick = mode != "full"
    steps: list[tuple[str, Callable[[Any], dict[str, Any]]]] = [
        ("iso-surface stride", lambda gl: iso_stride(gl, sizes)),
        ("SSAO samples vs ray-traced AO", lambda gl: ssao_samples(gl, sizes)),
        ("supersampling", lambda gl: supersampling(gl, sizes)),
        ("G-buffer position precision", lambda gl: position_bits(gl, sizes)),
        ("fiber selection", lambda gl: selection(gl, sizes, say)),
        ("streamline simplification", lambda gl: simplification(gl, sizes, quick)),
        ("retain-touch time", lambda gl: retain(gl, sizes)),
        ("stipples", lambda gl: stipples(gl, sizes, quick)),
    ]
    start = time.perf_counter()
    load = [os.getloadavg()[0]]
    gl = GLContext.create()
    try:
        device = str(gl.ctx.info["GL_RENDERER"])
        out = []
        for i, (name, step) in enumerate(steps, 1):
            say(f"[{i}/{len(steps)}] {name} ...")
            t0 = time.perf_counter()
            result = step(gl)
            result["seconds"] = time.perf_counter() - t0
            # A trade ends with gl.targets.release(), which can release the bound framebuffer;
            # the iso-surface extractor restores whatever is bound, so bind GL's default first.
            gl.ctx.detect_framebuffer(0).use()
            say(f"[{i}/{len(steps)}] {name}: {result['status']}, {result['seconds']:.1f} s")
            out.append(result)
    finally:
        gl.release()
    load.append(os.getloadavg()[0])
    return {"format": "touchframe-tradeoffs", "version": 1, "mode": mode, "device": device,
            "cpus": os.cpu_count(), "load_average": load, "seconds": time.perf_counter() - start,
            "trades": out}


def run_bench_tradeoffs(args: argparse.Namespace) -> int:
    from touchframe.atomic import check_out_dir
    from touchframe.bench.report import write

    out = Path(args.out)
    problem = check_out_dir(out)
    if problem:
        raise UserError(problem)
    mode = "quick" if args.quick else "full"
    progress = None if args.quick else (lambda msg: print(msg, file=sys.stderr, flush=True))
    result = run(mode, progress)
    paths = write(result, out)
    print(f"touchframe bench tradeoffs ({mode}, {result['seconds']:.0f} s on {result['device']}): "
          f"wrote {', '.join(str(p) for p in paths)}")
    return 0
