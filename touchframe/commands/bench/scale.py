"""``touchframe bench scale``: a whole-brain-like tractogram at real sizes, from file to frame.

Per N (``--streamlines``, default ``DEFAULT_STREAMLINES``): a synthetic tractogram of N
streamlines (``touchframe.commands.bench.tractogram_synth``: 50-150 points at 1 mm in the sample's MNI brain)
is
written to a real .tck first, so loading is measured, then two fresh processes read it:

- ours: ``load_s`` (``TractogramFile``: header + chunked points), ``index_s`` (the selection
  grid, ``touchframe.fibers.grid_build``'s compiled walks; their one-time load from numba's
  cache, or their compilation on the first run after an install, is ``index_warmup_s``,
  ``select.warm_up_index``, timed first), ``query_ms_median`` (a 20 mm box dragged past another,
  ``touchframe bench select``'s drag; ``moving_query_ms_median``: the same drag as the explorer
  asks it while the box moves, on the display prefix from ``index.PREFIX_MIN_STREAMLINES``,
  whose index takes ``prefix_index_s``), ``still_frame_ms`` / ``moving_frame_ms`` (the sample
  scene plus the tractogram, illustrative renderer, ``--size``, median of ``--runs``; a big
  set draws its display subset, ``touchframe.fibers.display_subset``), ``gpu_mb`` (every GPU allocation of
  the frame,
  ``renderers.gl.memory_report``), ``drawn_streamlines``, and ``peak_rss_mb`` (the process's
  peak resident memory: Python, GL, the sample's volumes, the points, the index, everything);
- nibabel: ``nibabel_load_s`` and ``nibabel_rss_mb`` (``nibabel.streamlines.load`` of the same
  file, eagerly, in its own process: its peak includes Python, numpy and nibabel), and
  ``nibabel_anon_mb`` (its peak private memory, as below).
- the packed cache (``touchframe.data.tractogram_cache``): ours runs on an empty cache, so
  ``load_s`` is the first open, conversion included, and ``index_s`` the first build (saved);
  ``first_open_anon_mb`` / ``first_open_file_mb`` are its peak private (``RssAnon``) and
  file-backed (``RssFile``) memory while it loads (``/proc/self/status``, sampled every
  ``SAMPLE_S``). A third fresh process opens the file again, mapped from the entry:
  ``second_open_first_frame_s`` (from the open to the first frame of the sample plus the
  tractogram, drawn and fenced), ``second_open_load_s``, ``second_open_index_s`` (the mapped
  index) and ``second_open_anon_mb`` / ``second_open_file_mb`` (peaks, over all of that).

``baseline_still_ms`` / ``baseline_moving_ms``: the same frames of the sample alone, timed in
the same process as ours (so on the same machine load). Goals (at 10^6 on a 2-core llvmpipe
machine, and issue 24's at 10^7, ``GOALS``): the first open no slower than nibabel's load and under
2 GB private, the index built no slower than our load, peak memory ≤ 2x nibabel's, still
frame ≤ 3x and moving frame ≤ 1.5x the baseline's, the exact query ≤ 100 ms and the moving
one ≤ 16 ms, a second open under 1.5 GB private with its first frame within 5 s (and ≤ 1/4
of nibabel's time and private memory); ``goals`` in the JSON says which hold, the report
prints ok or MISSED for each.

Why separate processes: peak RSS is a high-water mark, so each measurement needs a process of
its own, and one that does not inherit it: Linux keeps ``ru_maxrss`` through fork and exec, so
the file is written by a third child and the parent never holds the points (else both
children would report the parent's peak).
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import shutil
import statistics
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path
from typing import Any

from touchframe.cache_dir import ENV
from touchframe.commands.bench import add_runs_and_json
from touchframe.commands.sizes import DEFAULT_SIZE, add_size_argument
from touchframe.console import UserError, print_json

DEFAULT_STREAMLINES = 100_000
"""Modest on purpose (a minute on 2 cores); the issue's 10^6 is ``--streamlines 1000000``."""
GOALS = {"first_open_over_nibabel": 1.0, "first_open_anon_mb": 2000.0, "index_over_load": 1.0,
         "rss_over_nibabel": 2.0, "still_over_baseline": 3.0, "moving_over_baseline": 1.5,
         "query_ms_median": 100.0, "moving_query_ms_median": 16.0,
         "second_open_anon_mb": 1500.0, "second_open_first_frame_s": 5.0,
         "second_open_over_nibabel_load": 0.25, "second_open_anon_over_nibabel": 0.25}
"""Upper bounds, one per goal of issue 24 (and the older frame and memory goals): the first open,
conversion included, no slower than nibabel's load and under 2 GB private; the exact query (on
release) within 100 ms and the one while the box moves (display prefix) within 16 ms; a
second open under 1.5 GB private with its first frame within 5 s, and (at 3 x 10^6) at most a
quarter of nibabel's load time and private memory."""
SAMPLE_S = 0.02
"""How often the memory sampler reads ``/proc/self/status``."""


def _peak_rss_mb() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0  # Linux: KiB


def _status_mb(status: str = "/proc/self/status") -> dict[str, float]:
    """RssAnon and RssFile of a process now (this one by default), MB (empty where /proc is
    not there, or the process is gone)."""
    out = {}
    try:
        with open(status) as f:
            for line in f:
                key, _, value = line.partition(":")
                if key in ("RssAnon", "RssFile"):
                    out[key] = int(value.split()[0]) / 1024.0
    except OSError:
        pass
    return out


class MemorySampler:
    """Peak RssAnon / RssFile while the block runs: private memory has no high-water mark of
    its own in ``/proc``, so a thread reads the current values every ``SAMPLE_S``. ``pid``: of
    another process (a command run as a user runs it) instead of this one."""

    def __init__(self, pid: int | None = None) -> None:
        self.status = f"/proc/{pid if pid is not None else 'self'}/status"
        self.peak = {"RssAnon": 0.0, "RssFile": 0.0}
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, daemon=True)

    def _sample(self) -> None:
        for key, value in _status_mb(self.status).items():
            self.peak[key] = max(self.peak[key], value)

    def _run(self) -> None:
        while not self._stop.wait(SAMPLE_S):
            self._sample()

    def __enter__(self) -> MemorySampler:
        self._sample()
        self._thread.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self._stop.set()
        self._thread.join()
        self._sample()


def _frames(gl: Any, renderer: Any, scene: Any, bounds: Any, size: tuple[int, int], runs: int
            ) -> tuple[float, float]:
    """(still ms, moving ms) medians of ``scene`` at ``size`` (``fenced_ms``)."""
    from renderers.base import FrameState
    from renderers.view import View
    from touchframe.camera import Camera, Projection
    from touchframe.commands.bench.clocks import fenced_ms
    from touchframe.settings import Settings

    width, height = size
    renderer.prepare(gl, scene)
    gl.targets.resize((width, height), (width, height))
    renderer.resize(width, height)
    projection = Projection(Camera(), bounds.center, bounds.radius, width / height, Settings().fov_deg)
    fbo = gl.targets.framebuffer(renderer.output_targets)
    still = View.from_projection(projection, width, height, state=FrameState())
    moving = View.from_projection(projection, width, height, state=FrameState(moving=True))
    still_ms = fenced_ms(gl.ctx, lambda: renderer.render(still, fbo), runs)
    moving_ms = fenced_ms(gl.ctx, lambda: renderer.render(moving, fbo), runs)
    return still_ms, moving_ms


def measure_ours(path: str, size: tuple[int, int], runs: int) -> dict[str, Any]:
    """Ours, in this process: load, index, query drag, frames (with the baseline's), memory."""
    from dataclasses import replace

    from renderers.base import FiberSet
    from renderers.gl import GLContext, memory_report
    from renderers.illustrative import IllustrativeRenderer
    from touchframe.commands.bench.select import drag_queries, warm_up_index
    from touchframe.commands.scene_inputs import render_scene
    from touchframe.data.from_toml import load_scene
    from touchframe.data.tractogram_files import TractogramFile
    from touchframe.fibers.index import FiberIndex

    spec = load_scene("sample")
    bounds = spec.bounds(include_tractograms=False)
    scene = render_scene(spec, bounds)
    gl = GLContext.create()
    base = IllustrativeRenderer()
    try:
        baseline_still, baseline_moving = _frames(gl, base, scene, bounds, size, runs)
    finally:
        base.release()
    start = time.perf_counter()
    warm_up_index()
    warmup_s = time.perf_counter() - start
    with MemorySampler() as memory:
        start = time.perf_counter()
        tractogram = TractogramFile(path).tractogram
        load_s = time.perf_counter() - start
    start = time.perf_counter()
    index = FiberIndex(tractogram).build()
    index_s = time.perf_counter() - start
    drag, _ = drag_queries(index, 1)
    start = time.perf_counter()
    index.build_all()  # the display prefix's own index, where moving queries use one
    prefix_s = time.perf_counter() - start
    moving_drag, _ = drag_queries(index, 1, moving=True)
    renderer = IllustrativeRenderer()
    big = replace(scene, fibers=(*scene.fibers, FiberSet("whole_brain", tractogram, (0.3, 0.3, 0.3, 1.0))))
    try:
        still, moving = _frames(gl, renderer, big, bounds, size, runs)
        gpu = sum(e.bytes for e in memory_report(gl, renderer)) / 1e6
        sets = renderer.fiber_layer.sets
        drawn = sets[-1].uploaded if sets and sets[-1].display is not None else tractogram.n_streamlines
    finally:
        renderer.release()
    return {"streamlines": tractogram.n_streamlines, "points": tractogram.n_points,
            "file_mb": Path(path).stat().st_size / 1e6, "load_s": load_s, "index_s": index_s,
            "index_warmup_s": warmup_s,
            "index_mb": index.nbytes / 1e6, "query_ms_median": 1e3 * statistics.median(drag),
            "moving_query_ms_median": 1e3 * statistics.median(moving_drag), "prefix_index_s": prefix_s,
            "still_frame_ms": still, "moving_frame_ms": moving, "baseline_still_ms": baseline_still,
            "baseline_moving_ms": baseline_moving, "gpu_mb": gpu, "drawn_streamlines": int(drawn),
            "peak_rss_mb": _peak_rss_mb(), "first_open_anon_mb": memory.peak["RssAnon"],
            "first_open_file_mb": memory.peak["RssFile"]}


def measure_second_open(path: str, size: tuple[int, int]) -> dict[str, Any]:
    """A second open, in this fresh process: mapped from the cache entry ``measure_ours`` wrote,
    to the first frame of the sample plus the tractogram; then the mapped index."""
    from dataclasses import replace

    from renderers.base import FiberSet, FrameState
    from renderers.gl import GLContext
    from renderers.illustrative import IllustrativeRenderer
    from renderers.view import View
    from touchframe.camera import Camera, Projection
    from touchframe.commands.scene_inputs import render_scene
    from touchframe.data.from_toml import load_scene
    from touchframe.data.tractogram_files import TractogramFile
    from touchframe.fibers.index import FiberIndex
    from touchframe.settings import Settings

    with MemorySampler() as memory:
        start = time.perf_counter()
        opened = TractogramFile(path)
        tractogram = opened.tractogram
        load_s = time.perf_counter() - start
        spec = load_scene("sample")
        bounds = spec.bounds(include_tractograms=False)
        scene = render_scene(spec, bounds)
        big = FiberSet("whole_brain", tractogram, (0.3, 0.3, 0.3, 1.0))
        scene = replace(scene, fibers=(*scene.fibers, big))
        gl = GLContext.create()
        renderer = IllustrativeRenderer()
        width, height = size
        renderer.prepare(gl, scene)
        gl.targets.resize((width, height), (width, height))
        renderer.resize(width, height)
        projection = Projection(Camera(), bounds.center, bounds.radius, width / height, Settings().fov_deg)
        renderer.render(View.from_projection(projection, width, height, state=FrameState()),
                        gl.targets.framebuffer(renderer.output_targets))
        gl.ctx.finish()
        first_frame_s = time.perf_counter() - start
        renderer.release()
        start = time.perf_counter()
        index = FiberIndex(tractogram).build()
        index_s = time.perf_counter() - start
    return {"second_open_first_frame_s": first_frame_s, "second_open_load_s": load_s,
            "second_open_index_s": index_s, "second_open_mapped": opened.cache_entry is not None,
            "second_open_index_mapped": not index.grid.point.flags.writeable,
            "second_open_anon_mb": memory.peak["RssAnon"], "second_open_file_mb": memory.peak["RssFile"]}


def measure_nibabel(path: str) -> dict[str, Any]:
    """nibabel's eager load of ``path``, in this process."""
    import nibabel as nib

    with MemorySampler() as memory:
        start = time.perf_counter()
        loaded = nib.streamlines.load(path, lazy_load=False)
        seconds = time.perf_counter() - start
    return {"nibabel_load_s": seconds, "nibabel_streamlines": len(loaded.streamlines),
            "nibabel_rss_mb": _peak_rss_mb(), "nibabel_anon_mb": memory.peak["RssAnon"]}


def write_file(path: str, n: int, seed: int) -> dict[str, Any]:
    """Write the synthetic tractogram of ``n`` streamlines to ``path`` (.tck), in this process."""
    from touchframe.commands.bench.tractogram_synth import synthetic_blocks
    from touchframe.data.tractogram_formats.tck import write_tck_blocks

    start = time.perf_counter()
    write_tck_blocks(path, n, synthetic_blocks(n, seed=seed))  # block by block: 10^7 is 12 GB
    return {"write_s": time.perf_counter() - start}


def _child(call: str, cache: str | None = None) -> dict[str, Any]:
    """Run ``touchframe.commands.bench.scale.<call>`` in a fresh Python (with ``cache`` as its
    cache folder); its last stdout line is JSON."""
    code = f"import json, touchframe.commands.bench.scale as b; print(json.dumps(b.{call}))"
    env = dict(os.environ) if cache is None else {**os.environ, ENV: cache}
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=False, env=env)
    if done.returncode != 0:
        tail = (done.stderr.strip().splitlines() or ["no output"])[-1]
        raise UserError(f"bench scale: a measuring process failed: {tail}")
    return json.loads(done.stdout.strip().splitlines()[-1])


def bench_scale(sizes: list[int], size: tuple[int, int] = DEFAULT_SIZE, runs: int = 5,
                seed: int = 0, folder: str | None = None) -> dict[str, Any]:
    """Every N of ``sizes``: write the .tck, measure ours and nibabel's (see the module)."""
    rows = []
    with tempfile.TemporaryDirectory(prefix="touchframe-scale-", dir=folder) as tmp:
        for n in sizes:
            path = os.path.join(tmp, f"whole_brain_{n}.tck")
            # written by a child too: a process's peak RSS is inherited through fork and exec
            # (getrusage(2)), so a parent that held the points would lend its peak to both
            _child(f"write_file({path!r}, {n}, {seed})")
            cache = os.path.join(tmp, f"cache_{n}")  # empty: ours converts, the second open maps
            ours = _child(f"measure_ours({path!r}, {tuple(size)!r}, {runs})", cache)
            second = _child(f"measure_second_open({path!r}, {tuple(size)!r})", cache)
            theirs = _child(f"measure_nibabel({path!r})")
            os.remove(path)
            shutil.rmtree(cache, ignore_errors=True)
            row = {**ours, **second, **theirs}
            ratios = {"first_open_over_nibabel": row["load_s"] / row["nibabel_load_s"],
                      "first_open_anon_mb": row["first_open_anon_mb"],
                      "index_over_load": row["index_s"] / row["load_s"],
                      "rss_over_nibabel": row["peak_rss_mb"] / row["nibabel_rss_mb"],
                      "still_over_baseline": row["still_frame_ms"] / row["baseline_still_ms"],
                      "moving_over_baseline": row["moving_frame_ms"] / row["baseline_moving_ms"],
                      "query_ms_median": row["query_ms_median"],
                      "moving_query_ms_median": row["moving_query_ms_median"],
                      "second_open_anon_mb": row["second_open_anon_mb"],
                      "second_open_first_frame_s": row["second_open_first_frame_s"],
                      "second_open_over_nibabel_load":
                          row["second_open_first_frame_s"] / row["nibabel_load_s"],
                      "second_open_anon_over_nibabel":
                          row["second_open_anon_mb"] / max(row["nibabel_anon_mb"], 1e-9)}
            row["ratios"] = ratios
            row["goals"] = {k: bool(v <= GOALS[k]) for k, v in ratios.items()}
            rows.append(row)
    return {"size": list(size), "runs": runs, "goals": GOALS, "rows": rows}


def format_report(result: dict[str, Any]) -> str:
    w, h = result["size"]
    lines = [f"bench scale: illustrative frames at {w}x{h}, median of {result['runs']}"]
    for r in result["rows"]:
        ok = {k: "ok" if v else "MISSED" for k, v in r["goals"].items()}
        q = r["ratios"]
        lines += [
            f"N = {r['streamlines']} streamlines, {r['points']} points, {r['file_mb']:.0f} MB .tck",
            f"  load      {r['load_s']:7.2f} s   nibabel {r['nibabel_load_s']:7.2f} s   "
            f"x{q['first_open_over_nibabel']:.2f} ({ok['first_open_over_nibabel']}; conversion included)",
            f"  peak RSS  {r['peak_rss_mb']:7.0f} MB  nibabel {r['nibabel_rss_mb']:7.0f} MB  "
            f"x{q['rss_over_nibabel']:.2f} ({ok['rss_over_nibabel']})",
            f"  index     {r['index_s']:7.2f} s   x{q['index_over_load']:.2f} of our load "
            f"({ok['index_over_load']}), {r['index_mb']:.0f} MB, compiled code loaded in "
            f"{r['index_warmup_s']:.2f} s",
            f"  query     {r['query_ms_median']:7.2f} ms median, exact on release "
            f"({ok['query_ms_median']}), while moving {r['moving_query_ms_median']:.2f} ms "
            f"({ok['moving_query_ms_median']}; display prefix where used, its index "
            f"{r['prefix_index_s']:.2f} s)",
            f"  still     {r['still_frame_ms']:7.1f} ms  baseline {r['baseline_still_ms']:7.1f} ms  "
            f"x{q['still_over_baseline']:.2f} ({ok['still_over_baseline']})",
            f"  moving    {r['moving_frame_ms']:7.1f} ms  baseline {r['baseline_moving_ms']:7.1f} ms  "
            f"x{q['moving_over_baseline']:.2f} ({ok['moving_over_baseline']})",
            f"  GPU       {r['gpu_mb']:7.1f} MB, {r['drawn_streamlines']} streamlines drawn at rest",
            f"  private   first open {r['first_open_anon_mb']:7.0f} MB ({ok['first_open_anon_mb']}; "
            f"file-backed {r['first_open_file_mb']:.0f} MB), nibabel {r['nibabel_anon_mb']:.0f} MB",
            f"  second    first frame {r['second_open_first_frame_s']:6.2f} s "
            f"({ok['second_open_first_frame_s']}; open "
            f"{r['second_open_load_s']:.2f} s, mapped index {r['second_open_index_s']:.2f} s): "
            f"x{q['second_open_over_nibabel_load']:.2f} of nibabel's load "
            f"({ok['second_open_over_nibabel_load']}); private {r['second_open_anon_mb']:.0f} MB "
            f"({ok['second_open_anon_mb']}) x{q['second_open_anon_over_nibabel']:.2f} "
            f"({ok['second_open_anon_over_nibabel']}), "
            f"file-backed {r['second_open_file_mb']:.0f} MB",
        ]
    return "\n".join(lines)


def _sizes(text: str) -> list[int]:
    try:
        sizes = [int(part) for part in text.split(",") if part.strip()]
    except ValueError:
        raise UserError(f"--streamlines takes N[,N...] (integers), got {text!r}") from None
    if not sizes or min(sizes) < 1:
        raise UserError(f"--streamlines takes positive counts, got {text!r}")
    return sizes


def _size(text: str) -> tuple[int, int]:
    try:
        w, h = (int(v) for v in text.lower().split("x"))
    except ValueError:
        raise UserError(f"--size takes WxH in px, got {text!r}") from None
    if w < 1 or h < 1:
        raise UserError(f"--size must be positive, got {text!r}")
    return w, h


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--streamlines", default="100000",
                        help="tractogram sizes N[,N...] (default 100000; the issue's 1000000 takes minutes)")
    add_size_argument(parser, "frame size")
    add_runs_and_json(parser, 5, per="frames per measurement")


def run(args: argparse.Namespace) -> int:
    result = bench_scale(_sizes(args.streamlines), _size(args.size), args.runs)
    if args.json:
        print_json(result)
    else:
        print(format_report(result))
    return 0
