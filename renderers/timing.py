"""The one timing hook a renderer offers to measurement: ``pass_timer`` and ``pass_scope``.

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
What a pass is compared to (its floor) is the bench's knowledge, not the renderer's.
"""

from __future__ import annotations

from contextlib import AbstractContextManager, nullcontext
from typing import Any


def pass_scope(renderer: Any, name: str) -> AbstractContextManager[Any]:
    """``with pass_scope(self, "ssao"):`` around a pass: ``renderer.pass_timer(name)`` while a
    measurement has set one, a ``nullcontext`` otherwise (also for objects without the attribute)."""
    timer = getattr(renderer, "pass_timer", None)
    return timer(name) if timer is not None else nullcontext()
