"""``touchframe bench tradeoffs``: every speed/accuracy knob, measured here, in one report.

Each trade runs the measurement its own module already has (this file only picks sizes,
names the knob, its default, its reference and its error, and says from the numbers why the
default sits where it does). ``REGISTRY`` lists them, in the report's order:

    1 iso_stride       touchframe.commands.bench.isosurface_trade.bench_isosurface   (+
    touchframe.commands.bench.phantoms.torus_case)
    2 ssao_samples     touchframe.commands.bench.render_trades.trade_ssao_samples (ms) +
    touchframe.commands.bench.ao_reference (error)
    3 supersampling    touchframe.commands.bench.render_trades.trade_supersampling
    4 position_bits    touchframe.commands.bench.render_trades.trade_position_bits
    5 selection        touchframe.commands.bench.select.measure
    6 simplification   touchframe.commands.bench.fiber_trade.trade_rows
    7 retain           touchframe.commands.bench.input.retain_trade
    8 stipples         touchframe.commands.bench.stipple_trade.trade_rows
    9 anatomy_tone     touchframe.commands.bench.anatomy_trade.trade_rows
    10 hatching        touchframe.commands.bench.render_trades.trade_hatching                (a style choice:
    no error)
    11 moving_detail   touchframe.commands.bench.moving_trade.trade_rows

This is the one runner of the trades (``run``); the modules above only measure. A trade that
raises is kept in the report as ``failed: <why>`` instead of losing the others (the test run
requires every one to be ``ok``); a number an optional piece could not give (None) reads
``n/a`` (``touchframe.commands.bench.trade.num``). Sizes: ``full`` (realistic, minutes, progress on
stderr), ``quick`` (under 2 minutes on a 2-core llvmpipe machine) and ``tiny`` (the test
suite's, seconds). This module is CLI-level wiring (like ``touchframe.commands.main``): it imports
renderers, lazily, inside the trades.
"""

from __future__ import annotations

import argparse
import os
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from touchframe.commands.bench.trade import Trade, TradeSpec, num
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
    """The scene of the SSAO, supersampling and hatching trades: ``sample`` (the embedded brain) or
    ``spheres`` (two overlapping spheres: a crease, no files to load, no extraction)."""
    quick: bool = True
    """The simplification and stipple trades' own quick sizes (else their full ones)."""
    anatomy: tuple[tuple[int, int], tuple[float, ...]] = ((480, 480), (1.0, 1.5, 2.0, 3.0))
    """The anatomy tone trade: render px and gammas (each at every window)."""
    hatch_size: tuple[int, int] | None = None
    """The hatching trade's image (None: ``ss_size``); at 48x40 the spheres show no strokes."""
    moving: tuple[tuple[int, int], int] = ((440, 360), 7)
    """The moving-detail trade: the explorer's moving frame (half its 880x720 window), rounds."""
    display: tuple[int, tuple[int, int], tuple[float, ...]] = (3_000, (440, 360), (0.5, 1.0))
    """The display-budget trade: streamlines, image, densities (the reference, all, is added);
    the image must be big enough that the budgets pass the 100 000-segment floor."""


SIZES = {
    "tiny": Sizes(1, 32, False, (48, 40), 32, (48, 40), (64, 64), (10_000,), 60, 300, "spheres",
                  hatch_size=(96, 80), anatomy=((480, 480), (1.0, 2.0)), moving=((220, 180), 1)),
    "quick": Sizes(2, 64, True, (110, 90), 64, (110, 90), (128, 128), (100_000,), 400,
                   display=(10_000, (880, 720), (0.25, 0.5, 1.0))),
    "full": Sizes(7, 128, True, (220, 180), 128, (220, 180), (256, 256), (100_000, 1_000_000), 400,
                  quick=False, display=(20_000, (880, 720), (0.125, 0.25, 0.5, 1.0, 2.0))),
}


def _row_at(rows: list[dict[str, Any]], key: str, value: Any) -> dict[str, Any]:
    return next(r for r in rows if r[key] == value)


# -- 1. iso-surface grid stride ----------------------------------------------------------------

def iso_stride(gl: Any, sizes: Sizes, say: Callable[[str], None]) -> Trade:
    from renderers.base import VolumeSurface
    from renderers.isosurface import STRIDES
    from touchframe.commands.bench.isosurface_trade import bench_isosurface, brain_case
    from touchframe.commands.bench.phantoms import sphere_case, torus_case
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
    return Trade(
        knob="VolumeSurface.stride (marching-cubes cell = stride voxels)",
        setting="stride", default=default, time_key="ms",
        time_label="extraction ms (GPU, 4 passes, median)",
        error_key="error_mean_mm", error_label="mean distance to the reference surface (mm)",
        reference="sphere and torus: the analytic surface (signed distance fields, iso 0); sample brain "
                  "mask: the stride-1 GPU mesh (exact point-to-triangle distance), and its area",
        error="mean and max distance of every vertex to the reference surface (mm); area error (%) against "
              "the analytic area (sphere, torus) or the stride-1 area (brain)",
        columns=[("volume", "volume"), ("stride", "stride"), ("triangles", "triangles"), ("ms", "ms"),
                 ("error_mean_mm", "mean mm"), ("error_max_mm", "max mm"), ("area_error_pct", "area %"),
                 ("skimage_ms", "skimage ms")],
        rows=rows, why_default=why, default_ok=ok, series="volume",
        extra={"strides_supported": list(STRIDES)})


def _why_stride(rows: list[dict[str, Any]], default: int, brain: bool) -> tuple[str, bool]:
    volume = "brain_mask" if brain else rows[0]["volume"]
    mine = [r for r in rows if r["volume"] == volume]
    base = _row_at(mine, "stride", default)
    coarser = [r for r in mine if r["stride"] > default]
    if not coarser:
        return f"Stride {default} is the only one measured.", True
    nxt = coarser[0]
    speed = (f"Default {default}: on the {volume}, stride {nxt['stride']} extracts "
             f"{num(base['ms'] / nxt['ms'], '.1f')}x faster ({num(nxt['ms'], '.0f')} vs "
             f"{num(base['ms'], '.0f')} ms) but ")
    live = (" Stride 1 stays the default; the coarser strides are for moving the threshold live "
            "(extraction is cached, so the default is paid once per iso-value).")
    if not brain:
        return (speed + f"its mean error grows from {num(base['error_mean_mm'], '.3f')} to "
                f"{num(nxt['error_mean_mm'], '.3f')} mm and its area by "
                f"{num(nxt['area_error_pct'], '+.1f')} %." + live, True)
    area = nxt["area_error_pct"]
    ok = area is not None and abs(area) > 2.0
    text = (speed + f"its area is {num(area, '+.1f')} % off and its vertices "
            f"{num(nxt['error_mean_mm'], '.2f')} mm (max {num(nxt['error_max_mm'], '.2f')} mm) from the "
            "stride-1 surface: "
            + ("more than the few per cent the surface checks allow." if ok else
               "within the few per cent the surface checks allow, so stride 2 would do: CHECK the default."))
    return text + live, ok


# -- 2. SSAO samples ---------------------------------------------------------------------------

def _ao_scene(sizes: Sizes) -> tuple[Any, Any]:
    """(scene, projection) of the screen-space trades: the sample, or the two spheres (tiny)."""
    from touchframe.commands.bench import render_trades as trades
    from touchframe.commands.bench.phantoms import spheres_scene

    return trades.sample_scene() if sizes.ao_scene == "sample" else spheres_scene()


def ssao_samples(gl: Any, sizes: Sizes, say: Callable[[str], None]) -> Trade:
    from renderers.illustrative.renderer import SsaoStyle
    from touchframe.commands.bench import render_trades as trades
    from touchframe.commands.bench.ao_reference import ssao_against_reference

    samples = (4, 8, 16, 32, 64)
    scene, projection = _ao_scene(sizes)
    # timing and self-convergence from touchframe.commands.bench.render_trades (its own ray pass off: traced
    # once, here)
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
    return Trade(
        knob="SsaoStyle.samples (Vogel-spiral samples per pixel)", setting="samples", default=default,
        time_key="ssao_ms", time_label="SSAO pass ms (GPU timer, median)", error_key="mae",
        error_label="mean |AO_ssao - AO_ray| over surface pixels",
        reference=f"ray-traced range-limited AO of the same meshes and view (touchframe.commands.bench."
                  f"ao_reference: "
                  f"{sizes.ao_directions} cosine-weighted directions per pixel, range R = the SSAO radius "
                  f"{num(ref['radius_mm'])} mm), mean {num(ref['mean_reference'], '.3f')}; also the same "
                  f"estimator at {trades.REFERENCE_SAMPLES} samples (self = sampling error only)",
        error="mae / correlation: SSAO against the ray-traced AO over the "
              f"{ref['surface_px']} surface pixels of the {sizes.ao_scene} at "
              f"{sizes.ao_size[0]}x{sizes.ao_size[1]}; "
              f"self: mean |AO - AO_{trades.REFERENCE_SAMPLES}|; cross: fraction of pixels whose "
              "cross-hatching choice differs from the 256-sample one",
        columns=[("samples", "samples"), ("ssao_ms", "ssao ms"), ("frame_ms", "frame ms"),
                 ("mae", "MAE vs ray"), ("correlation", "corr vs ray"), ("mean_ssao", "mean AO"),
                 ("self_error", "self err"), ("cross_differ", "cross")],
        rows=rows, why_default=why, default_ok=ok, extra={"reference_seconds": ref["seconds"]})


def _why_samples(rows: list[dict[str, Any]], default: int, mean_ref: float) -> tuple[str, bool | None]:
    base = _row_at(rows, "samples", default)
    top = rows[-1]
    measured = [r for r in rows if r["samples"] > default and r["mae"] is not None]
    if base["mae"] is None or not measured:
        return (f"Default {default}: no ray-traced error was measured at {default} and above, so there is "
                "no verdict.", None)
    best = min(measured, key=lambda r: r["mae"])
    gain = base["mae"] - best["mae"]
    ok = gain <= max(0.01, 0.1 * base["mae"])
    cross = None if base["cross_differ"] is None else 100 * base["cross_differ"]
    text = (f"Default {default}: against the ray-traced AO the error is {num(base['mae'], '.3f')} at "
            f"{default} and {num(top['mae'], '.3f')} at {top['samples']} samples (correlation "
            f"{num(base['correlation'])} vs {num(top['correlation'])}), while the SSAO pass goes from "
            f"{num(base['ssao_ms'], '.1f')} to {num(top['ssao_ms'], '.1f')} ms. The error left at "
            f"{top['samples']} is the screen-space estimator's own (it sees only the depth buffer; mean SSAO "
            f"{num(top['mean_ssao'], '.3f')} vs ray-traced {num(mean_ref, '.3f')}), which no sample count "
            f"removes; the sampling error itself is {num(base['self_error'], '.3f')} at {default} (the "
            f"cross-hatching choice differs from the 256-sample one on {num(cross, '.1f')} % of the surface "
            "pixels).")
    if ok:
        text += (f" More samples buy at most {num(gain, '.3f')} of the error against the reference: "
                 f"{default} is where the curve flattens.")
    else:
        text += (f" {best['samples']} samples still buy {num(gain, '.3f')} of the error against the "
                 f"reference (more than 10 %): the default of {default} looks LOW from these numbers.")
    return text, ok


# -- 3. supersampling --------------------------------------------------------------------------

def supersampling(gl: Any, sizes: Sizes, say: Callable[[str], None]) -> Trade:
    from touchframe.commands.bench import render_trades as trades

    scene, projection = _ao_scene(sizes)
    r = trades.trade_supersampling(gl, sizes.ss_size, runs=sizes.runs, scene=scene, projection=projection)
    rows = [dict(x) for x in r["rows"]]
    default = _cli_default("--ssaa")
    base = _row_at(rows, "ssaa", default)
    one = _row_at(rows, "ssaa", 1)
    top = rows[-1]
    ok = base["error_edges"] <= 0.5 * one["error_edges"] and top["targets_mb"] >= 2.5 * base["targets_mb"]
    less = 100 * (1 - base["error_edges"] / one["error_edges"])
    why = (f"Default {default}: edge error {num(one['error_edges'], '.1f')} -> "
           f"{num(base['error_edges'], '.1f')} levels from 1x to {default}x ({num(less, '.0f')} % "
           f"less), for {num(base['targets_mb'] / one['targets_mb'], '.1f')}x the target memory; going on to "
           f"{top['ssaa']}x takes it to {num(top['error_edges'], '.1f')} for "
           f"{num(top['targets_mb'] / base['targets_mb'], '.1f')}x the memory of {default}x and "
           f"{num(top['ms'] / base['ms'], '.1f')}x its ms. {default}x is the knee"
           + ("." if ok else " -- NOT clearly, from these numbers: see the table."))
    return Trade(
        knob="touchframe render --ssaa", setting="ssaa", default=default, time_key="ms",
        time_label="frame ms (render + GPU box down-sampling, fenced median)", error_key="error_edges",
        error_label="edge error (8-bit levels)", reference=r["reference"], error=r["error"],
        columns=[("ssaa", "ssaa"), ("ms", "ms"), ("targets_mb", "targets MB"), ("error_edges", "err edges"),
                 ("error_all", "err all")],
        rows=rows, why_default=why, default_ok=ok, extra={"size": r["size"]})


def _cli_default(flag: str) -> Any:
    """A default of ``touchframe render``'s own parser (one source of truth)."""
    from touchframe.commands.render import add_arguments

    parser = argparse.ArgumentParser()
    add_arguments(parser)
    return next(a.default for a in parser._actions if flag in a.option_strings)


# -- 4. G-buffer position precision ------------------------------------------------------------

def position_bits(gl: Any, sizes: Sizes, say: Callable[[str], None]) -> Trade:
    from renderers.illustrative import IllustrativeRenderer
    from touchframe.commands.bench import render_trades as trades

    r = trades.trade_position_bits(gl, sizes.pos_size, runs=sizes.runs)
    rows = [dict(x) for x in r["rows"]]
    default = IllustrativeRenderer.__dataclass_fields__["position_bits"].default
    full, half = _row_at(rows, "bits", "32"), _row_at(rows, "bits", "16")
    ok = half["jaggedness"] > 1.2 * full["jaggedness"] or half["differ_fraction"] > 0.1
    again = _row_at(rows, "bits", "32 (again)")
    why = (f"Default {default}: 16-bit positions save {num(full['position_mb'] - half['position_mb'])} MB "
           f"here (half of the position target) and {num(full['ms'] - half['ms'], '+.1f')} ms, but make the "
           f"strokes jagged ({num(half['jaggedness'], '.3f')} vs {num(full['jaggedness'], '.3f')}) and move "
           f"{num(100 * half['differ_fraction'], '.0f')} % of the ink pixels at brain-like coordinates "
           f"(~100 mm, float16 steps 0.06 mm); the repeated 32-bit render differs by "
           f"{num(100 * again['differ_fraction'], '.0f')} %, so the change is the precision, not noise."
           + ("" if ok else " From these numbers 16 bits would do: CHECK the default."))
    return Trade(
        knob="IllustrativeRenderer.position_bits", setting="bits", default=str(default), time_key="ms",
        time_label="frame ms (fenced median)", error_key="jaggedness",
        error_label="stroke jaggedness (std/mean of ink run lengths)", reference=r["reference"],
        error=r["error"],
        columns=[("bits", "bits"), ("ms", "ms"), ("position_mb", "position MB"), ("targets_mb", "all MB"),
                 ("jaggedness", "jagged"), ("differ_fraction", "differ"), ("ink_px", "ink px")],
        rows=rows, why_default=why, default_ok=ok, extra={"scene": r["scene"], "size": r["size"]})


# -- 5. fiber selection ------------------------------------------------------------------------

def selection(gl: Any, sizes: Sizes, progress: Callable[[str], None]) -> Trade:
    from touchframe.commands.bench.select import measure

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
           f"{vert['missed']} of {exact['selected']} ({num(vert['missed_pct'], '.1f')} %) and saves "
           f"{num(saved)} ms per drag query on the index ({num(exact['index_ms'])} vs "
           f"{num(vert['index_ms'])} ms); at 5 mm steps it misses {num(vert5['missed_pct'], '.1f')} %. "
           + (f"The exact drag query fits in a 60 Hz frame ({frame_ms:.1f} ms), so the fibers the vertex "
              "test loses buy nothing worth having." if ok else
              f"The exact drag query takes more than a 60 Hz frame ({frame_ms:.1f} ms): at this size the "
              "vertex-only test may be worth its misses while dragging -- CHECK the default."))
    return Trade(
        knob="FiberIndex.query(vertex_only=...)", setting="test", default="exact 1 mm",
        time_key="bruteforce_ms",
        time_label="query ms (numpy brute force; same data, same boxes)", error_key="missed_pct",
        error_label="missed streamlines (% of the exact answer)",
        reference="the exact segment-box test on the same curves (touchframe.fibers.select)",
        error="streamlines the exact test selects that the vertex-only one does not; two 20 mm boxes on "
              "synthetic whole-brain tractograms (touchframe.commands.bench.tractogram_synth), "
              "5 mm = every 5th point",
        columns=[("streamlines", "streamlines"), ("test", "test"), ("selected", "selected"),
                 ("missed", "missed"), ("missed_pct", "missed %"), ("index_ms", "index drag ms"),
                 ("bruteforce_ms", "brute ms")],
        rows=rows, why_default=why, default_ok=ok, series="streamlines")


# -- 6. streamline simplification ---------------------------------------------------------------

def simplification(gl: Any, sizes: Sizes, say: Callable[[str], None]) -> Trade:
    from touchframe.commands.bench import fiber_trade

    size = {} if sizes.fiber_streamlines is None else {"n_streamlines": sizes.fiber_streamlines}
    rows = fiber_trade.trade_rows(gl, tolerances=(0.0, 0.1, 0.5, 1.0), quick=sizes.quick, **size)
    return simplification_trade([dict(r) for r in rows], fiber_trade.DEFAULT_TOLERANCE_MM,
                                fiber_trade.REFERENCE)


def simplification_trade(rows: list[dict[str, Any]], default: float, reference: str) -> Trade:
    """The trade from ``fiber_trade.trade_rows``'s rows (one per tolerance) and the default level."""
    base = min(rows, key=lambda r: abs(r["tolerance_mm"] - default))
    full = min(rows, key=lambda r: r["tolerance_mm"])
    ok = base["max_error_mm"] <= 1.0
    share = 100 * base["vertices"] / max(1, full["vertices"])
    above = [r for r in rows if r["tolerance_mm"] > base["tolerance_mm"]]
    why = (f"Default {default} mm: {base['vertices']:,} of {full['vertices']:,} vertices drawn "
           f"({num(share, '.0f')} %), max error {num(base['max_error_mm'])} mm "
           f"(mean {num(base['mean_error_mm'], '.3f')}), "
           f"{num(base['ms_per_frame'], '.1f')} vs {num(full['ms_per_frame'], '.1f')} ms per frame "
           "unsimplified"
           + ("" if ok else "; the error exceeds 1 mm (a voxel): CHECK it")
           + (f"; the next step ({above[0]['tolerance_mm']:g} mm) saves "
              f"{num(base['ms_per_frame'] - above[0]['ms_per_frame'], '.1f')} ms more for a max error of "
              f"{num(above[0]['max_error_mm'])} mm" if above else "")
           + ". It is the level drawn while the view moves; the full streamlines come back when it "
           "stops.")
    return Trade(
        knob="FiberStyle.moving_tolerance_mm (the level drawn while moving)", setting="tolerance_mm",
        default=default, time_key="ms_per_frame", time_label="ms per frame", error_key="max_error_mm",
        error_label="max geometric error (mm)", reference=reference,
        error="max and mean distance of the simplified polylines to the original (mm)",
        columns=[(k, k) for k in ("tolerance_mm", "vertices", "max_error_mm", "mean_error_mm",
                                  "ms_per_frame")],
        rows=rows, why_default=why, default_ok=ok)


# -- 6b. the display budget of big tractograms (touchframe/commands/bench/display_trade.py) ----------

def display_budget(gl: Any, sizes: Sizes, say: Callable[[str], None]) -> Trade:
    from touchframe.commands.bench import display_trade

    n, size, densities = sizes.display
    say(f"  display budget at {n:,} streamlines, {size[0]}x{size[1]}")
    rows = display_trade.trade_rows(gl, n, size, max(1, sizes.runs - 1), (*densities, None))
    default = display_trade.DEFAULT_DENSITY
    base = min((r for r in rows if r["density"] != "all"), key=lambda r: abs(r["density"] - default))
    full = rows[-1]
    why = (f"Default {default} segments per image px: {base['streamlines']:,} of {full['streamlines']:,} "
           f"streamlines drawn, {num(base['ms_per_frame'], '.0f')} vs {num(full['ms_per_frame'], '.0f')} ms "
           f"per frame and {num(base['fiber_gpu_mb'], '.1f')} vs {num(full['fiber_gpu_mb'], '.1f')} MB of "
           f"fiber buffers against drawing all; {num(100 * base['coverage'], '.0f')} % of the voxels the "
           f"bundles reach are still reached, {num(100 * base['image_diff'], '.1f')} % of the pixels "
           "differ. At 10^6 streamlines drawing all is a black blot and 1.2 GB of buffers; the subset "
           "stays the same size.")
    return Trade(
        knob="FiberStyle.display_density (segments per image px of a big tractogram)", setting="density",
        default=default, time_key="ms_per_frame", time_label="ms per frame (fibers alone)",
        error_key="image_diff", error_label="pixels differing from drawing all (share)",
        reference=display_trade.REFERENCE,
        error="share of pixels whose ink differs from the all-streamlines frame; coverage = share of the "
              "2 mm voxels the tractogram reaches that the subset reaches",
        columns=[(k, k) for k in ("density", "streamlines", "segments", "ms_per_frame", "fiber_gpu_mb",
                                  "image_diff", "coverage")],
        rows=rows, why_default=why, default_ok=None)


# -- 7. retain-touch time ----------------------------------------------------------------------

def retain(gl: Any, sizes: Sizes, say: Callable[[str], None]) -> Trade:
    from touchframe.commands.bench.input import retain_trade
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
           f"break a gesture ({num(base['broken_pct'], '.1f')} %), no real release is merged with the next "
           f"touch ({base['merged_with_next_touch']}), and a real release pays "
           f"{num(base['release_latency_ms'], '.0f')} ms")
    if prev is not None:
        why += f"; at {prev['retain_ms']} ms {num(prev['broken_pct'], '.1f')} % break"
    if nxt is not None:
        why += (f"; at {nxt['retain_ms']} ms {num(nxt['broken_pct'], '.1f')} % for "
                f"{num(nxt['release_latency_ms'], '.0f')} ms")
    merging = next((r for r in above if r["merged_with_next_touch"] > 0), None)
    if merging is not None:
        why += (f"; at {merging['retain_ms']} ms {merging['merged_with_next_touch']} real releases merge "
                "with the next touch (the user's next gesture becomes part of the last)")
    why += "." if ok else ". From these numbers the default looks WRONG."
    return Trade(
        knob="Settings.retain_s", setting="retain_ms", default=default, time_key="release_latency_ms",
        time_label="added release latency (ms, median)", error_key="broken_pct",
        error_label="gestures broken by accidental lifts (%)",
        reference="labelled episodes (touchframe.commands.bench.touch_streams.labelled_lifts): "
                  "each accidental lift and each "
                  "real release is known",
        error="broken: accidental lifts that reached the gesture machine as an up; merged: real releases "
              "joined to the next touch",
        columns=[("retain_ms", "retain ms"), ("broken", "broken"), ("broken_pct", "broken %"),
                 ("merged_with_next_touch", "merged"), ("release_latency_ms", "latency ms")],
        rows=rows, why_default=why, default_ok=ok)


# -- 8. stipples --------------------------------------------------------------------------------

def stipples(gl: Any, sizes: Sizes, say: Callable[[str], None]) -> Trade:
    from renderers.illustrative.slices import StippleStyle
    from touchframe.commands.bench import stipple_trade as stipple_trade

    rows = [dict(r) for r in stipple_trade.trade_rows(quick=sizes.quick, gl=gl)]
    return stipples_trade(rows, StippleStyle.per_px2, StippleStyle.depth, stipple_trade.random_row())


def stipples_trade(rows: list[dict[str, Any]], density: float, depth: int, random: dict[str, Any]) -> Trade:
    """The trade from ``stipple.trade.trade_rows``'s rows (one per density and depth), the default
    density and depth, and the nearest-neighbour statistics of random points (the baseline)."""
    for r in rows:
        r["setting"] = f"d{r['density']:g} t{r['depth']}"
    default = f"d{density:g} t{depth}"
    ok = None
    base = next((r for r in rows if r["setting"] == default), None)
    if base is None:
        why = f"The default {default} is not among the measured rows."
    else:
        ok = base["count_dev_pct"] <= 10.0
        why = (f"Default {default}: the stipple count stays within {num(base['count_dev_pct'], '.1f')} % "
               f"under zoom (nearest-neighbour CV {num(base['nn_cv'])}) for {num(base['cpu_ms'])} ms CPU"
               + ("" if base.get("gpu_ms") is None else f" and {num(base['gpu_ms'])} ms GPU")
               + ("." if ok else "; more than 10 %: CHECK the default."))
        shallower = [r for r in rows if r["density"] == base["density"] and r["depth"] < base["depth"]]
        worst = max(rows, key=lambda r: r["count_dev_pct"])
        if shallower:
            same = [r for r in shallower if r["count_dev_pct"] <= base["count_dev_pct"] + 0.5]
            if same:
                why += (f" Depth {same[0]['depth']} already holds the count as well over this zoom range "
                        f"({num(same[0]['cpu_ms'])} ms walk vs {num(base['cpu_ms'])} ms at the default "
                        "depth): "
                        "the default is deeper than these zooms need, margin for stronger zoom.")
        why += (f" The worst row is {worst['setting']} ({num(worst['count_dev_pct'], '.1f')} %: too "
                "shallow a tile set for the density and the zoom runs out of points).")
    gpu = all(r.get("gpu_ms") is not None for r in rows)
    return Trade(
        knob="StippleStyle.per_px2 (dots per px^2) and StippleStyle.depth", setting="setting",
        default=default, time_key="gpu_ms" if gpu else "cpu_ms",
        time_label="GPU ms" if gpu else "CPU ms (tile walk, one frame)",
        error_key="count_dev_pct", error_label="count deviation under zoom (%)",
        reference="the stipple count expected from the density at each zoom",
        error="deviation of the stipple count from its expected value over a zoom sweep (%); "
              "nn_cv: coefficient of variation of nearest-neighbour distances (uniform random points at "
              f"{random['density']:g}/px^2: nn_ratio {num(random['nn_ratio'], '.3f')}, nn_cv "
              f"{num(random['nn_cv'], '.3f')})",
        columns=[(k, k) for k in ("setting", "density", "depth", "count_dev_pct", "nn_ratio", "nn_cv",
                                  "cpu_ms", "gpu_ms")],
        rows=rows, why_default=why, default_ok=ok, series="depth", extra={"random_points": random})


# -- 9. anatomy tone ----------------------------------------------------------------------------

def anatomy_tone(gl: Any, sizes: Sizes, say: Callable[[str], None]) -> Trade:
    from renderers.illustrative.slices import AnatomyTone
    from touchframe.commands.bench import anatomy_trade

    size, gammas = sizes.anatomy
    say(f"  anatomy tone at {size[0]}x{size[1]}, gammas {', '.join(f'{g:g}' for g in gammas)}")
    tone = AnatomyTone()
    windows = tuple(dict.fromkeys(((tone.low_pct, tone.high_pct), *anatomy_trade.WINDOWS)))
    gammas = tuple(dict.fromkeys((*gammas, tone.gamma)))
    rows = anatomy_trade.trade_rows(gl, size, windows, gammas, runs=max(1, sizes.runs))
    return anatomy_tone_trade(rows, tone)


def anatomy_tone_trade(rows: list[dict[str, Any]], tone: Any) -> Trade:
    """The trade from ``anatomy_trade.trade_rows``'s rows and the default ``AnatomyTone``."""
    default = f"p{tone.low_pct:g}-{tone.high_pct:g} g{tone.gamma:g}"
    base = next((r for r in rows if r["setting"] == default), None)
    finite = [r for r in rows if r["spearman"] == r["spearman"]]
    ok: bool | None = None
    if base is None or not finite:
        why = f"The default {default} is not among the measured rows."
    else:
        best = max(finite, key=lambda r: r["spearman"])
        linear = next((r for r in rows if (r["low_pct"], r["high_pct"], r["gamma"]) == (0.0, 100.0, 1.0)),
                      None)
        ok = base["spearman"] >= best["spearman"] - 0.1 and (base["wm_gm"] or 0.0) > 1.5
        why = (f"Default {default}: the ink of {base['cells']} cells of the sample T1's axial cut follows "
               f"their intensity with rank correlation {num(base['spearman'], '.2f')}, white matter gets "
               f"{num(base['wm_gm'], '.1f')} times the ink of gray matter, for "
               f"{num(base['stipple_ms'], '.1f')} ms of stipple pass and {num(base['window_ms'], '.0f')} ms "
               "once for the window")
        if linear is not None:
            why += (f"; the plain min..max linear map gives {num(linear['spearman'], '.2f')} and "
                    f"{num(linear['wm_gm'], '.1f')} (most of the range goes to the darkest fluid "
                    "and the brightest outliers, the tissues share a narrow band of density, which the "
                    "dots' counting noise scrambles)")
        why += (f"; the best row, {best['setting']}, gives {num(best['spearman'], '.2f')} at "
                f"{num(best['wm_gm'], '.1f')} (a steeper gamma empties the cortex: gray matter then reads as "
                "paper, not as a tone)")
        why += "." if ok else ". From these numbers the default looks WRONG."
    return Trade(
        knob="AnatomyTone.low_pct, high_pct (intensity window, percentiles inside the cut volume) and gamma",
        setting="setting", default=default, time_key="stipple_ms",
        time_label="stipple pass ms (fenced median)",
        error_key="spearman", error_label="rank correlation of ink with intensity (1 = exact order)",
        reference="the T1's own intensity per 12 mm cell of the cut (the embedded sample's MNI T1)",
        error="Spearman's rank correlation between a cell's mean T1 and the share of its pixels the "
              "stipples ink; wm_gm: ink in white-matter cells over ink in gray-matter cells (the sample's "
              "tissue maps)",
        columns=[(k, k) for k in ("setting", "low_pct", "high_pct", "gamma", "spearman", "wm_gm", "dots",
                                  "stipple_ms", "window_ms")],
        rows=rows, why_default=why, default_ok=ok, series="gamma")


# -- 10. hatching ----------------------------------------------------------------------------------

def hatching(gl: Any, sizes: Sizes, say: Callable[[str], None]) -> Trade:
    from renderers.illustrative import HatchStyle
    from touchframe.commands.bench import render_trades as trades

    scene, projection = _ao_scene(sizes)
    r = trades.trade_hatching(gl, sizes.hatch_size or sizes.ss_size, runs=sizes.runs, scene=scene,
                              projection=projection)
    rows = [{"setting": f"{x['distance']} w{x['wide_px']:g}", **x} for x in r["rows"]]
    style = HatchStyle()
    default = f"{style.distance} w{style.wide_px:g}"
    base = _row_at(rows, "setting", default)
    others = [x["hatching_ms"] for x in rows if x["distance"] != style.distance]
    thin = {x["distance"]: x["ink"] for x in rows if x["wide_px"] == 0.0}
    wide = {x["distance"]: x["ink"] for x in rows if x["wide_px"] > 0.0}
    gain = [wide[d] / thin[d] - 1.0 for d in wide if d in thin and thin[d] > 0]
    why = (f"A style choice, not an accuracy knob (no error here; tests/test_hatching_styles.py checks the "
           f"strokes' spacing and continuity). Default {default}: the hatching pass takes "
           f"{num(base['hatching_ms'], '.1f')} ms and inks {num(100 * base['ink'], '.1f')} % of the pixels"
           + (f"; the other distance functions take {num(min(others), '.1f')} to {num(max(others), '.1f')} ms"
              if others else "")
           + (f"; AO-widened strokes lay {num(100 * min(gain), '.0f')} to {num(100 * max(gain), '.0f')} % "
              "more ink than thin ones (w0)" if gain else "")
           + ".")
    return Trade(
        knob="HatchStyle.distance (the level sets the strokes follow) and HatchStyle.wide_px",
        setting="setting", default=default, time_key="hatching_ms",
        time_label="hatching pass ms (fenced median)", error_key="ink",
        error_label="ink (fraction of black pixels; not an error)",
        reference="none: the look is the choice", error=r["error"],
        columns=[("setting", "setting"), ("distance", "distance"), ("wide_px", "wide px"), ("ink", "ink"),
                 ("hatching_ms", "hatching ms")],
        rows=rows, why_default=why, default_ok=None, series="wide_px", extra={"size": r["size"]})


# -- 11. moving detail ----------------------------------------------------------------------------

MOVING_IOU_FLOOR = 0.95
"""A knob is worth taking while moving when the moving frame keeps this much of the still styles'
ink (IoU) ..."""
MOVING_MIN_SAVING_MS = 1.0
"""... and saves at least this much of the passes it changes (less is within a frame's noise)."""


def moving_detail(gl: Any, sizes: Sizes, say: Callable[[str], None]) -> Trade:
    from renderers.illustrative import MovingStyle
    from touchframe.commands.bench.moving_trade import KNOB_PASSES, trade_rows

    size, runs = sizes.moving
    default = MovingStyle()
    rows = trade_rows(gl, size, runs, default)
    why, ok = _why_moving(rows, default)
    return Trade(
        knob="IllustrativeRenderer.moving (MovingStyle: ssao_samples, stipple_density, halo_px)",
        setting="setting", default="default", time_key="ms",
        time_label="moving frame ms (fenced passes, median each, summed)", error_key="mae",
        error_label="mean |moving - still styles| (8-bit levels)",
        reference="the same moving frame (sample, three planes through its centre, coarse iso-surfaces, "
                  f"simplified fibers, {size[0]}x{size[1]}) drawn with the still frame's styles",
        error="mae: mean absolute difference in 8-bit levels over all pixels; ink_iou: ink pixels (< 128) "
              "in both over ink in either",
        columns=[("setting", "setting"), ("ms", "ms"),
                 *((f"{p}_ms", f"{p} ms") for p in KNOB_PASSES.values()), ("mae", "MAE"),
                 ("ink_iou", "ink IoU")],
        rows=rows, why_default=why, default_ok=ok,
        extra={"size": list(size), "default_style": {f: getattr(default, f)
                                                     for f in MovingStyle.__dataclass_fields__}})


def _why_moving(rows: list[dict[str, Any]], default: Any) -> tuple[str, bool | None]:
    """The rule: a field takes the mildest of its measured values (``moving_trade.SETTINGS``
    order) that keeps ``MOVING_IOU_FLOOR`` of the ink and saves ``MOVING_MIN_SAVING_MS`` of the
    pass it changes; ok when the default takes exactly those."""
    from renderers.illustrative import MovingStyle
    from touchframe.commands.bench.moving_trade import KNOB_PASSES, SETTINGS, STILL

    ref = rows[0]
    said, worth = [], {}
    for (name, fields), row in zip(SETTINGS[1:], rows[1:], strict=False):
        (field_name, value), = fields.items()  # one knob a row
        pass_name = KNOB_PASSES[field_name]
        saved = ref[f"{pass_name}_ms"] - row[f"{pass_name}_ms"]
        if row["ink_iou"] >= MOVING_IOU_FLOOR and saved >= MOVING_MIN_SAVING_MS:
            worth.setdefault(field_name, value)
        said.append(f"{name} saves {num(saved, '.1f')} of the {pass_name} pass's "
                    f"{num(ref[f'{pass_name}_ms'], '.1f')} ms for {num(row['mae'], '.2f')} levels (ink IoU "
                    f"{num(row['ink_iou'], '.3f')})")
    taken = {f: getattr(default, f) for f in MovingStyle.__dataclass_fields__
             if getattr(default, f) != STILL[f]}
    mine = next(r for r in rows if r["setting"] == "default")
    ok = taken == worth
    text = (f"The moving frame's passes take {num(ref['ms'], '.1f')} ms: " + "; ".join(said)
            + f". Taken while moving when the ink IoU stays >= {MOVING_IOU_FLOOR} and the saving "
            f">= {MOVING_MIN_SAVING_MS} ms: "
            + (", ".join(f"{f}={v}" for f, v in worth.items()) or "none")
            + f". The default ({', '.join(f'{f}={v}' for f, v in taken.items()) or 'the still styles'}) "
            f"draws in {num(mine['ms'], '.1f')} ms at {num(mine['mae'], '.2f')} levels"
            + ("." if ok else ": NOT what the rule picks from these numbers -- CHECK the default."))
    return text, ok


# -- the registry and the run ------------------------------------------------------------------

REGISTRY: tuple[TradeSpec, ...] = (
    TradeSpec("iso_stride", "Iso-surface grid stride", iso_stride),
    TradeSpec("ssao_samples", "SSAO samples", ssao_samples),
    TradeSpec("supersampling", "Supersampling", supersampling),
    TradeSpec("position_bits", "G-buffer position precision", position_bits),
    TradeSpec("selection", "Fiber selection: exact segment test vs vertex-only", selection),
    TradeSpec("simplification", "Streamline simplification tolerance", simplification),
    TradeSpec("display_budget", "Fiber display budget of big tractograms", display_budget),
    TradeSpec("retain", "Retain-touch time", retain),
    TradeSpec("stipples", "Stipple density and Wang-tile depth", stipples),
    TradeSpec("anatomy_tone", "Anatomy on the cuts: intensity to stipple density", anatomy_tone),
    TradeSpec("hatching", "Hatching distance functions and AO-widened strokes", hatching),
    TradeSpec("moving_detail", "What a moving frame leaves out: SSAO samples, stipples, halos",
              moving_detail),
)
"""Every trade, in the report's order: key (file names, JSON), title, measurement."""


def run_trades(mode: str = "quick", progress: Callable[[str], None] | None = None,
        trades: tuple[TradeSpec, ...] = REGISTRY, done: Callable[[float], None] | None = None
               ) -> dict[str, Any]:
    """Every trade at the sizes of ``mode``; the dict ``report.write`` turns into files.
    ``progress`` gets the lines of a full run, ``done`` the fraction of trades finished (the
    terminal bar, ``touchframe.progress``)."""
    from renderers.gl import GLContext

    if mode not in MODES:
        raise ValueError(f"mode must be one of {MODES}, got {mode!r}")
    say = progress or (lambda _msg: None)
    sizes = SIZES[mode]
    start = time.perf_counter()
    load = [os.getloadavg()[0]]
    gl = GLContext.create()
    try:
        device = str(gl.ctx.info["GL_RENDERER"])
        out = []
        for i, spec in enumerate(trades, 1):
            say(f"[{i}/{len(trades)}] {spec.title} ...")
            t0 = time.perf_counter()
            try:
                result = spec.measure(gl, sizes, say).to_json(spec.key, spec.title)
            except Exception as exc:  # one broken measurement must not lose the others' minutes
                result = spec.failed(exc)
            result["seconds"] = time.perf_counter() - t0
            # A trade ends with gl.targets.release(), which can release the bound framebuffer;
            # the iso-surface extractor restores whatever is bound, so bind GL's default first.
            gl.ctx.detect_framebuffer(0).use()
            say(f"[{i}/{len(trades)}] {spec.title}: {result['status']}, {result['seconds']:.1f} s")
            out.append(result)
            if done is not None:
                done(i / len(trades))
    finally:
        gl.release()
    load.append(os.getloadavg()[0])
    return {"format": "touchframe-tradeoffs", "version": 1, "mode": mode, "device": device,
            "cpus": os.cpu_count(), "load_average": load, "seconds": time.perf_counter() - start,
            "trades": out}


def add_arguments(parser: argparse.ArgumentParser) -> None:
    size = parser.add_mutually_exclusive_group()
    size.add_argument("--quick", action="store_true", help="small sizes (under 2 minutes on 2 cores)")
    size.add_argument("--tiny", action="store_true",
                      help="the test suite's sizes (seconds): checks that every trade runs, "
                           "numbers are rough")
    parser.add_argument("--out", default="tradeoffs", help="folder for the report (default ./tradeoffs)")


def run(args: argparse.Namespace) -> int:
    from touchframe.atomic import check_out_dir
    from touchframe.commands.bench.report import write
    from touchframe.progress import TerminalBar

    out = Path(args.out)
    problem = check_out_dir(out)
    if problem:
        raise UserError(problem)
    mode = "tiny" if getattr(args, "tiny", False) else "quick" if args.quick else "full"
    with TerminalBar("bench tradeoffs", total=len(REGISTRY), unit="trades") as bar:
        result = run_trades(mode, bar.line if mode == "full" else None, REGISTRY, done=bar)
    paths = write(result, out)
    print(f"touchframe bench tradeoffs ({mode}, {result['seconds']:.0f} s on {result['device']}): "
          f"wrote {', '.join(str(p) for p in paths)}")
    return 0
