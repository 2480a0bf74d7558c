"""The fenced clocks the benches and trades time GL work with (``fenced_ms``, ``PassClock``,
``pass_medians``).

Why here and not in ``renderers``: a renderer offers only the hook (``observer``, with each pass
drawn inside ``observer.span(pass_stage(NAME))``, ``touchframe.instrument``); how a pass is
clocked and summarised is a measurement's business, and production code carries none of it.
Pass names are the renderers' public ones (the bench, its tests and the README quote them:
``gbuffer``, ``ssao``, ... for the illustrative renderer, ``surfaces`` / ``translucent`` /
``fibers`` for the shaded one). What a pass is compared to (its floor) is the bench's knowledge
too (``touchframe.commands.bench.render.PASS_FLOORS``).

Clocks: wall time between two ``ctx.finish()`` fences. GL timer queries are not used: on Mesa
llvmpipe a query around a full-screen clear reports ~0.6 us while the fenced clear takes ~0.3 ms
(llvmpipe rasterises at the flush, after the query has ended); see ``touchframe.commands.bench.render``.
"""

from __future__ import annotations

import statistics
import time
from collections import defaultdict
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field
from typing import Any

from touchframe.instrument import PASS_PREFIX, NullObserver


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
class PassClock(NullObserver):
    """An observer for a renderer: fenced wall ms per span, summed per frame (a pass entered twice
    in one frame adds up), keyed by the pass's name (``pass:ssao`` -> ``ssao``; other spans by
    their own name). Call ``new_frame()`` before each frame."""

    ctx: Any
    frames: list[dict[str, float]] = field(default_factory=list)

    def new_frame(self) -> None:
        self.frames.append(defaultdict(float))

    @contextmanager
    def span(self, name: str) -> Iterator[None]:
        self.ctx.finish()
        start = time.perf_counter()
        try:
            yield
        finally:
            self.ctx.finish()
            self.frames[-1][name.removeprefix(PASS_PREFIX)] += 1e3 * (time.perf_counter() - start)

    def medians(self, skip: int = 1) -> dict[str, float]:
        """Median ms per pass over the frames after the first ``skip`` (warm-up) ones."""
        frames = self.frames[skip:] or self.frames
        names = list(dict.fromkeys(n for f in frames for n in f))
        return {n: statistics.median(f.get(n, 0.0) for f in frames) for n in names}


def pass_medians(ctx: Any, renderer: Any, frame: Callable[[], Any], runs: int) -> dict[str, float]:
    """Median ms of each of ``renderer``'s passes over ``runs`` calls of ``frame`` (one more
    first, as warm-up), through its observer (given back afterwards)."""
    clock = PassClock(ctx)
    before, renderer.observer = renderer.observer, clock
    try:
        for _ in range(runs + 1):
            clock.new_frame()
            frame()
    finally:
        renderer.observer = before
    return clock.medians()
