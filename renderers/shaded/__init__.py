"""The plain shaded renderer (entry point ``shaded``): lit surfaces, fibers as lines."""

from renderers.shaded.renderer import PASSES, Lighting, ShadedRenderer

__all__ = ["PASSES", "Lighting", "ShadedRenderer"]
