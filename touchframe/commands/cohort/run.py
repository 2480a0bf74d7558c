"""Submit a batch's tasks to a Dask client, follow them to the end, and stop cleanly when asked.

The client side of ``touchframe batch``: tasks an earlier run already made are skipped here
(``results.skippable``) and never reach the cluster; the others are submitted at once (the
scheduler hands them to free workers, so a slow subject holds one worker, not the queue) and
collected as they finish, one progress line each. A worker that dies (a crash in a driver, the
memory limit) is retried by the scheduler on another; a task that kills workers again and again
comes back as ``KilledWorker`` and is recorded as failed like any bad subject.

Ctrl-C: the waiting tasks are cancelled, what finished is kept (each PNG was written whole by
its worker, ``touchframe.atomic``), ``results.json`` says ``"interrupted": true``, and the caller
closes the cluster on its way out.
"""

from __future__ import annotations

import contextlib
import secrets
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from touchframe.commands.cohort.results import skippable
from touchframe.commands.cohort.tasks import Task, reason_of, run_task

CHECKPOINT_S = 2.0
"""``results.json`` is rewritten at most this often while tasks finish (and at the end)."""


@dataclass
class Outcome:
    done: dict[int, dict[str, Any]]
    """The record of each finished task (done, skipped, failed) by its index in the manifest's order."""
    interrupted: bool
    seconds: float
    rendered: int
    """Tasks that went to the cluster and came back (done or failed)."""

    @property
    def records(self) -> list[dict[str, Any]]:
        return [self.done[i] for i in sorted(self.done)]

    def add_late(self, todo: list[tuple[int, Task]], since_ns: int) -> int:
        """After Ctrl-C and the cluster's close: a task that was running then finished its picture
        while the workers shut down (whole: written by rename). Record it done, so a rerun skips
        it; the number added."""
        added = 0
        for index, task in todo:
            out = task.request.out
            if index not in self.done and out.is_file() and out.stat().st_mtime_ns >= since_ns:
                self.done[index] = {
                    "subject": task.subject, "view": task.view, "image": out.name, "key": task.key,
                    "worker": None, "worker_address": None, "status": "done", "reason": None, "warnings": [],
                    "seconds": None,
                    "notes": ["finished while the cluster closed after Ctrl-C"], "columns": task.columns}
                added += 1
        return added


def _skipped(task: Task, old: dict[str, Any]) -> dict[str, Any]:
    return {"subject": task.subject, "view": task.view, "status": "skipped", "seconds": 0.0,
            "worker": None, "worker_address": None,
            "warnings": old.get("warnings", []), "reason": None, "image": task.request.out.name,
            "key": task.key, "columns": task.columns}


def remove_leftovers(tasks: list[Task]) -> None:
    """Temp files a killed worker left mid-write (``.<name>.png.*.tmp``): never a picture."""
    for task in tasks:
        out = task.request.out
        for tmp in out.parent.glob(f".{out.name}.*.tmp"):
            tmp.unlink(missing_ok=True)


def collect(future: Any, task: Task) -> dict[str, Any]:
    """The record of a finished future: the worker's, or a failure when the task was lost."""
    try:
        record = future.result()
    except Exception as exc:  # a dead worker, a lost task: this subject fails
        record = {"subject": task.subject, "view": task.view, "image": task.request.out.name,
                  "key": task.key, "worker": None, "worker_address": None, "status": "failed", "warnings": [],
                  "seconds": None, "reason": f"task lost: {reason_of(exc)}"}
    record["columns"] = task.columns
    return record


def plan(tasks: list[Task], earlier: dict[tuple[str, str | None], dict[str, Any]]
         ) -> tuple[dict[int, dict[str, Any]], list[tuple[int, Task]]]:
    """(skipped records by task index, the (index, task) pairs to render): before any cluster
    starts, so a rerun with nothing to do starts none."""
    skipped: dict[int, dict[str, Any]] = {}
    todo: list[tuple[int, Task]] = []
    for i, task in enumerate(tasks):
        old = earlier.get((task.subject, task.view))
        if skippable(old, task.key, task.request.out):
            skipped[i] = _skipped(task, old)
        else:
            todo.append((i, task))
    return skipped, todo


def run_tasks(client: Any, todo: list[tuple[int, Task]], skipped: dict[int, dict[str, Any]], total: int,
              say: Callable[[str], None], checkpoint: Callable[[list[dict[str, Any]]], None],
              progress: Callable[[float], None] | None = None) -> Outcome:
    """Run the ``todo`` tasks on ``client``'s cluster (``skipped``: the records of the others);
    ``say`` gets the progress lines, ``checkpoint`` the records so far (for results.json) every
    ``CHECKPOINT_S``, ``progress`` the fraction of ``todo`` finished (the terminal bar)."""
    from distributed import as_completed

    started = time.perf_counter()
    done = dict(skipped)

    def records() -> list[dict[str, Any]]:
        return [done[i] for i in sorted(done)]

    futures: dict[Any, tuple[int, Task]] = {}
    failed = rendered = 0
    last = time.perf_counter()
    interrupted = False
    try:
        for index, task in todo:
            future = client.submit(run_task, task, key=f"render-{task.name}-{secrets.token_hex(4)}",
                                   pure=False)
            futures[future] = index, task
        for future in as_completed(list(futures)):
            index, task = futures[future]
            record = collect(future, task)
            done[index] = record
            rendered += 1
            failed += record["status"] == "failed"
            elapsed = time.perf_counter() - started
            rate = rendered / elapsed * 60.0 if elapsed > 0 else 0.0
            what = (f"failed: {record['reason']}" if record["status"] == "failed"
                    else f"{record['seconds']:.1f} s on {record['worker']}")
            say(f"[{len(done)}/{total}] {failed} failed, {rate:.1f}/min  {task.name}: {what}")
            if progress is not None:
                progress(rendered / len(todo))
            if time.perf_counter() - last >= CHECKPOINT_S:
                checkpoint(records())
                last = time.perf_counter()
    except KeyboardInterrupt:
        interrupted = True
        for future, (index, task) in futures.items():  # finished, not yet collected: keep them
            if index not in done and future.status == "finished":
                done[index] = collect(future, task)
                rendered += 1
        pending = [f for f in futures if not f.done()]
        say(f"batch: interrupted: cancelling {len(pending)} task{'s' * (len(pending) != 1)}")
        with contextlib.suppress(Exception):  # the cluster is closed next anyway
            client.cancel(pending)
    return Outcome(done, interrupted, time.perf_counter() - started, rendered)
