"""Turning touch events into gesture events: the step before the gesture machine.

A state's handler decides from what a touch *is on* (a frame corner or edge, the inside, a box
face, a sphere), never from its coordinates and the border width: as libinput classifies a
touch (edge, palm, thumb) before its tap and gesture machines see it, ``classify`` says where
a touch lands and the handlers only read the answer.  So the rules of "where" live here, once,
and a handler reads like the state diagram.

The gesture events a handler receives:

- ``Down``: a new finger, and what it landed on;
- a ``Touch``: a finger moved, and this is where it is now (a zero-length move is no event);
- ``Lift``: a finger lifted while others stay down, with the ``Down`` of the touch left when
  exactly one is left (a gesture that loses a finger carries on with the other one).

The last finger up, a cancel and a double tap are the machine's shared rules, the same in
every state (``GestureMachine.handle``); they reach no handler.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import NamedTuple

from touchframe.camera import Projection, touch_to_view
from touchframe.gestures.frame_zones import Zone, frame_zone
from touchframe.picking import FaceHit, SphereHit, pick_box, pick_sphere, ray_view_plane
from touchframe.quaternion import Vec3
from touchframe.scene import Scene
from touchframe.settings import Thresholds


class Spot(NamedTuple):
    """Where a finger was at one moment: on the surface (normalized, y down) and in view units
    (y up).  A record keeps one for where its gesture took the finger."""

    x: float
    y: float
    u: float
    v: float


class Touch:
    """A finger the machine follows: where it is now (as ``Spot``) and, as libinput keeps a
    touch's history, its view point before its latest move (``pu``, ``pv``): a drag acts on
    the difference.  The machine moves it in place, so a move, the commonest event, makes no
    new object."""

    __slots__ = ("id", "pu", "pv", "u", "v", "x", "y")

    def __init__(self, ident: int, x: float, y: float, aspect: float) -> None:
        self.id = ident
        self.x, self.y = x, y
        self.u, self.v = self.pu, self.pv = touch_to_view(x, y, aspect)

    def spot(self) -> Spot:
        return Spot(self.x, self.y, self.u, self.v)

    def __repr__(self) -> str:
        return f"Touch({self.id}, x={self.x}, y={self.y})"


class Down(NamedTuple):
    """A finger that lands, and what it lands on.  Also the touch left alone by a lift: a
    gesture that goes on with it takes it as a fresh first touch, where it is now."""

    touch: Touch
    zone: Zone
    face: FaceHit | None
    """The box face under it, in box selection mode and inside the frame; else None."""
    sphere: SphereHit | None
    """The sphere under it, anywhere, when the scene's regions are spheres; else None."""
    grab: Vec3 | None
    """With ``sphere``: the sphere's centre minus the finger's point in the plane through that
    centre parallel to the view (what a drag keeps, so the sphere does not jump); None when
    the finger's ray runs along that plane."""


class Lift(NamedTuple):
    """A finger lifted while others stay down."""

    touch: Touch
    """Where it was last."""
    rest: Down | None
    """The touch left, when exactly one is left; None with several."""


Event = Touch | Down | Lift
"""A gesture event.  A move is the moved ``Touch`` itself, where it is now."""


def classify(touch: Touch, scene: Scene, th: Thresholds, selection_mode: bool | None = None,
             projection: Callable[[], Projection] | None = None) -> Down:
    """What ``touch`` is on in ``scene``: its frame zone, and the selection region under it.
    ``selection_mode``: the touching person's (several people at one wall each have their
    own); None: the scene's. ``projection``: ``scene``'s projection, asked for only where a
    region is hit-tested; the gesture machine passes its ``Context.proj``, built once per scene
    for the whole event, rather than a second one here; None: built here."""
    if selection_mode is None:
        selection_mode = scene.selection_mode
    zone = frame_zone(touch.x, touch.y, th)
    face: FaceHit | None = None
    sphere: SphereHit | None = None
    grab: Vec3 | None = None
    spheres = scene.selection == "spheres"
    if spheres or (selection_mode and zone.where is None):
        proj = scene.projection(th.settings) if projection is None else projection()
        if spheres:
            sphere, grab = _sphere_under(proj, touch, scene)
        else:
            origin, direction = proj.ray(touch.u, touch.v)
            face = pick_box(origin, direction, scene.boxes or ())
    return Down(touch, zone, face, sphere, grab)


def _sphere_under(proj: Projection, touch: Touch, scene: Scene) -> tuple[SphereHit | None, Vec3 | None]:
    spheres = scene.spheres or ()
    origin, direction = proj.ray(touch.u, touch.v)
    hit = pick_sphere(origin, direction, spheres)
    if hit is None:
        return None, None
    center = spheres[hit.sphere].center
    p = ray_view_plane(origin, direction, proj.view_axis(), center)  # view_plane_point's, on this ray
    if p is None:
        return hit, None
    return hit, (center[0] - p[0], center[1] - p[1], center[2] - p[2])


def view_plane_point(proj: Projection, touch: Touch, point: Vec3) -> Vec3 | None:
    """Where the finger's ray meets the plane parallel to the view through ``point``."""
    origin, direction = proj.ray(touch.u, touch.v)
    return ray_view_plane(origin, direction, proj.view_axis(), point)
