"""The Dask client a batch runs on: a ``LocalCluster`` it starts and closes, or an existing scheduler.

Local (the default, nothing to install or start first): ``workers`` processes of one thread
each, so every task renders in a process of its own with its own EGL context (a GL context is
per process and per thread; processes are spawned, never forked, so none inherits one). On
Mesa's llvmpipe (no GPU) each worker's rasterizer gets its share of the cores (``LP_NUM_THREADS``,
unless set already), so N workers do not fight over the same cores N times over. The
scheduler listens on the loopback only; the dashboard link is printed where ``bokeh`` is installed.

Remote (``--scheduler tcp://host:8786``): the tasks go to that cluster's workers, which need
touchframe installed and the manifest's files and the output folder at the same paths (a
shared file system). distributed's log lines stay off the terminal unless ``verbose``.
"""

from __future__ import annotations

import contextlib
import importlib.util
import logging
import os
from collections.abc import Iterator
from typing import Any

from touchframe.console import UserError

CONNECT_TIMEOUT_S = 20.0
_LOGGERS = ("distributed", "tornado", "bokeh")


def quiet(verbose: bool) -> None:
    """Keep distributed's own lines (start-up, shutdown, a worker's heartbeat failing while the
    cluster closes, with its traceback) off stderr: whatever happens to a task comes back in its
    record and its progress line; ``--verbose`` shows them all."""
    for name in _LOGGERS:
        logging.getLogger(name).setLevel(logging.INFO if verbose else logging.CRITICAL)


def _local_env(workers: int) -> dict[str, str]:
    if "LP_NUM_THREADS" in os.environ:
        return {}
    share = max(1, (os.cpu_count() or 1) // workers)
    return {"LP_NUM_THREADS": str(share)}


@contextlib.contextmanager
def open_client(scheduler: str | None, workers: int, verbose: bool = False) -> Iterator[Any]:
    """A ``distributed.Client``: to ``scheduler``, or to a new ``LocalCluster`` of ``workers``
    single-threaded processes that is closed on the way out (Ctrl-C included)."""
    quiet(verbose)
    from distributed import Client, LocalCluster

    level = logging.INFO if verbose else logging.CRITICAL
    if scheduler:
        try:
            client = Client(scheduler, timeout=f"{CONNECT_TIMEOUT_S}s")
        except (OSError, TimeoutError, ValueError) as exc:
            raise UserError(f"--scheduler {scheduler}: cannot reach the scheduler: "
                            f"{str(exc).splitlines()[0] if str(exc) else type(exc).__name__}") from None
        try:
            yield client
        finally:
            client.close()
        return
    # the scheduler's HTTP server (health, metrics; the dashboard where bokeh is installed) on a free
    # loopback port, so two batches on one machine never collide on 8787
    cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, host="127.0.0.1",
                           dashboard_address="127.0.0.1:0", silence_logs=level, env=_local_env(workers),
                           # Ctrl-C is the client's to handle
                           preload=["touchframe.commands.cohort.worker_setup"])
    try:
        client = Client(cluster)
        try:
            yield client
        finally:
            client.close()
    finally:
        cluster.close()


def dashboard_link(client: Any, local: bool) -> str | None:
    """The dashboard's address, where the scheduler serves one (a local one needs bokeh here;
    a remote scheduler's HTTP server is taken at its word)."""
    if local and importlib.util.find_spec("bokeh") is None:
        return None
    try:
        services = client.scheduler_info().get("services", {})
    except Exception:  # only a hint for the user
        return None
    return client.dashboard_link if "dashboard" in services else None


def worker_count(client: Any) -> int:
    try:
        return len(client.scheduler_info().get("workers", {}))
    except Exception:
        return 0
