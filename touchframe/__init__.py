"""touchframe: multi-touch exploration of DTI fiber tracts in their anatomical context.

The core package holds the pure, clock-explicit part of the data flow (docs/architecture.md):
touch samples -> input pipeline -> gesture machine -> scene commands -> scene, with ``data``
(the user's files and the scene that names them) and ``fibers`` (tractograms and their
selection) beside it. Devices and renderers are packages of their own that know the core's
types; ``touchframe.commands``, the application layer, is the one place that wires the three
together (the commands, the explorer, the benches).
"""

__version__ = "0.1.0"
