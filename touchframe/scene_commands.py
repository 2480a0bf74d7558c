"""What the gesture machine asks of the scene: small immutable command records.

Commands are *incremental* (a pan by dx, a zoom by a factor, a rotation by a quaternion)
so that several gestures can feed one scene and a trace can be summed.  Amounts are in world
millimetres and radians; the machine converts finger travel with the current camera.
"""

from __future__ import annotations

from typing import Any, NamedTuple

from touchframe.quaternion import Quat, Vec3


class Pan(NamedTuple):
    dx: float
    dy: float
    """Millimetres in the view plane (x right, y up)."""
    name = "pan"


class Zoom(NamedTuple):
    factor: float
    """Multiply the magnification by this (> 1 is closer)."""
    name = "zoom"


class Rotate(NamedTuple):
    q: Quat
    """Pre-multiply the camera rotation (a rotation in view coordinates)."""
    name = "rotate"


class RotateZ(NamedTuple):
    angle: float
    """Radians about the view axis, counter-clockwise as seen by the user."""
    name = "rotate_z"


class MovePlane(NamedTuple):
    axis: str
    delta: float
    """Millimetres along the world axis ``axis`` (x, y or z)."""
    name = "move_plane"


class MoveBox(NamedTuple):
    index: int
    delta: Vec3
    mode: str
    """``normal`` (along the touched face's normal) or ``view`` (parallel to the view)."""
    name = "move_box"


class PlaceBoxes(NamedTuple):
    centers: tuple[Vec3 | None, ...]
    """New centre per box, or None where that touch's ray hit no cutting plane."""
    name = "place_boxes"


class MoveSphere(NamedTuple):
    index: int
    delta: Vec3
    """World mm, parallel to the view plane (the finger's travel at the sphere's depth)."""
    name = "move_sphere"


class PlaceSpheres(NamedTuple):
    centers: tuple[Vec3 | None, ...]
    """New centre per sphere, or None where that touch's ray hit no cutting plane."""
    name = "place_spheres"


class ResizeSphere(NamedTuple):
    index: int
    factor: float
    """Multiply the radius by this (the scene clamps it to the settings' sphere radii)."""
    name = "resize_sphere"


class ToggleSelection(NamedTuple):
    name = "toggle_selection"


Command = (Pan | Zoom | Rotate | RotateZ | MovePlane | MoveBox | PlaceBoxes | MoveSphere
           | PlaceSpheres | ResizeSphere | ToggleSelection)


def command_json(command: Command, t: float) -> dict[str, Any]:
    """The trace form: ``{"t": ..., "command": name, <fields>}``."""
    out: dict[str, Any] = {"t": t, "command": command.name}
    for key, value in zip(command._fields, command, strict=True):
        if isinstance(value, tuple):
            value = [list(v) if isinstance(v, tuple) else v for v in value]
        out[key] = value
    return out
