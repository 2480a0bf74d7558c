"""What the gesture machine asks the renderer to draw on top of the scene.

The interface has no widgets (as in the thesis); these hints are the only feedback: the frame
itself, an icon at an edge touch (translate or rotate, or both while undecided), the three
plane direction lines at the second finger, the lit face of a grabbed box, the lit grabbed sphere.
"""

from __future__ import annotations

from typing import NamedTuple


class PlaneLine(NamedTuple):
    axis: str
    du: float
    dv: float
    """Screen direction (view units, y up); length = sine of the axis' angle to the view."""
    enabled: bool


class Overlay(NamedTuple):
    state: str
    border: tuple[float, float]
    """Frame band width as fractions of the surface width and height."""
    edge_icon: tuple[str, str, float, float] | None = None
    """(edge, translate|rotate|undecided, x, y) at the edge touch."""
    zoom_corner: str | None = None
    plane_lines: tuple[PlaneLine, ...] = ()
    plane_origin: tuple[float, float] | None = None
    """Where the lines start: the second finger (normalized surface coordinates)."""
    chosen_plane: str | None = None
    lit_face: tuple[int, int, int] | None = None
    """(box, axis, sign) of the grabbed face."""
    lit_sphere: int | None = None
    """The sphere being dragged or resized."""
