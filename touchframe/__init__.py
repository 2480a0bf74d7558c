"""touchframe: multi-touch exploration of DTI fiber tracts in their anatomical context.

The core package holds the pure, clock-explicit part of the data flow (docs/architecture.md):
touch samples -> input pipeline -> gesture machine -> scene commands -> scene, with ``data``
(the user's files and the scene that names them) and ``fibers`` (tractograms and their
selection) beside it. Devices and renderers are packages of their own that know the core's
types; ``touchframe.commands``, the application layer, is the one place that wires the three
together (the commands, the explorer, the benches).
"""

__version__ = "0.1.0"

_LAZY = {"render": "touchframe.commands.api", "UserError": "touchframe.console"}
"""What ``touchframe.NAME`` gives without importing it up front: the Python API's ``render``
lives in the application layer (it composes the renderers), so ``import touchframe`` stays the
light core and a script pays for the renderer on its first ``touchframe.render`` only. The one
door from the core into the application layer (``tests/test_layering.py``: ``LAZY_DOORS``)."""


def __getattr__(name: str):
    module = _LAZY.get(name)
    if module is None:
        raise AttributeError(f"module 'touchframe' has no attribute {name!r}")
    import importlib

    value = getattr(importlib.import_module(module), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted([*globals(), *_LAZY])
