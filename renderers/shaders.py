"""GLSL source assembly: one ``.glsl`` file per program, stages by ``#if defined``, ``#include``.

Why assemble in Python: GLSL 3.30 has no ``#include``; resolving it here keeps shared code
(lighting, projection helpers) in one file, and doing it without a GL context makes the
assembly testable anywhere. Why ``#line``: a compile error must point at the file and line
the programmer wrote, not at line 214 of a pasted blob. GLSL source-string numbers are
integers, so each assembled stage carries its table ``files`` (number -> file name) and
``ShaderError`` rewrites the driver's ``N:LINE`` into ``file.glsl:LINE``.

A program file looks like::

    #include "common.glsl"
    #if defined VERTEX_SHADER
    ... void main() { ... }
    #elif defined FRAGMENT_SHADER
    ... void main() { ... }
    #endif

The stage's ``#define`` (``VERTEX_SHADER``, ``GEOMETRY_SHADER``, ``FRAGMENT_SHADER``) and the
caller's defines go after ``#version``; a stage is compiled when the file mentions its name.
Each file is included at most once per stage (like ``#pragma once``); a cycle is an error.

``#line N`` numbers the next line N, as in C. (The GLSL specs before 4.30 said N+1; Mesa,
NVIDIA and AMD never did that, and 4.30 fixed the text — measured on Mesa llvmpipe, and the
GL test in tests/test_render_shaders.py fails if a driver disagrees.)
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    import moderngl

GLSL_DIR = Path(__file__).resolve().parent / "glsl"
VERSION = 330
STAGES = ("VERTEX_SHADER", "GEOMETRY_SHADER", "FRAGMENT_SHADER")
_STAGE_ARG = {"VERTEX_SHADER": "vertex_shader", "GEOMETRY_SHADER": "geometry_shader",
              "FRAGMENT_SHADER": "fragment_shader"}
_INCLUDE = re.compile(r'^\s*#\s*include\s+"([^"]+)"\s*$')
_VERSION = re.compile(r"^\s*#\s*version\b")
# Driver logs: Mesa "0:12(5): error", NVIDIA "0(12) : error", AMD/Intel "ERROR: 0:12: ...".
_LOG_REF = re.compile(r"(?<![\w.])(\d+)(?::(\d+)(?=[(:])|\((\d+)\)(?=\s*:))")


class ShaderError(Exception):
    """A shader file is missing, includes itself, or does not compile (message names file:line)."""


@dataclass(frozen=True)
class StageSource:
    """One assembled stage: the GLSL text and the source-string table for error messages."""

    stage: str
    text: str
    files: tuple[str, ...]

    def explain(self, log: str) -> str:
        """A driver's info log with ``N:LINE`` rewritten as ``file:LINE``."""

        def sub(m: re.Match[str]) -> str:
            n = int(m.group(1))
            line = m.group(2) or m.group(3)
            return f"{self.files[n]}:{line}" if n < len(self.files) else m.group(0)

        return _LOG_REF.sub(sub, log)

    def origin(self, out_line: int) -> tuple[str, int] | None:
        """(file, line) the driver will report for line ``out_line`` (1-based) of ``text``;
        None for the lines the assembler wrote itself. The compiler's own rules, replayed."""
        current: tuple[int, int] | None = None  # (file number, line number of this line)
        lines = self.text.split("\n")
        for i, line in enumerate(lines[:out_line], start=1):
            m = re.match(r"^#line (\d+) (\d+)$", line)
            if m:
                current = (int(m.group(2)), int(m.group(1)) - 1)
                if i == out_line:
                    return None
                continue
            if current is not None:
                current = (current[0], current[1] + 1)
            if i == out_line:
                return None if current is None else (self.files[current[0]], current[1])
        return None


def line_directive(line: int, file_number: int) -> str:
    """The directive after which the next line is reported as ``line`` of ``file_number``."""
    return f"#line {line} {file_number}"


class ShaderSource:
    """Finds ``.glsl`` files (the including file's folder first, then ``dirs``) and assembles
    each stage. Pure Python: no GL context needed."""

    def __init__(self, dirs: tuple[Path, ...] = (GLSL_DIR,)) -> None:
        self.dirs = tuple(Path(d) for d in dirs)

    def find(self, name: str, near: Path | None = None) -> Path:
        candidates = ([near / name] if near is not None else []) + [d / name for d in self.dirs]
        for path in candidates:
            if path.is_file():
                return path.resolve()
        raise ShaderError(f"shader file {name!r} not found in "
                          f"{', '.join(str(c.parent) for c in candidates)}")

    def stages(self, name: str) -> tuple[str, ...]:
        """The stages a program file defines (the stage macro names it mentions)."""
        text = self.find(name).read_text(encoding="utf-8")
        return tuple(s for s in STAGES if s in text)

    def assemble(self, name: str, stage: str, defines: dict[str, object] | None = None) -> StageSource:
        if stage not in STAGES:
            raise ShaderError(f"unknown shader stage {stage!r} (known: {', '.join(STAGES)})")
        out = [f"#version {VERSION} core", f"#define {stage}"]
        out += [f"#define {key} {value}" for key, value in (defines or {}).items()]
        files: list[str] = []
        self._emit(self.find(name), out, files, [], set())
        return StageSource(stage, "\n".join(out) + "\n", tuple(files))

    def _emit(self, path: Path, out: list[str], files: list[str], stack: list[Path],
              done: set[Path]) -> None:
        if path in stack:
            chain = " -> ".join(p.name for p in [*stack, path])
            raise ShaderError(f"{path.name}: #include cycle: {chain}")
        done.add(path)
        number = len(files)
        files.append(self._label(path))
        out.append(line_directive(1, number))
        lines = path.read_text(encoding="utf-8").split("\n")
        if lines and lines[-1] == "":
            lines.pop()
        for i, line in enumerate(lines, start=1):
            m = _INCLUDE.match(line)
            if m:
                child = self.find(m.group(1), path.parent)
                if child in [*stack, path]:
                    chain = " -> ".join(p.name for p in [*stack, path, child])
                    raise ShaderError(f"{self._label(path)}:{i}: #include cycle: {chain}")
                if child not in done:
                    self._emit(child, out, files, [*stack, path], done)
                out.append(line_directive(i + 1, number))
                continue
            if _VERSION.match(line):
                raise ShaderError(f"{self._label(path)}:{i}: no #version in .glsl files "
                                  f"(the assembler writes #version {VERSION} core)")
            out.append(line)

    def _label(self, path: Path) -> str:
        for d in self.dirs:
            try:
                return str(path.relative_to(d.resolve()))
            except ValueError:
                continue
        return path.name

    def program(self, ctx: moderngl.Context, name: str, defines: dict[str, object] | None = None,
                varyings: tuple[str, ...] = ()) -> moderngl.Program:
        """Compile and link ``name``'s stages; a compile error is a ``ShaderError`` naming file:line."""
        import moderngl

        sources = {s: self.assemble(name, s, defines) for s in self.stages(name)}
        if "VERTEX_SHADER" not in sources:
            raise ShaderError(f"{name}: no VERTEX_SHADER stage")
        try:
            return ctx.program(**{_STAGE_ARG[s]: src.text for s, src in sources.items()},
                               varyings=varyings)
        except moderngl.Error as exc:
            log = str(exc)
            for src in sources.values():  # moderngl names the failing stage: "fragment_shader"
                if _STAGE_ARG[src.stage] in log:
                    log = src.explain(log)
                    break
            else:
                log = next(iter(sources.values())).explain(log)
            raise ShaderError(f"{name}: {log.strip()}") from None


DEFAULT = ShaderSource()
"""The package's shader folder; renderers with their own folder make their own ``ShaderSource``."""
