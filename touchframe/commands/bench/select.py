"""``touchframe bench select``: two-box fiber selection, index vs brute force, on one tractogram.

What is measured, on a synthetic whole-brain-like tractogram (``touchframe.commands.bench.tractogram_synth``):
  * sizes (streamlines, points, MB) and the index build time and memory;
  * a drag: box A (20 mm) stays at x = −25, box B (20 mm) starts at x = +25 and moves 1 mm
    per query along y for ``DRAG_STEPS`` queries — what a user dragging a box asks for. The
    median over the drag is the headline number (``--runs`` drags, each starting with an
    empty answer cache, so every drag pays its first, full query);
  * "cold" queries with the answer cache cleared before each (both boxes from scratch): the
    cost when a scene is opened or both boxes jump;
  * brute force (every segment in numpy) on the same data and boxes, in the same run;
    the index's answer is checked against it;
  * vertex-only selection: how many streamlines it misses at 1 mm steps and at 5 mm steps
    (the same curves with every 5th point), and what it costs;
  * ``clipped``: the same drag with partial selection (``[style] clip = "between"``): each step
    the query and then the pieces between the boxes (``touchframe.fibers.clip_query``, compiled),
    against the per-streamline reference (``touchframe.fibers.clip``) on the same selection.
"""

from __future__ import annotations

import argparse
import statistics
import time
from typing import Any

import numpy as np

from touchframe.commands.bench import add_runs_and_json
from touchframe.commands.bench.tractogram_synth import decimate, synthetic_tractogram
from touchframe.console import UserError, print_json
from touchframe.fibers.clip import clip
from touchframe.fibers.clip_query import clip_compiled
from touchframe.fibers.index import FiberIndex
from touchframe.fibers.select import select_bruteforce
from touchframe.scene import Box

DRAG_STEPS = 50
BOX_MM = 20.0
CENTRE = (0.0, -18.0, 18.0)
GOALS = {"query_ms_median": 16.0, "speedup": 50.0, "build_s": 20.0}


def _box(x: float, dy: float) -> Box:
    return Box((CENTRE[0] + x, CENTRE[1] + dy, CENTRE[2]), (BOX_MM, BOX_MM, BOX_MM))


def _timed(fn, *args, **kwargs) -> tuple[float, Any]:
    start = time.perf_counter()
    result = fn(*args, **kwargs)
    return time.perf_counter() - start, result


def warm_up_index() -> None:
    """Load the compiled build and query code now (numba's cache; compiled once after an
    install), so a benchmark times the work, not the load."""
    FiberIndex(synthetic_tractogram(5)).query([((-1e3, -1e3, -1e3), (1e3, 1e3, 1e3))])


def drag_queries(index: FiberIndex, runs: int, vertex_only: bool = False,
                 moving: bool = False) -> tuple[list[float], float]:
    """Query times (s) over ``runs`` drags of box B; and the first query of the first drag.
    ``moving``: the explorer's query while the box moves (``FiberIndex.select_moving``)."""
    query = index.select_moving if moving else index.query
    a = _box(-25.0, 0.0)
    times: list[float] = []
    first = 0.0
    for run in range(runs):
        index.clear_cache()
        for step in range(DRAG_STEPS):
            b = _box(25.0, step - DRAG_STEPS / 2)
            seconds, _ = _timed(query, [a, b], vertex_only=vertex_only)
            times.append(seconds)
            if run == 0 and step == 0:
                first = seconds
    return times, first


def clipped_drag(index: FiberIndex, runs: int, mode: str = "between") -> dict[str, Any]:
    """The drag of ``drag_queries`` with partial selection: per step the query, then its pieces
    (compiled); the reference's pieces of the last step, checked equal and timed."""
    a = _box(-25.0, 0.0)
    query_s, clip_s = [], []
    clip_compiled(index.tractogram, np.zeros(0, np.int64), [a], mode)  # the compiled code loaded
    for _ in range(runs):
        index.clear_cache()
        for step in range(DRAG_STEPS):
            boxes = [a, _box(25.0, step - DRAG_STEPS / 2)]
            seconds, selected = _timed(index.select, boxes)
            query_s.append(seconds)
            seconds, (pieces, source) = _timed(clip_compiled, index.tractogram, selected, boxes, mode)
            clip_s.append(seconds)
    reference_s, (want, want_source) = _timed(clip, index.tractogram, selected, boxes, mode)
    agrees = np.array_equal(source, want_source) and np.array_equal(pieces.points, want.points)
    return {"mode": mode, "query_ms_median": 1e3 * statistics.median(query_s),
            "clip_ms_median": 1e3 * statistics.median(clip_s),
            "step_ms_median": 1e3 * statistics.median(np.add(query_s, clip_s)),
            "reference_ms": 1e3 * reference_s, "selected": int(selected.sum()),
            "pieces": pieces.n_streamlines, "agrees": bool(agrees)}


def measure(n_streamlines: int, runs: int, seed: int = 0) -> dict[str, Any]:
    gen_s, tr = _timed(synthetic_tractogram, n_streamlines, seed)
    # the compiled build and query code loaded (or compiled, once after an install) first, as
    # bench scale does: build_s is the build
    warm_up_index()
    index = FiberIndex(tr)
    build_s, _ = _timed(index.build)
    grid = index.grid
    drag, first = drag_queries(index, runs)
    boxes = [_box(-25.0, 0.0), _box(25.0, 0.0)]
    cold = []
    for step in range(0, DRAG_STEPS, max(1, DRAG_STEPS // 5)):
        index.clear_cache()
        seconds, _ = _timed(index.query, [boxes[0], _box(25.0, step - DRAG_STEPS / 2)])
        cold.append(seconds)
    index.clear_cache()
    selected = index.query(boxes)
    brute = []
    reference = None
    for _ in range(min(runs, 3)):
        seconds, reference = _timed(select_bruteforce, tr, boxes)
        brute.append(seconds)
    assert reference is not None
    vertex_drag, _ = drag_queries(index, 1, vertex_only=True)
    vertex_brute_s, vertex_ref = _timed(select_bruteforce, tr, boxes, vertex_only=True)
    coarse = decimate(tr, 5)
    coarse_seg_s, coarse_seg = _timed(select_bruteforce, coarse, boxes)
    coarse_vert_s, coarse_vert = _timed(select_bruteforce, coarse, boxes, vertex_only=True)

    query_ms = 1e3 * statistics.median(drag)
    brute_ms = 1e3 * statistics.median(brute)
    cold_ms = 1e3 * statistics.median(cold)
    n_sel = len(selected)
    result: dict[str, Any] = {
        "streamlines": tr.n_streamlines, "points": tr.n_points, "mb": tr.nbytes / 1e6,
        "generate_s": gen_s, "build_s": build_s, "cell_mm": grid.cell_mm,
        "grid_cells": list(grid.dims), "index_entries": grid.n_entries,
        "index_mb": grid.nbytes / 1e6, "index_over_data": grid.nbytes / tr.nbytes,
        "runs": runs, "drag_steps": DRAG_STEPS, "box_mm": BOX_MM,
        "query_ms_median": query_ms, "query_ms_p95": 1e3 * float(np.percentile(drag, 95)),
        "query_first_ms": 1e3 * first, "query_cold_ms_median": cold_ms,
        "bruteforce_ms_median": brute_ms, "bruteforce_runs": len(brute),
        "speedup": brute_ms / query_ms, "speedup_cold": brute_ms / cold_ms,
        "selected": n_sel, "agrees": bool(np.array_equal(selected, np.flatnonzero(reference))),
        "vertex_only": {
            "query_ms_median": 1e3 * statistics.median(vertex_drag),
            "bruteforce_ms": 1e3 * vertex_brute_s,
            "selected_1mm": int(vertex_ref.sum()),
            "missed_1mm": int(reference.sum() - vertex_ref.sum()),
            "points_5mm": coarse.n_points,
            "selected_segments_5mm": int(coarse_seg.sum()),
            "selected_5mm": int(coarse_vert.sum()),
            "missed_5mm": int(coarse_seg.sum() - coarse_vert.sum()),
            "bruteforce_ms_5mm": 1e3 * coarse_seg_s, "bruteforce_vertex_ms_5mm": 1e3 * coarse_vert_s,
        },
    }
    result["clipped"] = clipped_drag(index, runs)
    result["goals"] = {
        "query_ms_median": query_ms <= GOALS["query_ms_median"],
        "speedup": result["speedup"] >= GOALS["speedup"],
        "build_s": build_s <= GOALS["build_s"],
        "index_memory": grid.nbytes <= tr.nbytes,
    }
    return result


def _pct(part: int, whole: int) -> str:
    return f"{100.0 * part / whole:.1f} %" if whole else "-"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--streamlines", type=int, default=1_000_000, help="tractogram size")
    add_runs_and_json(parser, 5)


def run(args: argparse.Namespace) -> int:
    if not 100 <= args.streamlines <= 5_000_000 or args.runs < 1:
        raise UserError("bench select needs 100 <= --streamlines <= 5000000 and --runs >= 1")
    r = measure(args.streamlines, args.runs)
    if args.json:
        print_json(r)
        return 0
    v = r["vertex_only"]
    ok = {True: "meets", False: "MISSES"}
    print(f"touchframe bench select: {r['streamlines']:,} synthetic streamlines, {r['points']:,} points, "
          f"{r['mb']:.0f} MB (generated in {r['generate_s']:.1f} s)")
    print(f"  index: uniform grid, {r['cell_mm']:.2f} mm cells {'x'.join(map(str, r['grid_cells']))}, "
          f"{r['index_entries']:,} entries, {r['index_mb']:.0f} MB "
          f"({100 * r['index_over_data']:.0f} % of the streamlines) "
          f"-> {ok[r['goals']['index_memory']]} the memory goal")
    print(f"  build: {r['build_s']:.2f} s -> {ok[r['goals']['build_s']]} the 20 s goal")
    print(f"  drag ({r['runs']} x {r['drag_steps']} queries, two {r['box_mm']:.0f} mm boxes, one moved "
          f"1 mm per query): median {r['query_ms_median']:.2f} ms, p95 {r['query_ms_p95']:.2f} ms, "
          f"first {r['query_first_ms']:.1f} ms -> {ok[r['goals']['query_ms_median']]} the 16 ms goal")
    print(f"  cold query (no cached box): median {r['query_cold_ms_median']:.1f} ms")
    print(f"  brute force (numpy, every segment): median {r['bruteforce_ms_median']:.0f} ms of "
          f"{r['bruteforce_runs']} -> speed-up {r['speedup']:.0f}x drag, {r['speedup_cold']:.0f}x cold "
          f"-> {ok[r['goals']['speedup']]} the 50x goal")
    print(f"  selected: {r['selected']:,} streamlines; index == brute force: {r['agrees']}")
    print(f"  vertex-only: 1 mm steps misses {v['missed_1mm']:,} of {r['selected']:,} "
          f"({_pct(v['missed_1mm'], r['selected'])}), drag median {v['query_ms_median']:.2f} ms, "
          f"brute force {v['bruteforce_ms']:.0f} ms")
    print(f"               5 mm steps misses {v['missed_5mm']:,} of {v['selected_segments_5mm']:,} "
          f"({_pct(v['missed_5mm'], v['selected_segments_5mm'])}), brute force "
          f"{v['bruteforce_vertex_ms_5mm']:.0f} ms vs {v['bruteforce_ms_5mm']:.0f} ms segments")
    c = r["clipped"]
    print(f"  clipped ({c['mode']}): drag median {c['step_ms_median']:.2f} ms a step (query "
          f"{c['query_ms_median']:.2f} + pieces {c['clip_ms_median']:.2f} ms, compiled) for "
          f"{c['pieces']:,} pieces of {c['selected']:,} streamlines; reference {c['reference_ms']:.0f} ms; "
          f"compiled == reference: {c['agrees']}")
    return 0
