"""What the gesture machine asks the renderer to draw on top of the scene.

The interface has no widgets (as in the thesis); these hints are the only feedback: the frame
itself, an icon at an edge touch (translate or rotate, or both while undecided), the three
plane direction lines at the second finger, the lit face of a grabbed box, the lit grabbed sphere.

Where several people share the wall (``touchframe.crowd``) everyone's hints are drawn at once,
each person's in their own pen-and-ink pattern (``user``), with a mark at each of their
fingers: two people's plane lines side by side must say whose is whose, in ink alone, since
the image is black-and-white.  One person's hints carry no ``user`` and look as they always did.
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
    user: int | None = None
    """Whose hints these are where several people share the wall (it picks their pattern);
    None: one person at the wall (no touch marks, solid lines)."""
    fingers: tuple[tuple[float, float], ...] = ()
    """That person's fingers (normalized surface coordinates): a touch mark at each."""
    refused: str | None = None
    """What the person's gesture needs and another person holds (``crowd.Refusal.thing``):
    their touch marks are struck through while their fingers are down."""
    others: tuple[Overlay, ...] = ()
    """Everyone else's hints at the wall, each with its ``user``; the frame is drawn once."""
