"""The scene the gestures edit: camera, three cutting planes, two selection boxes.

Pure state: ``apply(scene, command, settings)`` returns a new ``Scene``.  All clamping lives
here, so no command (however extreme or malformed) can leave the scene invalid: zoom stays in
``[zoom_min, zoom_max]``, the rotation stays a unit quaternion, planes and box centres stay
inside the bounds, non-finite amounts are ignored.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from touchframe import quaternion as qt
from touchframe.camera import Camera, Projection
from touchframe.commands import (
    Command,
    MoveBox,
    MovePlane,
    Pan,
    PlaceBoxes,
    Rotate,
    RotateZ,
    ToggleSelection,
    Zoom,
)
from touchframe.quaternion import Vec3
from touchframe.settings import Settings

AXES = ("x", "y", "z")
AXIS_VECTORS: dict[str, Vec3] = {"x": (1.0, 0.0, 0.0), "y": (0.0, 1.0, 0.0), "z": (0.0, 0.0, 1.0)}

MNI_BRAIN = ((-90.0, 90.0), (-126.0, 90.0), (-72.0, 108.0))
"""Default bounds (RAS+ mm): an adult brain in MNI space, used when no data is loaded."""


@dataclass(frozen=True, slots=True)
class Bounds:
    ranges: tuple[tuple[float, float], tuple[float, float], tuple[float, float]] = MNI_BRAIN
    center: Vec3 = field(init=False, repr=False, compare=False)
    radius: float = field(init=False, repr=False, compare=False)
    """Half the diagonal: the bounding sphere the camera frames at zoom 1."""

    def __post_init__(self) -> None:
        if len(self.ranges) != 3:
            raise ValueError("bounds need three (min, max) ranges")
        for axis, (lo, hi) in zip(AXES, self.ranges, strict=True):
            if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi):
                raise ValueError(f"bounds on {axis} must be finite with min < max, got {lo}, {hi}")
        # Derived once: every projection (one per touch event) needs them.
        object.__setattr__(self, "center", tuple(0.5 * (lo + hi) for lo, hi in self.ranges))
        object.__setattr__(self, "radius",
                           0.5 * math.sqrt(sum((hi - lo) ** 2 for lo, hi in self.ranges)))

    @classmethod
    def parse(cls, text: str) -> Bounds:
        """``xmin,xmax,ymin,ymax,zmin,zmax`` (the CLI's ``--bounds``)."""
        try:
            values = [float(v) for v in text.split(",")]
        except ValueError:
            raise ValueError(f"bounds must be six numbers, got {text!r}") from None
        if len(values) != 6:
            raise ValueError(f"bounds must be six numbers xmin,xmax,ymin,ymax,zmin,zmax, got {text!r}")
        return cls(((values[0], values[1]), (values[2], values[3]), (values[4], values[5])))

    def clamp(self, index: int, value: float) -> float:
        lo, hi = self.ranges[index]
        return min(max(value, lo), hi)

    def contains(self, p: Vec3, tol: float = 1e-9) -> bool:
        return all(lo - tol <= v <= hi + tol for v, (lo, hi) in zip(p, self.ranges, strict=True))


@dataclass(frozen=True, slots=True)
class Box:
    center: Vec3
    size: Vec3

    def half(self) -> Vec3:
        return (0.5 * self.size[0], 0.5 * self.size[1], 0.5 * self.size[2])


def default_boxes(bounds: Bounds) -> tuple[Box, Box]:
    """Two 20 mm cubes either side of the centre: visible at the start, easy to grab."""
    cx, cy, cz = bounds.center
    size = (20.0, 20.0, 20.0)
    return (Box((bounds.clamp(0, cx - 25.0), cy, cz), size),
            Box((bounds.clamp(0, cx + 25.0), cy, cz), size))


@dataclass(frozen=True, slots=True)
class Scene:
    bounds: Bounds = field(default_factory=Bounds)
    camera: Camera = field(default_factory=Camera)
    planes: Vec3 | None = None
    """Positions (mm) of the x, y and z cutting planes; None means the bounds centre."""
    boxes: tuple[Box, ...] | None = None
    selection_mode: bool = False
    aspect: float = 16.0 / 9.0
    """Width / height of the view (the display surface)."""

    def __post_init__(self) -> None:
        if self.planes is None:
            object.__setattr__(self, "planes", self.bounds.center)
        if self.boxes is None:
            object.__setattr__(self, "boxes", default_boxes(self.bounds))

    def projection(self, settings: Settings) -> Projection:
        return Projection(self.camera, self.bounds.center, self.bounds.radius,
                          self.aspect, settings.fov_deg)

    def to_json(self, state: str) -> dict:
        cam = self.camera
        return {
            "state": state,
            "selection_mode": self.selection_mode,
            "camera": {"rotation": list(cam.rotation), "pan": list(cam.pan), "zoom": cam.zoom},
            "planes": dict(zip(AXES, self.planes, strict=True)),  # type: ignore[arg-type]
            "boxes": [{"center": list(b.center), "size": list(b.size)} for b in self.boxes],  # type: ignore[union-attr]
        }


def _clamp_point(bounds: Bounds, p: Vec3) -> Vec3:
    return (bounds.clamp(0, p[0]), bounds.clamp(1, p[1]), bounds.clamp(2, p[2]))


_isfinite = math.isfinite


def _pan(scene: Scene, command: Pan, settings: Settings) -> Scene:
    dx, dy = command
    if not (_isfinite(dx) and _isfinite(dy)):
        return scene
    cam = scene.camera
    limit = 1e3 * scene.bounds.radius  # pans further than this show nothing at all
    px = min(max(cam.pan[0] + dx, -limit), limit)
    py = min(max(cam.pan[1] + dy, -limit), limit)
    return _with_camera(scene, Camera(cam.rotation, (px, py), cam.zoom))


def _zoom(scene: Scene, command: Zoom, settings: Settings) -> Scene:
    factor = command.factor
    if not (_isfinite(factor) and factor > 0.0):
        return scene
    cam = scene.camera
    zoom = min(max(cam.zoom * factor, settings.zoom_min), settings.zoom_max)
    return _with_camera(scene, Camera(cam.rotation, cam.pan, zoom))


def _rotate(scene: Scene, command: Rotate, settings: Settings) -> Scene:
    q = command.q
    if not all(_isfinite(c) for c in q) or not any(q):
        return scene  # a zero quaternion is no rotation at all: ignore, do not reset
    cam = scene.camera
    return _with_camera(scene, Camera(qt.compose(q, cam.rotation), cam.pan, cam.zoom))


def _rotate_z(scene: Scene, command: RotateZ, settings: Settings) -> Scene:
    if not _isfinite(command.angle):
        return scene
    cam = scene.camera
    dq = qt.from_axis_angle((0.0, 0.0, 1.0), command.angle)
    return _with_camera(scene, Camera(qt.compose(dq, cam.rotation), cam.pan, cam.zoom))


def _move_plane(scene: Scene, command: MovePlane, settings: Settings) -> Scene:
    i = AXES.index(command.axis)
    if not _isfinite(command.delta):
        return scene
    planes = list(scene.planes)  # type: ignore[arg-type]
    planes[i] = scene.bounds.clamp(i, planes[i] + command.delta)
    return Scene(scene.bounds, scene.camera, tuple(planes), scene.boxes,  # type: ignore[arg-type]
                 scene.selection_mode, scene.aspect)


def _move_box(scene: Scene, command: MoveBox, settings: Settings) -> Scene:
    delta = command.delta
    if not all(_isfinite(c) for c in delta):
        return scene
    boxes = list(scene.boxes)  # type: ignore[arg-type]
    b = boxes[command.index]
    c = (b.center[0] + delta[0], b.center[1] + delta[1], b.center[2] + delta[2])
    boxes[command.index] = Box(_clamp_point(scene.bounds, c), b.size)
    return Scene(scene.bounds, scene.camera, scene.planes, tuple(boxes), scene.selection_mode,
                 scene.aspect)


def _place_boxes(scene: Scene, command: PlaceBoxes, settings: Settings) -> Scene:
    boxes = list(scene.boxes)  # type: ignore[arg-type]
    for i, c in enumerate(command.centers):
        if c is not None and all(_isfinite(v) for v in c):
            boxes[i] = Box(_clamp_point(scene.bounds, c), boxes[i].size)
    return Scene(scene.bounds, scene.camera, scene.planes, tuple(boxes), scene.selection_mode,
                 scene.aspect)


def _toggle_selection(scene: Scene, command: ToggleSelection, settings: Settings) -> Scene:
    return Scene(scene.bounds, scene.camera, scene.planes, scene.boxes, not scene.selection_mode,
                 scene.aspect)


def _with_camera(scene: Scene, camera: Camera) -> Scene:
    return Scene(scene.bounds, camera, scene.planes, scene.boxes, scene.selection_mode,
                 scene.aspect)


_APPLY = {Pan: _pan, Zoom: _zoom, Rotate: _rotate, RotateZ: _rotate_z, MovePlane: _move_plane,
          MoveBox: _move_box, PlaceBoxes: _place_boxes, ToggleSelection: _toggle_selection}


def apply(scene: Scene, command: Command, settings: Settings) -> Scene:
    """The scene after one command (the input scene is not changed).

    Runs once per command in the hottest loop of a replay, so it dispatches on the type and
    builds the new records directly instead of through ``dataclasses.replace`` (3x slower).
    """
    handler = _APPLY.get(type(command))
    if handler is None:
        raise TypeError(f"not a scene command: {command!r}")
    return handler(scene, command, settings)  # type: ignore[operator]
