"""``touchframe bench batch``: subjects per minute on a local Dask cluster, per worker count.

    touchframe bench batch [--subjects N] [--workers 1,2,…] [--size WxH] [--ssaa N] [--json]

For each worker count, in one run: a ``LocalCluster`` is started (timed: ``startup_s``), each
worker renders one warm-up picture (its imports and first GL context, not counted), then the
N subjects (the sample's ventricles with one of its three bundles each, as a cohort would
differ) are rendered as ``touchframe batch`` renders them (``tasks.run_task``). Reported:

- subjects/min, and the scaling efficiency against one worker *in the same run*
  (rate(w) / (w · rate(1))): on a machine with fewer cores than workers it falls, because
  llvmpipe already renders on every core;
- the render time per task (inside the worker) and the time per task that is not rendering:
  the scheduler's round trip of a task that does nothing (``noop_ms``, 200 of them), and the
  workers' idle share of the wall time (``overhead_ms``: (wall · workers − Σ task s) / N);
- a model on paper of a cohort of 2 000 subjects on 100 workers, from the measured one-worker
  task time and overheads: ``startup + 2000 · noop + ceil(2000 / 100) · task`` (the scheduler
  hands out tasks one after the other; the workers render 20 rounds in parallel; the two overlap
  in a real run, so their sum is an upper estimate).

Worker counts above the machine's cores measure contention, not scaling: on Mesa's llvmpipe
every worker rasterizes on the CPU (``cluster`` gives each ``LP_NUM_THREADS`` = cores / workers).
"""

from __future__ import annotations

import argparse
import math
import statistics
import tempfile
import time
from pathlib import Path
from typing import Any

from touchframe.console import UserError, print_json

BUNDLES = ("af_l.trk", "cst_r.trk", "cc_forceps_major.tck")
NOOPS = 200
MODEL = (2000, 100)
"""(subjects, workers) of the cohort modelled on paper."""


def _noop(i: int) -> int:
    return i


def _worker_counts(text: str) -> list[int]:
    try:
        counts = [int(part) for part in text.split(",") if part.strip()]
    except ValueError:
        counts = []
    if not counts or min(counts) < 1:
        raise UserError(f"--workers must be worker counts like 1,2,4, got {text!r}")
    return sorted(dict.fromkeys(counts))


def _cohort(n: int, root: Path, size: tuple[int, int], ssaa: int):
    from touchframe.commands.cohort.manifest import Subject
    from touchframe.commands.cohort.tasks import Options, make_tasks
    from touchframe.data.from_toml import sample_path

    sample = sample_path().parent
    subjects = [Subject(f"sub-{i:04d}", (str(sample / "ventricles.nii.gz"), str(sample / BUNDLES[i % 3])))
                for i in range(n)]
    return make_tasks(subjects, Options(size=size, ssaa=ssaa), root)


def measure(workers: int, tasks: list, warmup: list) -> dict[str, Any]:
    """One worker count: start-up, warm-up, the timed cohort, the no-op round trips."""
    from distributed import wait

    from touchframe.commands.cohort.cluster import open_client
    from touchframe.commands.cohort.tasks import run_task

    started = time.perf_counter()
    with open_client(None, workers) as client:
        client.wait_for_workers(workers, timeout=120)
        startup = time.perf_counter() - started
        wait(client.map(run_task, warmup[:workers], pure=False))
        t0 = time.perf_counter()
        records = client.gather(client.map(run_task, tasks, pure=False))
        wall = time.perf_counter() - t0
        t0 = time.perf_counter()
        client.gather(client.map(_noop, range(NOOPS), pure=False))
        noop = (time.perf_counter() - t0) / NOOPS
    failed = [r["reason"] for r in records if r["status"] != "done"]
    if failed:
        raise UserError(f"bench batch: a task failed: {failed[0]}")
    busy = sum(r["seconds"] for r in records)
    n = len(tasks)
    return {"workers": workers, "subjects": n, "startup_s": round(startup, 3), "wall_s": round(wall, 3),
            "subjects_per_min": round(n / wall * 60.0, 2),
            "task_s_mean": round(busy / n, 4),
            "task_s_median": round(statistics.median(r["seconds"] for r in records), 4),
            "noop_ms": round(noop * 1e3, 3),
            "overhead_ms": round(max(0.0, wall * workers - busy) / n * 1e3, 2)}


def model(one: dict[str, Any], subjects: int, workers: int) -> dict[str, Any]:
    """The cohort on paper: start-up + the scheduler's hand-out + the rounds of rendering."""
    rounds = math.ceil(subjects / workers)
    task_s = one["task_s_mean"] + one["overhead_ms"] / 1e3
    seconds = one["startup_s"] + subjects * one["noop_ms"] / 1e3 + rounds * task_s
    serial = subjects * task_s
    return {"subjects": subjects, "workers": workers, "rounds": rounds, "task_s": round(task_s, 4),
            "seconds": round(seconds, 1), "minutes": round(seconds / 60.0, 2),
            "one_worker_minutes": round(serial / 60.0, 1),
            "assumes": "each worker as fast as this machine's one-worker run (its own cores or GPU), "
                       "inputs on a shared file system, no queue wait for the cluster's nodes"}


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--subjects", type=int, default=8, help="subjects per worker count (default 8)")
    parser.add_argument("--workers", default="1,2", help="worker counts, comma-separated (default 1,2)")
    parser.add_argument("--size", default="440x360", help="image size in px, WxH (default 440x360)")
    parser.add_argument("--ssaa", type=int, default=1, help="supersampling factor (default 1)")
    parser.add_argument("--json", action="store_true", help="print one JSON object")


def run(args: argparse.Namespace) -> int:
    from touchframe.commands.sizes import parse_size

    counts = _worker_counts(args.workers)
    if args.subjects < 1:
        raise UserError(f"--subjects must be at least 1, got {args.subjects}")
    size = parse_size(args.size)
    runs = []
    with tempfile.TemporaryDirectory(prefix="touchframe-bench-batch-") as scratch:
        root = Path(scratch)
        (root / "warm").mkdir()
        tasks = _cohort(args.subjects, root, size, args.ssaa)
        warmup = _cohort(max(counts), root / "warm", size, args.ssaa)
        for workers in counts:
            runs.append(measure(workers, tasks, warmup))
    base = next((r for r in runs if r["workers"] == 1), None)
    for r in runs:
        r["efficiency"] = (round(r["subjects_per_min"] / (r["workers"] * base["subjects_per_min"]), 3)
                           if base else None)
    report = {"size": list(size), "ssaa": args.ssaa, "runs": runs,
              "model": model(base or runs[0], *MODEL) if runs else None}
    if args.json:
        print_json(report)
        return 0
    print(f"touchframe bench batch: {args.subjects} subjects (sample ventricles + one bundle each), "
          f"{size[0]}x{size[1]} ssaa {args.ssaa}, local cluster")
    print(f"  {'workers':>7} {'start s':>8} {'subj/min':>9} {'effic.':>7} {'task s':>7} "
          f"{'noop ms':>8} {'idle ms':>8}")
    for r in runs:
        eff = f"{r['efficiency']:.2f}" if r["efficiency"] is not None else "-"
        print(f"  {r['workers']:>7} {r['startup_s']:>8.2f} {r['subjects_per_min']:>9.1f} {eff:>7} "
              f"{r['task_s_mean']:>7.3f} {r['noop_ms']:>8.2f} {r['overhead_ms']:>8.1f}")
    m = report["model"]
    print(f"  model: {m['subjects']} subjects on {m['workers']} workers = startup + {m['subjects']} x noop + "
          f"{m['rounds']} rounds x {m['task_s']:.3f} s = {m['seconds']:.0f} s ({m['minutes']:.1f} min; "
          f"one worker: {m['one_worker_minutes']:.0f} min)")
    return 0
