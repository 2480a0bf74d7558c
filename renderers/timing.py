"""Timing: the one hook a renderer offers to measurement (``pass_timer`` / ``pass_scope``) and
the fenced clocks the benches and trades read it with (``fenced_ms``, ``PassClock``, ``pass_medians``).

Contract (both renderers follow it; ``touchframe bench render`` and the trades rely on it):

- a renderer has an attribute ``pass_timer``, ``None`` by default;
- it draws each of its passes inside ``with pass_scope(self, NAME):``, NAME being the pass's
  public name (the bench, its tests and the README quote them: ``gbuffer``, ``ssao``, ...
  for the illustrative renderer, ``surfaces`` / ``translucent`` / ``fibers`` for the shaded one);
- a measurement sets ``pass_timer`` to a callable ``name -> context manager`` (the bench's
  ``PassClock``) and back to ``None`` when done.

Why here and not in the bench: production code (the renderers) must not import the bench,
which brings argument parsing, floors and reports along. This module imports nothing of the
project, so any renderer can use it, and without a timer the hook costs one attribute read.
What a pass is compared to (its floor) is the bench's knowledge, not the renderer's
(``touchframe.commands.bench.render.PASS_FLOORS``).

Clocks: wall time between two ``ctx.finish()`` fences. GL timer queries are not used: on Mesa
llvmpipe a query around a full-screen clear reports ~0.6 us while the fenced clear takes ~0.3 ms
(llvmpipe rasterises at the flush, after the query has ended); see ``touchframe.commands.bench.render``.
"""

from __future__ import annotations

import statistics
import time
from collections import defaultdict
from collections.abc import Callable, Iterator
from contextlib import AbstractContextManager, contextmanager, nullcontext
from dataclasses import dataclass, field
from typing import Any


def pass_scope(renderer: Any, name: str) -> AbstractContextManager[Any]:
    """``with pass_scope(self, "ssao"):`` around a pass: ``renderer.pass_timer(name)`` while a
    measurement has set one, a ``nullcontext`` otherwise (also for objects without the attribute)."""
    timer = getattr(renderer, "pass_timer", None)
    return timer(name) if timer is not None else nullcontext()


def fenced_ms(ctx: Any, fn: Callable[[], Any], runs: int, warmup: int = 1) -> float:
    """Median wall ms of ``fn`` between two ``ctx.finish()``; ``warmup`` runs first (llvmpipe
    compiles a shader variant at its first draw)."""
    for _ in range(warmup):
        fn()
    ctx.finish()
    times = []
    for _ in range(runs):
        ctx.finish()
        start = time.perf_counter()
        fn()
        ctx.finish()
        times.append(1e3 * (time.perf_counter() - start))
    return statistics.median(times)


@dataclass
class PassClock:
    """What ``renderer.pass_timer`` is set to: fenced wall ms per pass name, summed per frame
    (a pass entered twice in one frame adds up). Call ``new_frame()`` before each frame."""

    ctx: Any
    frames: list[dict[str, float]] = field(default_factory=list)

    def new_frame(self) -> None:
        self.frames.append(defaultdict(float))

    @contextmanager
    def __call__(self, name: str) -> Iterator[None]:
        self.ctx.finish()
        start = time.perf_counter()
        try:
            yield
        finally:
            self.ctx.finish()
            self.frames[-1][name] += 1e3 * (time.perf_counter() - start)

    def medians(self, skip: int = 1) -> dict[str, float]:
        """Median ms per pass over the frames after the first ``skip`` (warm-up) ones."""
        frames = self.frames[skip:] or self.frames
        names = list(dict.fromkeys(n for f in frames for n in f))
        return {n: statistics.median(f.get(n, 0.0) for f in frames) for n in names}


def pass_medians(ctx: Any, renderer: Any, frame: Callable[[], Any], runs: int) -> dict[str, float]:
    """Median ms of each of ``renderer``'s passes over ``runs`` calls of ``frame`` (one more
    first, as warm-up), through the hook; ``pass_timer`` is back to ``None`` afterwards."""
    clock = PassClock(ctx)
    renderer.pass_timer = clock
    try:
        for _ in range(runs + 1):
            clock.new_frame()
            frame()
    finally:
        renderer.pass_timer = None
    return clock.medians()
