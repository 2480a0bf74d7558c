"""touchframe: multi-touch exploration of DTI fiber tracts in their anatomical context.

The core package holds the pure, clock-explicit part of the data flow (see docs/architecture.md):
touch samples -> input pipeline -> gesture machine -> commands -> scene.  Devices and
renderers live in their own import packages and are wired together only by the CLI/app.
Beside the core: ``data`` (the user's files and the TOML scene), ``fibers`` (tractograms and
their selection by boxes), ``app`` (the explorer), ``bench`` and ``cli`` (the commands).
"""

__version__ = "0.1.0"
