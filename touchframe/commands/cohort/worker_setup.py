"""Preloaded into each worker process of the local cluster (``LocalCluster(preload=[…])``).

Why: a Ctrl-C at the terminal goes to the whole process group, the workers included. Left to
themselves they die mid-task with a traceback each on the user's terminal, and a task finished a
moment earlier is lost. Ignoring SIGINT in the workers leaves the stop to the client: it cancels
the waiting tasks, keeps what finished, and closes the cluster (which ends the workers).
"""

from __future__ import annotations

import signal
import threading
from typing import Any


def dask_setup(worker: Any) -> None:
    """distributed's preload hook: runs in the worker process at start-up."""
    if threading.current_thread() is threading.main_thread():
        signal.signal(signal.SIGINT, signal.SIG_IGN)
