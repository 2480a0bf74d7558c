"""What each gesture state needs to go on: one immutable record per ``State``.

A record holds exactly what its state's handler reads, so no field means one thing in one
state and another thing elsewhere, and a record of one state cannot be mistaken for another's.
The machine keeps the current one and its handler returns the next (the same object when
nothing changed).  ``STATE_OF`` says which ``State`` a record is.

Fingers are pipeline touch ids (``Touch.id``); the machine's touches say where each is now.
``anchor`` and ``origin`` are where the gesture took a finger (a ``Spot``: travel is measured
from there).  A drag acts on each move of its finger, from where the finger was before it
(``Touch.pu``, ``pv``); Translate and RotateZ can be paused by a held-back contact and then
catch up, so they keep ``since`` for the moves they have not acted on.

Records are ``NamedTuple``s, not frozen dataclasses: a tuple is the cheapest immutable record
CPython builds (a frozen dataclass sets each field through ``object.__setattr__``; see
``touchframe.events``), and Zoom makes one per move.  The drags the input chain sees most
keep the same record while they go on, so their moves build no record at all.
"""

from __future__ import annotations

from typing import NamedTuple

from touchframe.gestures.classify import Spot
from touchframe.gestures.overlay import PlaneLine
from touchframe.gestures.states import State
from touchframe.picking import FaceHit
from touchframe.quaternion import Vec3

Point = tuple[float, float]
"""A view point (u, v)."""


class Idle(NamedTuple):
    """No finger down."""


class Trackball(NamedTuple):
    """One finger inside: the virtual trackball turns the camera."""

    finger: int


class Border(NamedTuple):
    """A finger on an edge, its direction not decided yet."""

    finger: int
    edge: str
    """top | bottom | left | right"""
    anchor: Spot


class Translate(NamedTuple):
    """An edge finger that moved across its edge: it pans the view."""

    finger: int
    edge: str
    since: Point | None
    """The view point the pan picks up from at the finger's next move, when it is not where the
    finger was before that move: the anchor, just decided, or where a held-back contact paused
    the pan.  None: from where the finger was."""


class RotateZ(NamedTuple):
    """An edge finger that moved along its edge: it turns the view about the view axis."""

    finger: int
    edge: str
    since: Point | None
    """As ``Translate.since``, for the turn."""


class Zoom(NamedTuple):
    """A finger on a corner: its travel towards the centre zooms (in from the top corners)."""

    finger: int
    corner: str
    """top-left | top-right | bottom-left | bottom-right"""
    anchor: Spot
    progress: float
    """Signed Manhattan travel (mm) towards the centre that the zoom so far has applied."""


class BoxDrag(NamedTuple):
    """A finger on a box face, in selection mode: the box moves with it."""

    finger: int
    face: FaceHit
    """The grabbed face: its box moves along this face's normal."""


class SphereDrag(NamedTuple):
    """A finger on a sphere, in sphere selection mode: the sphere moves parallel to the view."""

    finger: int
    sphere: int
    """Index of the dragged sphere in ``Scene.spheres``."""
    grab: Vec3
    """Its centre minus the finger's point in the view plane through it, when grabbed."""


class SphereResize(NamedTuple):
    """Two fingers on the dragged sphere: their spread scales its radius."""

    first: int
    second: int
    sphere: int
    radius0: float
    """The radius when the measure began ..."""
    distance0: float
    """... and the fingers' distance (view units) then: the radius scales with the ratio."""


class PlaneChoose(NamedTuple):
    """An edge finger and a second one inside, whose direction has not chosen a plane yet."""

    first: int
    """The finger on the edge."""
    edge: str
    second: int
    """The finger inside, whose direction chooses the plane."""
    origin: Spot
    """The second finger where it went down: the lines start there."""
    lines: tuple[PlaneLine, ...]
    """The three axes' screen directions, when the second finger went down."""


class PlaneDrag(NamedTuple):
    """A plane chosen: the second finger moves it."""

    first: int
    edge: str
    second: int
    origin: Spot
    line: PlaneLine
    """The chosen plane's axis on screen: the second finger's travel along it moves the plane."""


class BoxPlace(NamedTuple):
    """Two fingers inside in box selection mode: each puts a box on the planes under it."""

    first: int
    second: int


class SpherePlace(NamedTuple):
    """The same with spheres."""

    first: int
    second: int


class RST(NamedTuple):
    """Two fingers inside, outside selection mode: rotate, scale and translate at once."""

    first: int
    second: int


class Invalid(NamedTuple):
    """Nothing moves until fingers lift (the state diagram says when)."""


Record = (Idle | Trackball | Border | Translate | RotateZ | Zoom | BoxDrag | SphereDrag
          | SphereResize | PlaneChoose | PlaneDrag | BoxPlace | SpherePlace | RST | Invalid)

STATE_OF: dict[type[Record], State] = {
    Idle: State.Idle,
    Trackball: State.Trackball,
    Border: State.Border,
    Translate: State.Translate,
    RotateZ: State.RotateZ,
    Zoom: State.Zoom,
    BoxDrag: State.BoxDrag,
    SphereDrag: State.SphereDrag,
    SphereResize: State.SphereResize,
    PlaneChoose: State.PlaneChoose,
    PlaneDrag: State.PlaneDrag,
    BoxPlace: State.BoxPlace,
    SpherePlace: State.SpherePlace,
    RST: State.RST,
    Invalid: State.Invalid,
}
"""The state each record type is the record of (a test checks: one record type per state)."""

IDLE = Idle()
INVALID = Invalid()
