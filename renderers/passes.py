"""Pass tables: which passes a scene needs, what each reads and writes. No GL here.

Why a table (pygfx's render-function registry): "model only what a scene requires" must be
checkable without a GPU. Each renderer lists its passes once; ``plan`` keeps the passes whose
``needed`` predicate holds for the scene and checks that every target a kept pass reads is
written by an earlier kept pass, so a missing producer is a test failure, not a black image.
The targets of the plan are then the only ones the frame creates.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

from renderers.base import RendererError, RenderScene
from renderers.gl import TARGETS


@dataclass(frozen=True)
class PassSpec:
    name: str
    program: str
    """The ``.glsl`` file (``renderers/glsl`` or the renderer's own folder)."""
    needed: Callable[[RenderScene], bool]
    reads: tuple[str, ...] = ()
    writes: tuple[str, ...] = ()
    uniforms: tuple[str, ...] = ()
    why: str = ""


def plan(passes: tuple[PassSpec, ...], scene: RenderScene,
         given: tuple[str, ...] = ()) -> list[PassSpec]:
    """The passes ``scene`` needs, in table order; ``given`` are targets that exist before."""
    kept = [p for p in passes if p.needed(scene)]
    written = set(given)
    for p in kept:
        for name in (*p.reads, *p.writes):
            if name not in TARGETS:
                raise RendererError(f"pass {p.name!r} names unknown target {name!r}")
        missing = [t for t in p.reads if t not in written]
        if missing:
            raise RendererError(f"pass {p.name!r} reads {', '.join(missing)} that no earlier pass writes")
        written.update(p.writes)
    return kept


def targets_of(kept: list[PassSpec]) -> tuple[str, ...]:
    """Every target the kept passes touch, first use first."""
    seen: dict[str, None] = {}
    for p in kept:
        for name in (*p.reads, *p.writes):
            seen.setdefault(name, None)
    return tuple(seen)
