"""The uniforms a program variant declares, read from its assembled source. No GL here.

Why: a program's active uniforms (what moderngl lists) are not what its source declares — the
GLSL compiler drops every uniform a variant does not use — so "does this program have
``u_layer``?" asked of GL cannot tell a misspelt name from one this variant legitimately
ignores. The source can: a name is *declared* by a variant when a ``uniform`` line survives the
preprocessor for that variant's ``#define``s. ``renderers.illustrative.context.PassContext``
refuses (under test) to set a uniform its program does not declare, and the pass tables'
``uniforms`` are compared with these declarations (tests/test_pass_uniforms.py).

The preprocessor here is the part of GLSL's (C's) that decides which lines exist: comments,
``#define``/``#undef`` of object-like macros, ``#if``/``#ifdef``/``#ifndef``/``#elif``/``#else``/
``#endif`` with ``defined``, integer arithmetic, comparisons and ``&& || !``; a live ``#error``
is a ``ShaderError``, as the compiler's. An undefined name in
an ``#if`` reads 0 (C's rule; GLSL calls it an error, which is why the shaders ``#define`` their
defaults). Anything else in an ``#if`` (a float, a function-like macro) is a ``ShaderError``:
better a loud failure than a wrong answer.
"""

from __future__ import annotations

import ast
import re

from renderers.shaders import ShaderError, ShaderSource

_DIRECTIVE = re.compile(r"^\s*#\s*(\w+)\s*(.*?)\s*$")
_TOKEN = re.compile(r"\s*(?:(\d+)[uUlL]*|(defined)\b|([A-Za-z_]\w*)|(&&|\|\||==|!=|<=|>=|[-+*/%()<>!]))")
_UNIFORM = re.compile(r"\buniform\s+(?:(?:lowp|mediump|highp|flat|smooth)\s+)*(\w+)\s+([^;{]+);")
_OPS = (ast.Expression, ast.BoolOp, ast.And, ast.Or, ast.UnaryOp, ast.Not, ast.USub, ast.UAdd,
        ast.BinOp, ast.Add, ast.Sub, ast.Mult, ast.FloorDiv, ast.Mod, ast.Compare, ast.Eq, ast.NotEq,
        ast.Lt, ast.LtE, ast.Gt, ast.GtE, ast.Constant)


def strip_comments(text: str) -> str:
    """``//`` and ``/* */`` comments blanked, newlines kept (so line numbers stay)."""
    return re.sub(r"//[^\n]*|/\*.*?\*/", lambda m: re.sub(r"[^\n]", " ", m.group(0)), text, flags=re.S)


def _expand(name: str, macros: dict[str, str], seen: tuple[str, ...] = ()) -> str:
    if name not in macros or name in seen:
        return "0" if name not in macros else name
    return " ".join(_tokens(macros[name], macros, (*seen, name)))


def _tokens(expr: str, macros: dict[str, str], seen: tuple[str, ...] = ()) -> list[str]:
    """``expr`` as Python tokens: ``defined X`` resolved, macros expanded, ``&&`` -> ``and``."""
    out: list[str] = []
    pos, expr = 0, expr.strip()
    while pos < len(expr):
        m = _TOKEN.match(expr, pos)
        if m is None:
            raise ShaderError(f"#if {expr!r}: cannot read {expr[pos:]!r}")
        pos = m.end()
        number, defined, name, op = m.groups()
        if number is not None:
            out.append(number)
        elif defined:
            rest = re.match(r"\s*(\(\s*([A-Za-z_]\w*)\s*\)|([A-Za-z_]\w*))", expr[pos:])
            if rest is None:
                raise ShaderError(f"#if {expr!r}: 'defined' without a name")
            pos += rest.end()
            out.append("1" if (rest.group(2) or rest.group(3)) in macros else "0")
        elif name is not None:
            out.append(f"({_expand(name, macros, seen)})")
        else:
            out.append({"&&": " and ", "||": " or ", "!": " not ", "/": "//"}.get(op, op))
    return out


def evaluate(expr: str, macros: dict[str, str]) -> bool:
    """The truth of an ``#if`` expression under ``macros`` (name -> replacement text)."""
    text = "".join(_tokens(expr, macros)).strip()
    try:
        tree = ast.parse(text, mode="eval")
    except SyntaxError:
        raise ShaderError(f"#if {expr!r}: not an integer expression ({text!r})") from None
    for node in ast.walk(tree):
        if not isinstance(node, _OPS) or (isinstance(node, ast.Constant) and type(node.value) is not int):
            raise ShaderError(f"#if {expr!r}: not an integer expression ({text!r})")
    return bool(eval(compile(tree, "<#if>", "eval"), {"__builtins__": {}}))  # only the nodes above


def active_text(text: str) -> str:
    """The lines of an assembled stage that survive its preprocessor (directives left out)."""
    macros: dict[str, str] = {}
    stack: list[tuple[bool, bool]] = []  # (this branch is live, some branch of this #if was taken)
    live = True
    out = []
    for line in strip_comments(text).split("\n"):
        m = _DIRECTIVE.match(line)
        if m is None:
            if live:
                out.append(line)
            continue
        word, rest = m.groups()
        if word in ("if", "ifdef", "ifndef"):
            outer = live
            if word == "if":
                taken = outer and evaluate(rest, macros)
            else:
                taken = outer and ((rest.split()[0] in macros) == (word == "ifdef"))
            stack.append((outer, taken))
            live = taken
        elif word in ("elif", "else", "endif"):
            if not stack:
                raise ShaderError(f"#{word} without #if")
            outer, done = stack[-1]
            if word == "endif":
                stack.pop()
                live = outer
            else:
                live = outer and not done and (word == "else" or evaluate(rest, macros))
                stack[-1] = (outer, done or live)
        elif not live:
            continue
        elif word == "define":
            name, _, value = rest.partition(" ")
            if "(" in name:
                raise ShaderError(f"#define {rest!r}: function-like macros are not read here")
            macros[name] = value.strip()
        elif word == "undef":
            macros.pop(rest.strip(), None)
        elif word == "error":
            raise ShaderError(f"#error {rest}")
    if stack:
        raise ShaderError("#if without #endif")
    return "\n".join(out)


def declared(text: str) -> dict[str, str]:
    """Uniform name -> GLSL type declared in the live lines of one assembled stage (an array's
    name without its ``[n]``)."""
    found: dict[str, str] = {}
    for m in _UNIFORM.finditer(active_text(text)):
        for name in m.group(2).split(","):
            found[name.split("[")[0].strip()] = m.group(1)
    return found


def program_uniforms(shaders: ShaderSource, name: str,
                     defines: dict[str, object] | None = None) -> dict[str, str]:
    """Every uniform declared by some stage of ``name`` compiled with ``defines``."""
    found: dict[str, str] = {}
    for stage in shaders.stages(name):
        found.update(declared(shaders.assemble(name, stage, defines).text))
    return found


def conditions(shaders: ShaderSource, name: str) -> set[str]:
    """Every identifier whose value some ``#if``/``#elif`` line of ``name``'s stages reads (live
    or not; ``#ifdef``/``#ifndef`` only guard the files' defaults): a define passed always and
    outside this set cannot change which lines exist, whatever its value."""
    names: set[str] = set()
    for stage in shaders.stages(name):
        for line in strip_comments(shaders.assemble(name, stage).text).split("\n"):
            m = _DIRECTIVE.match(line)
            if m and m.group(1) in ("if", "elif"):
                read = re.sub(r"\bdefined\s*(\(\s*\w+\s*\)|\w+)", " ", m.group(2))
                names.update(re.findall(r"[A-Za-z_]\w*", read))
    return names
