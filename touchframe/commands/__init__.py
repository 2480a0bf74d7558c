"""The application layer: the commands, the explorer, the benches; the one composition root.

Everything else is a library with one direction of imports: the core (``touchframe`` outside
this package) knows no device and no renderer, ``devices`` and ``renderers`` know the core's
types and not each other. Only here are the three put together, so that a new command or a new
bench lands in one obvious place (docs/architecture.md, tests/test_layering.py).
"""
