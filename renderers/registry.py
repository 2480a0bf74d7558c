"""Renderers by name: the entry point group ``touchframe.renderers``, then the built-ins.

Why entry points: a renderer is a plugin (a lab's own style, a GPU-specific one) that must be
selectable with ``--renderer NAME`` without the core importing it. Each entry point names a
class or factory called with keyword options and returning a ``renderers.base.Renderer``.
Nothing is imported until a name is asked for, so listing names loads no GL code.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable
from importlib.metadata import entry_points
from typing import Any

from renderers.base import Renderer, RendererError

GROUP = "touchframe.renderers"
DEFAULT = "illustrative"
"""What every command draws with unless ``--renderer`` names another (the explorer, ``render``,
``batch``, ``bench render``): the pen-and-ink product; ``shaded`` is the plain one."""

BUILTIN: dict[str, str] = {
    "shaded": "renderers.shaded:ShadedRenderer",
    "illustrative": "renderers.illustrative:IllustrativeRenderer",
}
"""The built-in renderers; the same lines are registered as entry points in pyproject.toml."""


def _load_target(target: str) -> Callable[..., Any]:
    module, _, attr = target.partition(":")
    return getattr(importlib.import_module(module), attr)


def available() -> dict[str, str]:
    """name -> "module:attr" of every renderer; an installed entry point overrides a built-in."""
    names = dict(BUILTIN)
    for ep in entry_points(group=GROUP):
        names[ep.name] = ep.value
    return dict(sorted(names.items()))


def factory(name: str) -> Callable[..., Renderer]:
    targets = available()
    if name not in targets:
        raise RendererError(f"unknown renderer {name!r} (known: {', '.join(targets)})")
    for ep in entry_points(group=GROUP):
        if ep.name == name:
            try:
                return ep.load()
            except ModuleNotFoundError as exc:
                raise RendererError(f"renderer {name!r} ({ep.value}) cannot be loaded: "
                                    f"missing module {exc.name!r}") from None
    return _load_target(targets[name])


def create(name: str = DEFAULT, **options: Any) -> Renderer:
    """A new renderer ``name`` (not yet prepared); checks it implements the contract."""
    renderer = factory(name)(**options)
    if not isinstance(renderer, Renderer):
        raise RendererError(f"renderer {name!r} does not implement renderers.base.Renderer")
    return renderer
