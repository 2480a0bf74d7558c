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


class Zoom(NamedTuple):
    factor: float
    """Multiply the magnification by this (> 1 is closer)."""


class Rotate(NamedTuple):
    q: Quat
    """Pre-multiply the camera rotation (a rotation in view coordinates)."""


class RotateZ(NamedTuple):
    angle: float
    """Radians about the view axis, counter-clockwise as seen by the user."""


class MovePlane(NamedTuple):
    axis: str
    delta: float
    """Millimetres along the world axis ``axis`` (x, y or z)."""


class MoveBox(NamedTuple):
    index: int  # type: ignore[assignment]  # shadows tuple.index; the traces' key is "index"
    delta: Vec3
    mode: str
    """``normal`` (along the touched face's normal) or ``view`` (parallel to the view)."""


class PlaceBoxes(NamedTuple):
    centers: tuple[Vec3 | None, ...]
    """New centre per box, or None where that touch's ray hit no cutting plane."""


class MoveSphere(NamedTuple):
    index: int  # type: ignore[assignment]  # shadows tuple.index; the traces' key is "index"
    delta: Vec3
    """World mm, parallel to the view plane (the finger's travel at the sphere's depth)."""


class PlaceSpheres(NamedTuple):
    centers: tuple[Vec3 | None, ...]
    """New centre per sphere, or None where that touch's ray hit no cutting plane."""


class ResizeSphere(NamedTuple):
    index: int  # type: ignore[assignment]  # shadows tuple.index; the traces' key is "index"
    factor: float
    """Multiply the radius by this (the scene clamps it to the settings' sphere radii)."""


class ToggleSelection(NamedTuple):
    """Selection mode on or off (no fields)."""


Command = (Pan | Zoom | Rotate | RotateZ | MovePlane | MoveBox | PlaceBoxes | MoveSphere
           | PlaceSpheres | ResizeSphere | ToggleSelection)


COMMAND_NAMES: dict[type, str] = {
    Pan: "pan", Zoom: "zoom", Rotate: "rotate", RotateZ: "rotate_z", MovePlane: "move_plane",
    MoveBox: "move_box", PlaceBoxes: "place_boxes", MoveSphere: "move_sphere",
    PlaceSpheres: "place_spheres", ResizeSphere: "resize_sphere", ToggleSelection: "toggle_selection",
}
"""Each command's name in a trace.  A mapping, not a ``name = ...`` line in each class: in a
``NamedTuple`` body a type checker reads every assignment as a field declaration."""


def command_json(command: Command, t: float) -> dict[str, Any]:
    """The trace form: ``{"t": ..., "command": name, <fields>}``."""
    out: dict[str, Any] = {"t": t, "command": COMMAND_NAMES[type(command)]}
    for key, value in zip(command._fields, command, strict=True):
        if isinstance(value, tuple):
            value = [list(v) if isinstance(v, tuple) else v for v in value]
        out[key] = value
    return out
