"""``touchframe batch``: a cohort manifest into one picture per subject × view, on Dask.

    touchframe batch MANIFEST --out DIR [--scheduler ADDRESS] [--workers N] [--view NAME …]
                     [--camera FILE.json | --replay LOG.jsonl] [--size WxH] [--ssaa N] [--dpi N]
                     [--bw] [--renderer NAME] [--pattern TEXT] [--verbose]

Writes ``DIR/<subject>[_<view>].png`` (each the picture ``touchframe render`` makes of that
scene with the same flags), ``DIR/results.json`` and ``DIR/index.html``. Exit status: 0 when
every task is done or skipped, 1 when any failed, 2 for a usage error (a bad manifest or
flag: one line, before any cluster starts), 130 after Ctrl-C.

``add_arguments`` imports the standard library only (``touchframe.commands.main`` builds its parser
from it); ``run`` imports Dask and the renderers when the command runs.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path
from typing import Any

from touchframe.commands.render import add_picture_arguments
from touchframe.commands.sizes import parse_size
from touchframe.console import UserError
from touchframe.style_names import OVERRIDES
from touchframe.view_names import VIEWS


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """The ``batch`` flags (the render ones mean what they mean for ``touchframe render``)."""
    parser.add_argument("manifest", metavar="MANIFEST",
                        help="CSV with a header and the columns subject and scene (a scene as render "
                             "takes it; paths relative to the manifest), or a participants.tsv "
                             "with --pattern")
    parser.add_argument("--out", required=True, help="folder for the PNGs, results.json and index.html")
    parser.add_argument("--scheduler", default=None,
                        help="address of a running Dask scheduler (tcp://host:8786); "
                             "default: a local cluster started and closed by the command")
    parser.add_argument("--workers", type=int, default=None,
                        help="worker processes of the local cluster (default: the CPU count)")
    parser.add_argument("--view", action="append", choices=VIEWS, default=None,
                        help="one picture per subject from this view, framed to fit (repeat for more; "
                             "files are named <subject>_<view>.png)")
    cam = parser.add_mutually_exclusive_group()
    cam.add_argument("--camera", default=None, help="camera JSON (replay --final) for every subject")
    cam.add_argument("--replay", default=None, help="touch log whose final camera every subject gets")
    add_picture_arguments(parser, "the PNGs")
    for key, values in OVERRIDES.items():
        parser.add_argument(f"--{key}", choices=values, default=None,
                            help=f"every subject's [style] {key} (as render's --{key})")
    parser.add_argument("--pattern", default=None,
                        help="for a participants.tsv: the scene of each row, with {subject} for its label "
                             "(the id without 'sub-', as in BIDS paths), e.g. "
                             "'sub-{subject}/anat/sub-{subject}_T1w.nii.gz sub-{subject}/dwi/af.trk'")
    parser.add_argument("--verbose", action="store_true", help="show distributed's own log lines")


def _stderr(line: str) -> None:
    print(line, file=sys.stderr, flush=True)


def options_of(args: argparse.Namespace):
    """The batch's ``Options`` from the flags, checked (a usage error is one line)."""
    from touchframe.commands.cohort.tasks import Options
    from touchframe.commands.render_job import RenderRequest

    size = parse_size(args.size)
    camera = str(Path(args.camera).resolve()) if args.camera else None
    replay = str(Path(args.replay).resolve()) if args.replay else None
    for flag, path in (("--camera", camera), ("--replay", replay)):
        if path and not Path(path).is_file():
            raise UserError(f"{flag} {path}: no such file")
    problem = RenderRequest(out=Path("x.png"), size=size, ssaa=args.ssaa, dpi=args.dpi).problem()
    if problem:
        raise UserError(problem)
    if args.renderer is not None:
        from renderers.registry import available

        if args.renderer not in available():  # one line now, not one failure per subject later
            raise UserError(f"--renderer {args.renderer!r}: unknown (known: {', '.join(available())})")
    views = tuple(dict.fromkeys(args.view)) if args.view else (None,)
    style = tuple((key, getattr(args, key)) for key in OVERRIDES if getattr(args, key, None) is not None)
    return Options(size, args.ssaa, args.dpi, args.bw, args.renderer, camera, replay, views, style)


def scheduler_address(client: Any, given: str | None) -> str:
    """What ``results.json`` says ran the tasks: ``local`` for the command's own cluster, else the
    scheduler's address as the scheduler gives it (``tcp://host:port``, whatever form ``--scheduler``
    had: ``host:8786``, a hostname), so two results files of one cluster compare equal."""
    if given is None:
        return "local"
    try:
        return str(client.scheduler.address)
    except Exception:  # only a record of where it ran
        return given


def _header(args: argparse.Namespace, options: Any, started: float, seconds: float,
            interrupted: bool, workers: int, scheduler: str) -> dict[str, Any]:
    from touchframe import __version__

    return {"touchframe": __version__, "manifest": str(Path(args.manifest).resolve()),
            "scheduler": scheduler, "workers": workers,
            "options": {"size": list(options.size), "ssaa": options.ssaa, "dpi": options.dpi,
                        "bw": options.bw, "renderer": options.renderer or "illustrative",
                        "camera": options.camera, "replay": options.replay, "views": list(options.views),
                        **dict(options.style)},
            "started": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime(started)),
            "seconds": round(seconds, 3), "interrupted": interrupted}


def run(args: argparse.Namespace) -> int:
    from touchframe.atomic import check_out_dir
    from touchframe.commands.cohort.cluster import dashboard_link, open_client, worker_count
    from touchframe.commands.cohort.manifest import read_manifest
    from touchframe.commands.cohort.results import counts, previous, write_results
    from touchframe.commands.cohort.run import plan, remove_leftovers, run_tasks
    from touchframe.commands.cohort.sheet import write_sheet
    from touchframe.commands.cohort.tasks import make_tasks
    from touchframe.progress import TerminalBar

    options = options_of(args)
    workers = args.workers if args.workers is not None else (os.cpu_count() or 1)
    if workers < 1:
        raise UserError(f"--workers must be at least 1, got {workers}")
    out = Path(args.out).resolve()
    problem = check_out_dir(out)
    if problem:
        raise UserError(problem)
    subjects = read_manifest(Path(args.manifest), args.pattern)
    out.mkdir(parents=True, exist_ok=True)
    tasks = make_tasks(subjects, options, out)
    remove_leftovers(tasks)
    skipped, todo = plan(tasks, previous(out))
    started = time.time()
    since_ns = time.time_ns() - 2_000_000_000  # file systems' mtime granularity, with a margin
    title = f"{Path(args.manifest).name}: {len(subjects)} subjects"

    where = args.scheduler or "local"

    def save(records: list[dict[str, Any]], seconds: float, interrupted: bool, used: int) -> None:
        write_results(out, records, _header(args, options, started, seconds, interrupted, used, where))
        write_sheet(out, records, title)

    if not todo:
        records = [skipped[i] for i in sorted(skipped)]
        save(records, 0.0, False, 0)
        print(f"batch: all {len(tasks)} pictures already made with the same inputs and options "
              f"(skipped); {out / 'index.html'}")
        return 0
    local = args.scheduler is None
    if not local and args.workers is not None:
        _stderr(f"batch: --workers is for the local cluster; the tasks use {args.scheduler}'s workers")
    with open_client(args.scheduler, min(workers, len(todo)), args.verbose) as client:
        used = worker_count(client)
        where = scheduler_address(client, args.scheduler)
        link = dashboard_link(client, local)
        _stderr(f"batch: {len(todo)} task{'s' * (len(todo) != 1)} on {used} worker{'s' * (used != 1)} "
                f"({'local cluster' if local else args.scheduler})"
                + (f", dashboard {link}" if link else ""))
        # the bar on a terminal only; the line per finished task on stderr always (cluster logs read it)
        with TerminalBar("batch", total=len(todo), unit="tasks") as bar:
            outcome = run_tasks(client, todo, skipped, len(tasks), bar.line,
                                lambda records: save(records, time.time() - started, False, used), bar)
        save(outcome.records, outcome.seconds, outcome.interrupted, used)
    if local:
        remove_leftovers(tasks)  # the workers are gone: a temp file left now is a killed write
        if outcome.interrupted and outcome.add_late(todo, since_ns):
            save(outcome.records, outcome.seconds, True, used)
    n = counts(outcome.records)
    rate = outcome.rendered / outcome.seconds * 60.0 if outcome.seconds > 0 else 0.0
    print(f"batch: {n['done']} done, {n['skipped']} skipped, {n['failed']} failed"
          + (f", {len(tasks) - len(outcome.records)} not run (interrupted)" if outcome.interrupted else "")
          + f" in {outcome.seconds:.1f} s ({rate:.1f} pictures/min); {out / 'index.html'}")
    if outcome.interrupted:
        return 130
    return 1 if n["failed"] else 0
