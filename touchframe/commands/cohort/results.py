"""``DIR/results.json``: every task's record, and what a rerun may skip.

    {"format": "touchframe-batch-results", "version": 1, "manifest": "...", "options": {...},
     "scheduler": "tcp://head:8786", "workers": 100,
     "interrupted": false, "seconds": 12.3, "counts": {"done": 3, "skipped": 0, "failed": 1},
     "tasks": [{"subject": "sub-01", "view": null, "status": "done", "seconds": 1.2,
                "worker": "node17-0", "worker_address": "tcp://node17:40123", "warnings": [],
                "reason": null, "image": "sub-01.png", "key": "…", "columns": {"age": "31"}}, …]}

``scheduler`` is ``local`` (the command's own ``LocalCluster``) or the address of ``--scheduler``'s
scheduler as it reports it. A task's ``worker`` is the worker's name (its address where it has
none) and ``worker_address`` the address of the process that rendered it: a restarted worker
keeps its name and gets a new address. Both are null for a skipped task, for a task lost with
its worker (``failed``) and for one that finished while the cluster closed after Ctrl-C.

Records are in manifest order. ``status`` is ``done`` (rendered now), ``skipped`` (rendered by
an earlier run with the same key, PNG still there) or ``failed`` (``reason``: one line). A run
stopped by Ctrl-C lists the tasks that finished and says ``"interrupted": true``. Written
atomically (``touchframe.atomic``), so a reader never sees half a file.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from touchframe.atomic import atomic_write

FORMAT = "touchframe-batch-results"
VERSION = 1
STATUSES = ("done", "skipped", "failed")


def previous(out: Path) -> dict[tuple[str, str | None], dict[str, Any]]:
    """The records of an earlier run in ``out`` by (subject, view); none when there is no readable file."""
    try:
        data = json.loads((out / "results.json").read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return {}
    if not isinstance(data, dict) or data.get("format") != FORMAT or not isinstance(data.get("tasks"), list):
        return {}
    return {(r.get("subject"), r.get("view")): r for r in data["tasks"] if isinstance(r, dict)}


def skippable(record: dict[str, Any] | None, key: str, image: Path) -> bool:
    """Whether an earlier record already made this picture: finished, same key, PNG present."""
    return (record is not None and record.get("status") in ("done", "skipped")
            and record.get("key") == key and image.is_file())


def counts(records: list[dict[str, Any]]) -> dict[str, int]:
    return {status: sum(r.get("status") == status for r in records) for status in STATUSES}


def write_results(out: Path, records: list[dict[str, Any]], header: dict[str, Any]) -> Path:
    """Write ``results.json`` (atomically) with ``header``'s fields and the records."""
    data = {"format": FORMAT, "version": VERSION, **header, "counts": counts(records), "tasks": records}
    return atomic_write(out / "results.json", (json.dumps(data, indent=1) + "\n").encode())
