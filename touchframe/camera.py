"""The camera and the one projection every stage agrees on.

Model: the scene's bounding sphere (centre ``c``, radius ``R``) is seen by a perspective
camera at distance ``D = R / sin(fov/2)``, so at zoom 1 the whole scene fits the view height.
Zoom is a *magnification* (focal length times ``zoom``), not a dolly, so the eye never enters
the data and any zoom in ``[zoom_min, zoom_max]`` stays well conditioned.

    view = rotate(q, p - c) + (pan_x, pan_y, -D)          # view: x right, y up, z to the eye
    u, v = f * view.xy / -view.z,   f = zoom / tan(fov/2)   # "view units"

View units are isotropic screen coordinates: v runs -1 (bottom) to 1 (top), u runs
-aspect to aspect.  A touch (x, y) in [0,1]^2 (y down) maps to u = (2x-1)*aspect, v = 1-2y.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from touchframe import quaternion as qt
from touchframe.quaternion import Quat, Vec3


@dataclass(frozen=True)  # no slots: scene.apply_all builds one per touch event (see there)
class Camera:
    rotation: Quat = qt.IDENTITY
    """World-to-view rotation.  Identity looks down on the brain from above (superior):
    x (right) to the right, y (anterior) up."""
    pan: tuple[float, float] = (0.0, 0.0)
    """Millimetres in the view plane, x right, y up."""
    zoom: float = 1.0

    def to_json(self) -> dict:
        """The camera as ``replay --final`` writes it and a touch log's header records it."""
        return {"rotation": list(self.rotation), "pan": list(self.pan), "zoom": self.zoom}


def finite_number(value: object) -> bool:
    """A JSON number that is finite (an int or a float, never a bool, NaN or an infinity)."""
    return isinstance(value, int | float) and not isinstance(value, bool) and math.isfinite(value)


def camera_from_json(obj: object) -> Camera:
    """The ``Camera`` of a ``{"rotation", "pan", "zoom"}`` object (``Camera.to_json``; pan and
    zoom may be left out). Camera JSON comes from files people pass and logs people edit, so a
    bad value is a ``ValueError`` whose message says which key and what it got, for the caller to
    put in its one-line error."""
    if not isinstance(obj, dict):
        raise ValueError("camera must be a JSON object with rotation, pan, zoom")
    rotation, pan, zoom = obj.get("rotation"), obj.get("pan", [0.0, 0.0]), obj.get("zoom", 1.0)
    if not (isinstance(rotation, list) and len(rotation) == 4 and all(map(finite_number, rotation))
            and any(rotation)):
        raise ValueError(f"camera.rotation must be 4 finite numbers (w, x, y, z), got {rotation!r}"[:200])
    if not (isinstance(pan, list) and len(pan) == 2 and all(map(finite_number, pan))):
        raise ValueError(f"camera.pan must be 2 finite numbers (mm), got {pan!r}"[:200])
    if not (finite_number(zoom) and zoom > 0):
        raise ValueError(f"camera.zoom must be a positive number, got {zoom!r}"[:200])
    return Camera(qt.normalize(tuple(float(c) for c in rotation)),  # type: ignore[arg-type]
                  (float(pan[0]), float(pan[1])), float(zoom))


def mm_per_unit_at_zoom_1(radius: float, fov_deg: float) -> float:
    """``Projection.mm_per_unit`` times the zoom: it depends on the bounds and the field of
    view only, so a caller that needs it for every touch event can compute it once (the
    gesture machine does) and divide by the zoom, with the same result to the last bit."""
    half = math.radians(fov_deg) * 0.5
    return radius / math.sin(half) * math.tan(half)


def touch_to_view(x: float, y: float, aspect: float) -> tuple[float, float]:
    return (2.0 * x - 1.0) * aspect, 1.0 - 2.0 * y


@dataclass(frozen=True, slots=True)
class Projection:
    """Camera + bounds + surface aspect: everything needed to map between screen and world."""

    camera: Camera
    center: Vec3
    radius: float
    aspect: float
    fov_deg: float

    @property
    def tan_half(self) -> float:
        return math.tan(math.radians(self.fov_deg) * 0.5)

    @property
    def distance(self) -> float:
        return self.radius / math.sin(math.radians(self.fov_deg) * 0.5)

    @property
    def mm_per_unit(self) -> float:
        """World mm per view unit in the plane through the scene centre (where pans and
        drags are measured, so an object at the centre follows the finger exactly)."""
        return mm_per_unit_at_zoom_1(self.radius, self.fov_deg) / self.camera.zoom

    def axis_on_screen(self, axis: Vec3) -> tuple[float, float]:
        """Screen direction (u, v) of a world direction; its length is the sine of the angle
        between the direction and the view axis (1: in the view plane, 0: along the view)."""
        x, y, _ = qt.rotate(self.camera.rotation, axis)
        return x, y

    def view_to_world_direction(self, du: float, dv: float) -> Vec3:
        return qt.rotate(qt.conjugate(self.camera.rotation), (du, dv, 0.0))

    def view_axis(self) -> Vec3:
        """World direction of the view axis (towards the eye): the normal of every plane
        parallel to the view, where a sphere is dragged."""
        return qt.rotate(qt.conjugate(self.camera.rotation), (0.0, 0.0, 1.0))

    def ray(self, u: float, v: float) -> tuple[Vec3, Vec3]:
        """World-space eye position and (unit) direction through view point (u, v)."""
        f = self.camera.zoom / self.tan_half
        inv = qt.conjugate(self.camera.rotation)
        px, py = self.camera.pan
        ex, ey, ez = qt.rotate(inv, (-px, -py, self.distance))
        cx, cy, cz = self.center
        dx, dy, dz = qt.rotate(inv, (u / f, v / f, -1.0))
        n = math.sqrt(dx * dx + dy * dy + dz * dz)
        return (ex + cx, ey + cy, ez + cz), (dx / n, dy / n, dz / n)

    def world_to_view(self, p: Vec3) -> tuple[float, float, float]:
        """(u, v, depth): view units and distance in front of the eye (> 0 is visible)."""
        cx, cy, cz = self.center
        x, y, z = qt.rotate(self.camera.rotation, (p[0] - cx, p[1] - cy, p[2] - cz))
        px, py = self.camera.pan
        x += px
        y += py
        depth = self.distance - z
        f = self.camera.zoom / self.tan_half
        if depth <= 0.0:
            return math.nan, math.nan, depth
        return f * x / depth, f * y / depth, depth
