"""What every pass of the illustrative renderer draws with: programs, samplers, uniforms, targets.

Why one small object: the renderer's own passes, the fibers (``fibers.FiberLayer``) and the
cutting planes (``slices.SliceLayer``) all compile ``.glsl`` variants, bind render targets to
sampler units and set uniforms; with this context they share one program cache and one set of
rules, and none of them reaches into another's members.

- ``program(file, defines)``: compiled on first use, cached per (file, defines) and released
  with the context; ``fullscreen`` adds the empty vertex array of a full-screen triangle.
- ``bind(program, {uniform: target})``: the target on its unit (``renderers.gl.SAMPLER_UNITS``).
- ``set(program, **values)`` / ``write_uniforms(program, values)``: floats, tuples, ints, bytes
  (written as they are: matrices) and arrays (cut to the uniform's length).
- ``offer(program, values)``: a bag of values shared by several programs (the styles' uniforms
  go to the SSAO and the ink pass): each program takes the names its variant declares.
- ``target_fbo(names, view)``: a framebuffer over the named targets, bound, with the view's
  viewport and no depth test, blending or culling.

What "a uniform the program does not have" means, precisely. GL lists only *active* uniforms:
the compiler drops every uniform a variant does not use (``u_fiber_near`` when ``FIBERS`` is 3,
``u_gb_eye`` in the G-buffer pass), so a pass must be free to set a uniform GL does not list,
and setting such a one is skipped, as it must be. But a name the variant's *source* does not
declare (a typo, a uniform removed from the shader) is a bug, and under test (``strict``) it
raises ``UniformError``: the declarations are read from the assembled source of exactly that
variant (``renderers.shader_uniforms``). Likewise, under test, a program compiled with defines
that no pass of the table admits (``PassSpec.admits``) raises: so the table's ``uniforms``,
compared with the GLSL of every admitted variant (tests/test_pass_uniforms.py), cover every
program that draws. ``offer`` is not checked name by name (each program takes its share of a
shared bag); the uniforms test checks that every name of the bag is declared by some program
it is offered to. Outside tests none of this is read: one ``in`` test per value, as before.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from renderers.gl import SAMPLER_UNITS, GLContext
from renderers.passes import PassSpec
from renderers.shader_uniforms import program_uniforms
from renderers.shaders import ShaderError, ShaderSource

if TYPE_CHECKING:
    from renderers.view import View

STRICT_ENV = "TOUCHFRAME_STRICT_UNIFORMS"
"""Set (to anything but ``""`` or ``0``) by tests/conftest.py: contexts made then are strict."""


class UniformError(ShaderError):
    """A pass set a uniform its program's source does not declare, or compiled an undeclared variant."""


def strict_default() -> bool:
    return os.environ.get(STRICT_ENV, "") not in ("", "0")


class PassContext:
    """Programs, samplers, uniforms and targets of one renderer on one GL context (see module)."""

    def __init__(self, gl: GLContext, shaders: ShaderSource, passes: Sequence[PassSpec] = (),
                 strict: bool | None = None) -> None:
        self.gl = gl
        self.shaders = shaders
        self.passes = tuple(passes)
        """The pass table: the variants a strict context admits."""
        self.strict = strict_default() if strict is None else strict
        self.half_depth = False
        """The G-buffer writers round the depth to float16 (``IllustrativeRenderer(position_bits=16)``,
        the precision trade-off): the same target and bytes, only a shader define differs."""
        self._programs: dict[tuple[Any, ...], Any] = {}
        self._quads: dict[tuple[Any, ...], Any] = {}
        self._declared: dict[int, frozenset[str]] = {}

    @property
    def ctx(self) -> Any:
        return self.gl.ctx

    @property
    def gb_half(self) -> int:
        """``GB_HALF`` of ``gbuffer_pack.glsl``: 1 when the writers round the depth to float16."""
        return int(self.half_depth)

    # -- programs ---------------------------------------------------------------------------

    def program(self, file: str, defines: dict[str, object] | None = None) -> Any:
        """``file`` compiled with ``defines``, on first use; one program per (file, defines)."""
        defines = defines or {}
        key = (file, *sorted(defines.items()))
        if key not in self._programs:
            if self.strict and self.passes and not any(p.admits(file, defines) for p in self.passes):
                raise UniformError(f"{file} with {defines}: a variant no pass of the table admits "
                                   f"(add its defines to the pass's variants)")
            program = self.shaders.program(self.ctx, file, defines or None)
            self._programs[key] = program
            if self.strict:
                self._declared[id(program)] = frozenset(program_uniforms(self.shaders, file, defines))
        return self._programs[key]

    def fullscreen(self, file: str, defines: dict[str, object] | None = None) -> tuple[Any, Any]:
        """(program, vertex array) of a full-screen triangle (``fullscreen.glsl``: no buffers)."""
        program = self.program(file, defines)
        key = (file, *sorted((defines or {}).items()))
        if key not in self._quads:
            self._quads[key] = self.ctx.vertex_array(program, [])
        return program, self._quads[key]

    def declared(self, program: Any) -> frozenset[str] | None:
        """The uniforms ``program``'s source declares (strict contexts only; else None)."""
        return self._declared.get(id(program))

    def _check(self, program: Any, name: str) -> None:
        names = self._declared.get(id(program))
        if names is not None and name not in names:
            file = next((k[0] for k, p in self._programs.items() if p is program), "?")
            raise UniformError(f"{file}: no uniform {name!r} in this variant's source "
                               f"(declared: {', '.join(sorted(names))})")

    # -- uniforms ---------------------------------------------------------------------------

    def bind(self, program: Any, uniform_target: dict[str, str]) -> None:
        """Each target on its sampler unit, the sampler uniform set to that unit."""
        for uniform, target in uniform_target.items():
            if self.strict:
                self._check(program, uniform)
            if uniform in program:
                unit = SAMPLER_UNITS[target]
                self.gl.targets.get(target).use(location=unit)
                program[uniform].value = unit

    def set(self, program: Any, **values: Any) -> None:
        self.write_uniforms(program, values)

    def write_uniforms(self, program: Any, values: dict[str, Any]) -> None:
        """Set ``values`` (bytes written as they are, arrays cut to the uniform's length); a
        declared uniform the compiler dropped is skipped, an undeclared one fails when strict."""
        for key, value in values.items():
            if self.strict:
                self._check(program, key)
            if key in program:
                _write(program[key], value)

    def offer(self, program: Any, values: dict[str, Any]) -> None:
        """Set those of a shared bag of ``values`` that ``program`` has (see the module)."""
        for key, value in values.items():
            if key in program:
                _write(program[key], value)

    def texture_unit(self, program: Any, uniform: str, texture: Any, unit_of: str) -> None:
        """A texture the caller owns (not a frame target) on the unit ``SAMPLER_UNITS[unit_of]``."""
        unit = SAMPLER_UNITS[unit_of]
        texture.use(location=unit)
        self.set(program, **{uniform: unit})

    # -- targets ----------------------------------------------------------------------------

    def target_fbo(self, names: tuple[str, ...], view: View) -> Any:
        """The framebuffer over ``names``, bound, viewport the view's; depth test, blend, cull off."""
        import moderngl

        fbo = self.gl.targets.framebuffer(names)
        fbo.use()
        fbo.viewport = view.gl_viewport
        self.ctx.disable(moderngl.DEPTH_TEST | moderngl.BLEND | moderngl.CULL_FACE)
        return fbo

    def release(self) -> None:
        for vao in self._quads.values():
            vao.release()
        for program in self._programs.values():
            program.release()
        self._quads, self._programs, self._declared = {}, {}, {}

    def compiled(self) -> list[tuple[Any, ...]]:
        """The (file, *defines) keys compiled so far (tests: nothing of a feature the scene lacks)."""
        return list(self._programs)


def _write(uniform: Any, value: Any) -> None:
    if isinstance(value, bytes):
        uniform.write(value)
    elif isinstance(value, np.ndarray):
        dtype = np.int32 if value.dtype.kind == "i" else np.float32
        uniform.write(np.ascontiguousarray(value[:uniform.array_length], dtype).tobytes())
    else:
        uniform.value = value
