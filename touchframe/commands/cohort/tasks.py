"""Subject × view into tasks, what a task's picture depends on, and the function a worker runs.

A task is plain data (a ``RenderRequest`` and names), pickled to whichever worker takes it. Its
``key`` is a hash of everything the picture depends on: each input file's path, size and
modification time (every file under a folder; the files a scene TOML names, besides the TOML's
own bytes), the render options, and the touchframe version. A rerun skips a task whose key is
the one a finished record holds and whose PNG is still there, and redoes the others, so an edited
subject (a new tractogram, a fixed NIfTI) or a changed option renders again, and nothing else.

``run_task`` never raises for a bad subject: a missing file, a corrupt NIfTI or a renderer's
refusal becomes a ``failed`` record with its one-line reason, so one subject fails alone.
"""

from __future__ import annotations

import hashlib
import json
import os
import socket
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from touchframe.commands.cohort.manifest import SAMPLE, Subject
from touchframe.commands.render_job import RenderRequest
from touchframe.commands.sizes import DEFAULT_SIZE
from touchframe.data.scene_args import SceneRequest


@dataclass(frozen=True)
class Options:
    """The batch's render options, the same for every task (the command line's flags)."""

    size: tuple[int, int] = DEFAULT_SIZE
    ssaa: int = 2
    dpi: float = 300.0
    bw: bool = False
    renderer: str | None = None
    camera: str | None = None
    replay: str | None = None
    views: tuple[str | None, ...] = (None,)
    """``--view`` names in order; ``(None,)``: one picture per subject, each scene's own start view."""
    style: tuple[tuple[str, str], ...] = ()
    """``--fibers`` / ``--clip``: every subject's ``[style]`` keys (``SceneRequest.style``)."""


@dataclass(frozen=True)
class Task:
    """One picture: ``subject`` in ``view``, written to ``request.out``."""

    subject: str
    view: str | None
    request: RenderRequest
    key: str
    columns: dict[str, str] = field(default_factory=dict)

    @property
    def name(self) -> str:
        """The image's file stem: ``<subject>`` or ``<subject>_<view>``."""
        return self.subject if self.view is None else f"{self.subject}_{self.view}"


def _stat(path: Path) -> list[Any]:
    try:
        st = path.stat()
    except OSError:
        return [str(path), None]
    return [str(path), st.st_size, st.st_mtime_ns]


def _files(item: str) -> list[Any]:
    """The fingerprint entries of one scene item: a file, every file under a folder, or a TOML's
    bytes and the files its scene names."""
    if item == SAMPLE:
        return [SAMPLE]
    path = Path(item)
    if path.is_dir():
        return [_stat(p) for p in sorted(path.rglob("*")) if p.is_file()]
    entries = [_stat(path)]
    if path.suffix.lower() == ".toml" and path.is_file():
        entries.append(hashlib.sha256(path.read_bytes()).hexdigest())
        try:
            from touchframe.data.from_toml import load_scene

            spec = load_scene(item)
            named = [p for _, _, p in spec.volume_entries() + spec.surface_entries()]
            named += [t.path for t in spec.tractograms]
            entries += [_stat(Path(p)) for p in sorted(set(map(str, named)))]
        except Exception:  # a broken TOML fails in its task, with its reason
            pass
    return entries


def fingerprint(subject: Subject, view: str | None, options: Options) -> str:
    """The key of one task (hex): inputs' paths, sizes and mtimes, the options, the version."""
    from touchframe import __version__

    extra = [_stat(Path(p)) for p in (options.camera, options.replay) if p]
    what = {
        "version": __version__,
        "items": [_files(i) for i in subject.items],
        "labels": [_files(i) for i in subject.labels],
        "camera": extra,
        "options": [list(options.size), options.ssaa, options.dpi, options.bw,
                    options.renderer, options.camera, options.replay, view,
                    *([dict(options.style)] if options.style else [])],
    }
    return hashlib.sha256(json.dumps(what, sort_keys=True).encode()).hexdigest()[:32]


def make_tasks(subjects: list[Subject], options: Options, out: Path) -> list[Task]:
    """One task per subject × view, in manifest order (views within a subject)."""
    tasks = []
    for subject in subjects:
        for view in options.views:
            scene = SceneRequest(subject.items, subject.labels, view, options.style)
            name = subject.id if view is None else f"{subject.id}_{view}"
            request = RenderRequest(out=out / f"{name}.png", scene=scene, size=options.size,
                                    ssaa=options.ssaa, dpi=options.dpi, bw=options.bw,
                                    renderer=options.renderer, camera=options.camera, replay=options.replay)
            tasks.append(Task(subject.id, view, request, fingerprint(subject, view, options),
                              dict(subject.columns)))
    return tasks


def _worker() -> tuple[str, str | None]:
    """(name, address) of the Dask worker running this task; outside one, (host:pid, None).

    Both, because neither alone answers "which one": a name is what the user gave (``dask worker
    --name``) and survives a restart, the address is the process (a nanny's restarted worker has
    the old name at a new address) and is what the dashboard and the scheduler's logs show."""
    try:
        from distributed import get_worker

        worker = get_worker()
        return (str(worker.name) if worker.name is not None else worker.address), worker.address
    except (ImportError, ValueError):
        return f"{socket.gethostname()}:{os.getpid()}", None


def reason_of(exc: BaseException) -> str:
    """One line for a failure: the message of a user-facing error, else the type and the message."""
    from touchframe.console import UserError

    text = str(exc).strip()
    if not isinstance(exc, UserError | OSError):
        text = f"{type(exc).__name__}: {text}" if text else type(exc).__name__
    return (text.splitlines() or [type(exc).__name__])[0]


def run_task(task: Task) -> dict[str, Any]:
    """Render ``task`` in this (worker) process and return its record; a failure is a record too."""
    from touchframe.commands.render_job import render

    started = time.perf_counter()
    lines: list[str] = []
    name, address = _worker()
    record: dict[str, Any] = {"subject": task.subject, "view": task.view, "image": task.request.out.name,
                              "key": task.key, "worker": name, "worker_address": address}
    try:
        result = render(task.request, report=lines.append)
    except Exception as exc:  # one subject fails alone, with its reason
        record.update(status="failed", reason=reason_of(exc), warnings=[],
                      seconds=round(time.perf_counter() - started, 3))
        return record
    record.update(status="done", reason=None, warnings=list(result.warnings), notes=list(result.notes),
                  seconds=round(time.perf_counter() - started, 3), render_seconds=round(result.seconds, 3))
    return record
