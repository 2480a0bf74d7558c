"""Where on the frame a touch lands: inside, one of the four edges, or one of the four corners.

The frame is a band ``border_mm`` wide along every side of the surface; a corner is where
two bands overlap.  The tests are inclusive: a touch exactly ``border_mm`` from an edge is on
that edge, and x = 0 or y = 1 exactly is on the frame.  Distances are in surface millimetres,
so the band is equally wide on all sides whatever the aspect ratio.
"""

from __future__ import annotations

from typing import NamedTuple

from touchframe.settings import Thresholds

INSIDE = "inside"
EDGE = "edge"
CORNER = "corner"


class Zone(NamedTuple):
    kind: str
    """inside | edge | corner"""
    where: str | None
    """top/bottom/left/right for an edge; top-left, top-right, bottom-left, bottom-right."""


INSIDE_ZONE = Zone(INSIDE, None)

_ROUNDING_MM = 1e-9
"""Normalized coordinates times a size in mm round (0.95 * 1000 mm = 50.00000000000004): a
touch exactly on the border line must not fall inside because of the last bit."""


def frame_zone(x: float, y: float, th: Thresholds) -> Zone:
    """The zone of the surface point (x, y) (normalized, y down)."""
    b = th.settings.border_mm + _ROUNDING_MM
    left = x * th.width_mm <= b
    right = (1.0 - x) * th.width_mm <= b
    top = y * th.height_mm <= b
    bottom = (1.0 - y) * th.height_mm <= b
    horizontal = "left" if left else "right" if right else None
    vertical = "top" if top else "bottom" if bottom else None
    if horizontal and vertical:
        return Zone(CORNER, f"{vertical}-{horizontal}")
    if horizontal or vertical:
        return Zone(EDGE, horizontal or vertical)
    return INSIDE_ZONE
