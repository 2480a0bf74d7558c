"""The cores, for the compiled loops that release the GIL (``grid_build``, ``grid_query``): how
many threads a piece of work gets, an even split of it, and running the parts.

Why plain threads: numba's own parallel layer (``prange``) needs a threading layer that is not
safe to enter from two Python threads at once, and the explorer builds and queries on
background threads. Threads that each call a ``nogil`` function run on the cores as they are.
"""

from __future__ import annotations

import itertools
import os
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor

import numpy as np

MAX_THREADS = 4


def threads(work: int, threshold: int) -> int:
    """One thread below ``threshold`` (a thread's start would cost more than it saves), else one
    per core, at most ``MAX_THREADS``."""
    if work < threshold:
        return 1
    return max(1, min(MAX_THREADS, os.cpu_count() or 1))


def even_slices(done: np.ndarray, parts: int) -> list[tuple[int, int]]:
    """[a, b) slices of the items whose cumulative work is ``done`` (non-decreasing), ``parts``
    of about the same work, whole items each; empty slices are dropped."""
    n = len(done)
    if parts <= 1 or n < 2:
        return [(0, n)]
    cuts = np.searchsorted(done, np.linspace(0, done[-1], parts + 1)[1:-1], side="right")
    bounds = [0, *cuts.tolist(), n]
    return [(a, b) for a, b in itertools.pairwise(bounds) if b > a]


def run(job: Callable[[int], None], n: int, name: str) -> None:
    """``job(0) … job(n - 1)``, on ``n`` threads when n > 1 (exceptions re-raised here)."""
    if n == 1:
        job(0)
        return
    with ThreadPoolExecutor(max_workers=n, thread_name_prefix=name) as pool:
        for future in [pool.submit(job, t) for t in range(n)]:
            future.result()
