"""Pass tables: which passes a scene needs, what each reads and writes. No GL here.

Why a table (pygfx's render-function registry): "model only what a scene requires" must be
checkable without a GPU. Each renderer lists its passes once; ``plan`` keeps the passes whose
``needed`` predicate holds for the scene and checks that every target a kept pass reads is
written by an earlier kept pass, so a missing producer is a test failure, not a black image.
The targets of the plan are then the only ones the frame creates.

Why each pass also names its programs, their ``#define`` variants and their uniforms: so that
what the table says about the GLSL can be checked against the GLSL without a GPU
(tests/test_pass_uniforms.py assembles every variant a pass admits and compares the
``uniform`` declarations with ``uniforms``), and so that a renderer compiling a variant the
table does not admit fails under test (``renderers.illustrative.context.PassContext``) instead
of drawing with an unchecked program.
"""

from __future__ import annotations

import itertools
from collections.abc import Callable, Iterator, Mapping
from dataclasses import dataclass, field

from renderers.base import RendererError, RenderScene
from renderers.gl import TARGETS

ANY_COUNT = int
"""A ``variants`` value: any positive integer (a loop bound or array size). Only for a define no
``#if`` reads, so its value cannot change which uniforms exist (the uniforms test checks that)."""


@dataclass(frozen=True)
class PassSpec:
    name: str
    program: str
    """The ``.glsl`` file (``renderers/glsl`` or the renderer's own folder)."""
    needed: Callable[[RenderScene], bool]
    reads: tuple[str, ...] = ()
    writes: tuple[str, ...] = ()
    uniforms: tuple[str, ...] = ()
    """Every uniform the pass's programs declare, over all its ``variants`` (the union: one
    variant may lack some, e.g. a sampler compiled in only with slices)."""
    why: str = ""
    programs: tuple[str, ...] = ()
    """Further ``.glsl`` files the pass draws with (e.g. the fibers' end points)."""
    variants: Mapping[str, tuple[int, ...] | type[int]] = field(default_factory=dict)
    """``#define`` -> the values the renderer may compile the pass's programs with (``ANY_COUNT``:
    any). A program may get a subset of these names; one it does not get takes the file's own
    default. Empty: the programs are compiled without defines."""

    @property
    def files(self) -> tuple[str, ...]:
        return tuple(f for f in (self.program, *self.programs) if f)

    def admits(self, file: str, defines: Mapping[str, object]) -> bool:
        """True when ``file`` compiled with ``defines`` is a variant this pass declares."""
        if file not in self.files:
            return False
        for key, value in defines.items():
            allowed = self.variants.get(key)
            if allowed is None:
                return False
            if allowed is ANY_COUNT:
                if not (isinstance(value, int) and value >= 1):
                    return False
            elif value not in allowed:  # type: ignore[operator]
                return False
        return True


def variants(spec: PassSpec, count: int = 3) -> Iterator[dict[str, object]]:
    """Every combination of ``spec.variants`` (``ANY_COUNT`` as ``count``): the define sets whose
    assembled sources the uniforms test reads. One combination, ``{}``, without variants."""
    names = list(spec.variants)
    values = [(count,) if spec.variants[n] is ANY_COUNT else spec.variants[n] for n in names]
    for combo in itertools.product(*values):  # type: ignore[arg-type]
        yield dict(zip(names, combo, strict=True))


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
