"""The layers of docs/architecture.md and no import cycles, read from the source (nothing is
imported, no GL).

The layers, and what each may not reach, directly or through any other module:

- the core, ``touchframe`` outside ``touchframe.commands``: no device, no renderer, no command;
- ``devices`` (bytes in): no renderer, no command;
- ``renderers`` (pictures out): no device, no command;
- the application layer, ``touchframe.commands`` (and ``python -m touchframe``, its other door):
  anything; it is the one place where the three are put together.

And no two project modules import each other, directly or round a loop: a cycle makes the
import order matter (a half-initialised module), and it ties together what the layers keep apart.

Every way the project imports counts, wherever it sits (module top or inside a function: a lazy
import is still a dependency, only a later one):

- ``import a.b`` and ``from a import b`` (an edge to the submodule ``a.b`` when ``b`` is one, else
  to ``a``); relative imports resolved;
- ``importlib.import_module("a.b")`` with a literal name;
- string literals that are a project module's dotted name, ``"a.b"``, or a lazy reference into
  one, ``"a.b:name"``: the command table, the renderer and device registries' ``BUILTIN``
  tables, the trade-off report's optional trades, ``importlib.resources.files("a.b")`` (which
  imports the package too).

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
APPLICATION = "touchframe.commands"
"""The application layer: the commands, the explorer, the benches."""

DOORS: dict[str, str] = {
    "touchframe.__main__": "``python -m touchframe``: the command line's other door",
}
"""Modules outside ``touchframe.commands`` that belong to the application layer, and why."""

LAZY_DOORS: dict[tuple[str, str], str] = {
    ("touchframe", "touchframe.commands.api"):
        "``touchframe.render``, the Python API: the package's module ``__getattr__`` imports it on "
        "first use, so ``import touchframe`` loads no renderer (tests/test_api.py checks that)",
}
"""(core module, application module): the only core-to-application edges there are, each a
name the core module resolves lazily in its module ``__getattr__``, and why. Only that edge is
let through: whatever else the core module imports is checked as before, and
``test_lazy_doors_are_only_module_getattr`` keeps the name from being imported anywhere else
in it."""

MAY_NOT_REACH: dict[str, tuple[str, ...]] = {
    "touchframe": ("devices", "renderers", "application"),
    "devices": ("renderers", "application"),
    "renderers": ("devices", "application"),
}
"""Layer -> the layers it must not reach (the application layer may reach every layer)."""


def layer(module: str) -> str:
    """``application``, ``touchframe`` (the core), ``devices`` or ``renderers``."""
    if module == APPLICATION or module.startswith(APPLICATION + ".") or module in DOORS:
        return "application"
    return module.split(".")[0]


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


def _graph(lazy: bool = True) -> dict[str, dict[str, Edge]]:
    """source -> target -> the first line that imports it; without ``lazy``, less the
    ``LAZY_DOORS`` edges."""
    graph: dict[str, dict[str, Edge]] = {m: {} for m in MODULES}
    for edge in EDGES:
        if lazy or (edge.source, edge.target) not in LAZY_DOORS:
            graph[edge.source].setdefault(edge.target, edge)
    return graph


def _path_to(graph: dict[str, dict[str, Edge]], start: str, layers: tuple[str, ...]) -> list[Edge] | None:
    """The shortest import chain from ``start`` to a module of one of ``layers`` (breadth first)."""
    came: dict[str, Edge | None] = {start: None}
    queue = [start]
    for module in queue:
        for target, edge in graph[module].items():
            if target in came:
                continue
            came[target] = edge
            if layer(target) in layers:
                chain = []
                while came[target] is not None:
                    chain.append(came[target])
                    target = came[target].source
                return chain[::-1]
            queue.append(target)
    return None


def _chain(edges: list[Edge]) -> str:
    return " -> ".join([edges[0].source] + [f"{e.target} ({e.where()})" for e in edges])


def test_each_layer_reaches_only_what_it_may():
    graph = _graph(lazy=False)
    problems = []
    for module in MODULES:
        forbidden = MAY_NOT_REACH.get(layer(module), ())
        chain = _path_to(graph, module, forbidden) if forbidden else None
        if chain:
            problems.append(f"{layer(module)} reaches {layer(chain[-1].target)}: {_chain(chain)}")
    assert not problems, "a layer reaches what it must not:\n" + "\n".join(problems)


def test_the_application_layer_and_its_doors_exist():
    """A stale name here would excuse a violation tomorrow."""
    assert APPLICATION in MODULES
    for door in DOORS:
        assert door in MODULES, door
        assert _path_to(_graph(), door, ("application",)), f"{door} no longer leads to {APPLICATION}"


def test_lazy_doors_are_only_module_getattr():
    """A lazy door names its application module in its ``__getattr__`` table only: no import
    statement of the module anywhere in the file, and the module-level string is read by a
    module ``__getattr__`` the file defines (what makes it lazy)."""
    for (source, target), _why in LAZY_DOORS.items():
        assert source in MODULES and target in MODULES, (source, target)
        tree = ast.parse(MODULES[source].read_text(encoding="utf-8"))
        assert any(isinstance(node, ast.FunctionDef) and node.name == "__getattr__" for node in tree.body), \
            f"{_path(source)} has no module __getattr__"
        for node in _walk(tree):
            if isinstance(node, ast.Import | ast.ImportFrom):
                assert target not in set(_imported(source, node)), \
                    f"{_path(source)}:{node.lineno} imports {target} eagerly"
        assert any(e.source == source and e.target == target for e in EDGES), \
            f"stale door {source} -> {target}"


def test_only_the_entry_point_imports_the_command_line_module():
    """touchframe.commands.main imports every layer; a handler that imported it back (for UserError, say)
    would hang a device's or a renderer's import chain on all of them: touchframe.console is
    the leaf for that."""
    importers = sorted({e.where() for e in EDGES if e.target == "touchframe.commands.main"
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
    found = {name for node in _walk(ast.parse(source)) for name in _imported("touchframe.replay", node)}
    assert {_project(name) for name in found} - {None} == {
        "renderers.png", "touchframe.scene", "touchframe.console", "touchframe.settings",
        "devices.base", "renderers.registry", "renderers.shaded", "devices.hid"}
    edges = {(e.source, e.target) for e in EDGES}
    assert ("touchframe.commands.table", "touchframe.commands.render") in edges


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
