"""On-screen interaction overlays: the frame, edge and zoom icons, plane lines, selection boxes.

``shapes`` holds the geometry (pure numpy, whole-image pixels); ``painter.OverlayPainter``
draws it with one small program on top of a finished image (the app's window, or
``renderers.frame.OffscreenFrame`` after the resolve)."""

from renderers.overlay.painter import OverlayPainter
from renderers.overlay.shapes import overlay_shapes, overlay_wanted

__all__ = ["OverlayPainter", "overlay_shapes", "overlay_wanted"]
