"""The illustrative renderer (entry point ``illustrative``): G-buffer, SSAO, hatching, B/W."""

from renderers.illustrative.renderer import PASSES, HatchStyle, IllustrativeRenderer, MovingStyle, SsaoStyle

__all__ = ["PASSES", "HatchStyle", "IllustrativeRenderer", "MovingStyle", "SsaoStyle"]
