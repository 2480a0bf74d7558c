"""docs/architecture.md's import rule and no import cycles, read from the source (nothing is imported, no GL).

The rule: ``devices`` and ``renderers`` may import ``touchframe`` types; ``touchframe`` core
never reaches a device or a renderer, not even through another module, except the composition
roots below, which exist to wire the three packages together. And no two project modules import
each other, directly or round a loop: a cycle makes the import order matter (a half-initialised
module), and it ties together what docs/architecture.md keeps apart.

Every way the project imports counts, wherever it sits (module top or inside a function: a lazy
import is still a dependency, only a later one):

- ``import a.b`` and ``from a import b`` (an edge to the submodule ``a.b`` when ``b`` is one, else
  to ``a``); relative imports resolved;
- ``importlib.import_module("a.b")`` with a literal name;
- string literals that are a project module's dotted name, ``"a.b"``, or a lazy reference into
  one, ``"a.b:name"``: the CLI's ``COMMANDS`` table, the renderer and device registries'
  ``BUILTIN`` tables, the trade-off report's optional trades, ``importlib.resources.files("a.b")``
  (which imports the package too).

Left out: imports under ``if TYPE_CHECKING:`` (they never run; they are how a module names a type
whose module would otherwise close a loop), and the package ``__init__`` files that importing
``a.b.c`` runs on the way (every package whose ``__init__`` re-exports a submodule would otherwise
be a "cycle" with each of its submodules); a package ``__init__`` importing a submodule is an
ordinary edge.
"""

from __future__ import annotations

import ast
import re
import sys
import textwrap
import tomllib
from collections.abc import Iterator
from dataclasses import dataclass
from importlib.metadata import packages_distributions
from pathlib import Path

from conftest import ROOT

PACKAGES = ("touchframe", "renderers", "devices")
OUTER = ("renderers", "devices")
"""What the core must not reach."""

COMPOSITION_ROOTS: dict[str, str] = {
    "touchframe.__main__": "``python -m touchframe``: the command line's other door",
    "touchframe.cli": "the command line: its COMMANDS table names each command's handler, in all "
                      "three packages, and it catches DeviceError next to the core's errors",
    "touchframe.app": "the explorer (the package and everything in it) opens a device, runs the core "
                      "and draws with a renderer",
    "touchframe.bench.tradeoffs": "the trade-off report runs every package's speed/accuracy trades",
}
"""touchframe modules allowed to reach ``renderers``/``devices`` (a name covers its submodules)."""

OPTIONAL_IMPORTS: dict[str, str] = {
    "vtkmodules": "the vtk extra, for `touchframe bench vtk` only (one line without it)",
}
"""Third-party modules the code may import that are no runtime dependency, and why."""

_LAZY_REFERENCE = re.compile(r"([A-Za-z_]\w*(?:\.[A-Za-z_]\w*)+):[A-Za-z_]\w*")
_DOTTED = re.compile(r"([A-Za-z_]\w*(?:\.[A-Za-z_]\w*)+)")


@dataclass(frozen=True)
class Edge:
    source: str
    target: str
    line: int

    def where(self) -> str:
        return f"{_path(self.source)}:{self.line}"


def _modules() -> dict[str, Path]:
    """Dotted name -> file, for every module of the three packages (a package is its __init__)."""
    found = {}
    for package in PACKAGES:
        for path in sorted((ROOT / package).rglob("*.py")):
            parts = path.relative_to(ROOT).with_suffix("").parts
            found[".".join(parts[:-1] if parts[-1] == "__init__" else parts)] = path
    return found


MODULES = _modules()


def _path(module: str) -> str:
    return MODULES[module].relative_to(ROOT).as_posix()


def _project(name: str) -> str | None:
    """The deepest project module that ``name`` is or lies in (None: not the project's)."""
    parts = name.split(".")
    for n in range(len(parts), 0, -1):
        candidate = ".".join(parts[:n])
        if candidate in MODULES:
            return candidate
    return None


def _imported(module: str, node: ast.AST) -> Iterator[str]:
    """The dotted names one AST node imports or names lazily."""
    if isinstance(node, ast.Import):
        yield from (alias.name for alias in node.names)
    elif isinstance(node, ast.ImportFrom):
        base = node.module or ""
        if node.level:
            package = module if MODULES[module].name == "__init__.py" else module.rpartition(".")[0]
            package = ".".join(package.split(".")[:len(package.split(".")) - node.level + 1])
            base = f"{package}.{base}" if base else package
        for alias in node.names:
            yield f"{base}.{alias.name}" if f"{base}.{alias.name}" in MODULES else base
    elif isinstance(node, ast.Call) and node.args and isinstance(node.args[0], ast.Constant):
        func = node.func
        name = func.attr if isinstance(func, ast.Attribute) else getattr(func, "id", None)
        if name in ("import_module", "__import__") and isinstance(node.args[0].value, str):
            yield node.args[0].value
    elif isinstance(node, ast.Constant) and isinstance(node.value, str):
        lazy = _LAZY_REFERENCE.fullmatch(node.value)
        if lazy and lazy[1] in MODULES:
            yield lazy[1]
        # a module naming its own package (resources.files(__package__)) needs only the package
        # object, which is always imported before its submodules: not an edge
        elif (node.value in MODULES and _DOTTED.fullmatch(node.value)
              and not module.startswith(f"{node.value}.")):
            yield node.value


def _type_checking(node: ast.AST) -> bool:
    if not isinstance(node, ast.If):
        return False
    test = node.test
    return (isinstance(test, ast.Name) and test.id == "TYPE_CHECKING") or (
        isinstance(test, ast.Attribute) and test.attr == "TYPE_CHECKING")


def _walk(node: ast.AST) -> Iterator[ast.AST]:
    """Every node, at any depth (inside functions too), except the bodies of ``if TYPE_CHECKING:``."""
    for child in ast.iter_child_nodes(node):
        yield child
        if _type_checking(child):
            for other in child.orelse:
                yield other
                yield from _walk(other)
        else:
            yield from _walk(child)


def _edges() -> list[Edge]:
    edges = set()
    for module, path in MODULES.items():
        tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
        for node in _walk(tree):
            for name in _imported(module, node):
                target = _project(name)
                if target is not None and target != module:
                    edges.add(Edge(module, target, getattr(node, "lineno", 0)))
    return sorted(edges, key=lambda e: (e.source, e.line, e.target))


EDGES = _edges()


def _graph() -> dict[str, dict[str, Edge]]:
    """source -> target -> the first line that imports it."""
    graph: dict[str, dict[str, Edge]] = {m: {} for m in MODULES}
    for edge in EDGES:
        graph[edge.source].setdefault(edge.target, edge)
    return graph


def _is_root(module: str) -> bool:
    return any(module == root or module.startswith(root + ".") for root in COMPOSITION_ROOTS)


def _path_to_outer(graph: dict[str, dict[str, Edge]], start: str) -> list[Edge] | None:
    """The shortest import chain from ``start`` to a device or renderer module (breadth first)."""
    came: dict[str, Edge | None] = {start: None}
    queue = [start]
    for module in queue:
        for target, edge in graph[module].items():
            if target in came:
                continue
            came[target] = edge
            if target.split(".")[0] in OUTER:
                chain = []
                while came[target] is not None:
                    chain.append(came[target])
                    target = came[target].source
                return chain[::-1]
            queue.append(target)
    return None


def _chain(edges: list[Edge]) -> str:
    return " -> ".join([edges[0].source] + [f"{e.target} ({e.where()})" for e in edges])


def test_the_core_reaches_devices_and_renderers_only_through_the_composition_roots():
    graph = _graph()
    problems = []
    for module in MODULES:
        if module.split(".")[0] == "touchframe" and not _is_root(module):
            chain = _path_to_outer(graph, module)
            if chain:
                problems.append(_chain(chain))
    assert not problems, "the core must not reach a device or a renderer:\n" + "\n".join(problems)


def test_each_composition_root_exists_and_needs_its_place():
    """A stale allowlist entry hides nothing today but would excuse a violation tomorrow."""
    graph = _graph()
    for root in COMPOSITION_ROOTS:
        assert root in MODULES, root
        members = [m for m in MODULES if m == root or m.startswith(root + ".")]
        assert any(_path_to_outer(graph, m) for m in members), f"{root} no longer needs the exception"


def test_only_the_entry_point_imports_the_command_line_module():
    """touchframe.cli imports every layer; a handler that imported it back (for UserError, say)
    would hang a device's or a renderer's import chain on all of them: touchframe.console is
    the leaf for that."""
    importers = sorted({e.where() for e in EDGES if e.target == "touchframe.cli"
                        and e.source != "touchframe.__main__"})
    assert not importers, importers


def _strongly_connected(graph: dict[str, dict[str, Edge]]) -> list[list[str]]:
    """Tarjan's components with more than one module, each sorted (iterative: no recursion limit)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    components = []
    for start in graph:
        if start in index:
            continue
        work = [(start, iter(graph[start]))]
        index[start] = low[start] = len(index)
        stack.append(start)
        on_stack.add(start)
        while work:
            node, targets = work[-1]
            for target in targets:
                if target not in index:
                    index[target] = low[target] = len(index)
                    stack.append(target)
                    on_stack.add(target)
                    work.append((target, iter(graph[target])))
                    break
                if target in on_stack:
                    low[node] = min(low[node], index[target])
            else:
                work.pop()
                if work:
                    low[work[-1][0]] = min(low[work[-1][0]], low[node])
                if low[node] == index[node]:
                    component = []
                    while True:
                        member = stack.pop()
                        on_stack.discard(member)
                        component.append(member)
                        if member == node:
                            break
                    if len(component) > 1:
                        components.append(sorted(component))
    return sorted(components)


def _shortest_cycle(graph: dict[str, dict[str, Edge]], members: list[str], start: str) -> list[Edge]:
    """The shortest loop through ``start``, staying inside its component ``members``."""
    inside = set(members)
    came: dict[str, Edge] = {}
    queue = [start]
    for module in queue:
        for target, edge in graph[module].items():
            if target not in inside:
                continue
            if target == start:
                chain = [edge]
                while chain[-1].source != start:
                    chain.append(came[chain[-1].source])
                return chain[::-1]
            if target not in came:
                came[target] = edge
                queue.append(target)
    raise AssertionError(members)  # a strongly connected component always has a loop


def _cycles(graph: dict[str, dict[str, Edge]], members: list[str]) -> list[str]:
    """The shortest loop through each module of a component, each loop once (a loop through
    several of them is shown once, starting from the first of them)."""
    seen: set[frozenset[Edge]] = set()
    chains = []
    for start in members:
        loop = _shortest_cycle(graph, members, start)
        if frozenset(loop) not in seen:
            seen.add(frozenset(loop))
            chains.append("  " + _chain(loop))
    return chains


def test_no_import_cycles_between_project_modules():
    graph = _graph()
    report = []
    for members in _strongly_connected(graph):
        report.append(f"{len(members)} modules import each other round these loops:")
        report.extend(_cycles(graph, members))
    assert not report, "import cycles (the line of the first import of each step):\n" + "\n".join(report)


def test_the_reader_sees_every_kind_of_import():
    """The checks above are only as good as the edges: each kind, on a made-up module body."""
    source = textwrap.dedent("""
        from typing import TYPE_CHECKING
        import renderers.png
        from touchframe import scene, console
        from . import settings
        if TYPE_CHECKING:
            from renderers.gl import GLContext
        def later():
            from devices.base import DeviceError
            importlib.import_module("renderers.registry")
            return {"x": "renderers.shaded:ShadedRenderer", "y": "devices.hid", "z": "touchframe"}
        """)
    found = {name for node in _walk(ast.parse(source)) for name in _imported("touchframe.cli", node)}
    assert {_project(name) for name in found} - {None} == {
        "renderers.png", "touchframe.scene", "touchframe.console", "touchframe.settings",
        "devices.base", "renderers.registry", "renderers.shaded", "devices.hid"}
    assert ("touchframe.cli", "renderers.render_cli") in {(e.source, e.target) for e in EDGES}


def _distribution(name: str) -> str:
    return re.sub(r"[-_.]+", "-", name).lower()


def test_every_third_party_import_is_a_runtime_dependency():
    """``pip install -e .`` must bring what the code imports (a test extra would hide the gap:
    this suite runs with them installed); an optional import is named in OPTIONAL_IMPORTS."""
    project = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))["project"]
    declared = {_distribution(re.split(r"[\s<>=!~;\[]", spec, maxsplit=1)[0])
                for spec in project["dependencies"]}
    owners = packages_distributions()
    missing = []
    for module, path in MODULES.items():
        for node in _walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.ImportFrom) and node.level:
                continue
            for name in _imported(module, node) if isinstance(node, ast.Import | ast.ImportFrom) else ():
                top = name.split(".")[0]
                if top in sys.stdlib_module_names or top in PACKAGES or top in OPTIONAL_IMPORTS:
                    continue
                if not {_distribution(d) for d in owners.get(top, [top])} & declared:
                    missing.append(f"{_path(module)}:{node.lineno} imports {top} "
                                   f"(from {', '.join(owners.get(top, ['an unknown distribution']))})")
    assert not missing, "not in [project] dependencies:\n" + "\n".join(missing)
