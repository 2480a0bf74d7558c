"""The scene the gestures edit: camera, three cutting planes, two selection boxes or spheres.

Pure state: ``apply(scene, command, settings)`` returns a new ``Scene`` (``apply_all`` does
the same for a run of commands, such as one touch event's).  All clamping lives here, so no
command (however extreme or malformed) can leave the scene invalid: zoom stays in
``[zoom_min, zoom_max]``, the rotation stays a unit quaternion, planes and box centres stay
inside the bounds, sphere radii stay in ``[sphere_radius_min_mm, sphere_radius_max_mm]``,
non-finite amounts are ignored.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass, field, replace
from typing import Any

from touchframe import quaternion as qt
from touchframe.camera import Camera, Projection
from touchframe.quaternion import Vec3
from touchframe.scene_commands import (
    Command,
    MoveBox,
    MovePlane,
    MoveSphere,
    Pan,
    PlaceBoxes,
    PlaceSpheres,
    ResizeSphere,
    Rotate,
    RotateZ,
    ToggleSelection,
    Zoom,
)
from touchframe.settings import Settings

AXES = ("x", "y", "z")
AXIS_VECTORS: dict[str, Vec3] = {"x": (1.0, 0.0, 0.0), "y": (0.0, 1.0, 0.0), "z": (0.0, 0.0, 1.0)}

def clamp(value: float, lo: float, hi: float) -> float:
    """``min(max(value, lo), hi)``, the same value in every case (NaN and signed zeros too:
    the same comparisons in the same order) at a third of the cost: the builtins parse
    keyword arguments on every call, and this runs for most touch events."""
    value = lo if lo > value else value
    return hi if hi < value else value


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
        return clamp(value, lo, hi)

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
class Sphere:
    """A spherical region of interest: the expert's request in the thesis's evaluation (the
    packages he used drag spheres parallel to the view plane, easier than box faces)."""

    center: Vec3
    radius: float


SELECTIONS = ("boxes", "spheres")
"""The selection shapes: two boxes (the thesis) or two spheres (``[style] selection``)."""
DEFAULT_SPHERE_RADIUS = 10.0
"""mm: the same extent as the default 20 mm boxes."""


def default_spheres(bounds: Bounds) -> tuple[Sphere, Sphere]:
    """Two 10 mm spheres where the default boxes are."""
    return tuple(Sphere(b.center, DEFAULT_SPHERE_RADIUS) for b in default_boxes(bounds))  # type: ignore[return-value]


@dataclass(frozen=True)  # no slots: apply_all builds one per touch event (see _record)
class Scene:
    bounds: Bounds = field(default_factory=Bounds)
    camera: Camera = field(default_factory=Camera)
    # planes, boxes and spheres are always set once built: None (the default) is only what
    # the constructor takes for "the default for these bounds" (``__post_init__``), so they are
    # typed as what they hold and readers need no None check.
    planes: Vec3 = None  # type: ignore[assignment]
    """Positions (mm) of the x, y and z cutting planes; None (the default) means the bounds centre."""
    boxes: tuple[Box, ...] = None  # type: ignore[assignment]
    selection_mode: bool = False
    aspect: float = 16.0 / 9.0
    """Width / height of the view (the display surface)."""
    spheres: tuple[Sphere, ...] = None  # type: ignore[assignment]
    selection: str = "boxes"
    """Which regions select fibers in selection mode: ``boxes`` or ``spheres`` (``SELECTIONS``);
    both pairs are kept, only this one is shown and edited."""

    def __post_init__(self) -> None:
        if self.planes is None:
            object.__setattr__(self, "planes", self.bounds.center)
        if self.boxes is None:
            object.__setattr__(self, "boxes", default_boxes(self.bounds))
        if self.spheres is None:
            object.__setattr__(self, "spheres", default_spheres(self.bounds))
        if self.selection not in SELECTIONS:
            raise ValueError(f"selection must be one of {', '.join(SELECTIONS)}, got {self.selection!r}")

    @property
    def regions(self) -> tuple[Box, ...] | tuple[Sphere, ...]:
        """The selection regions in use (``selection``): fibers through all of them are shown."""
        return self.spheres if self.selection == "spheres" else self.boxes

    def projection(self, settings: Settings) -> Projection:
        return Projection(self.camera, self.bounds.center, self.bounds.radius,
                          self.aspect, settings.fov_deg)

    def to_json(self, state: str) -> dict:
        return {
            "state": state,
            "selection_mode": self.selection_mode,
            "camera": self.camera.to_json(),
            "planes": dict(zip(AXES, self.planes, strict=True)),
            "boxes": [{"center": list(b.center), "size": list(b.size)} for b in self.boxes],
            "spheres": [{"center": list(s.center), "radius": s.radius} for s in self.spheres],
            "selection": self.selection,
        }


def _clamp_point(bounds: Bounds, p: Vec3) -> Vec3:
    return (bounds.clamp(0, p[0]), bounds.clamp(1, p[1]), bounds.clamp(2, p[2]))


_isfinite = math.isfinite
_new = object.__new__
_setattr = object.__setattr__
_compose = qt.compose


def _record(cls: type, fields: dict[str, Any]) -> Any:
    """An instance of the frozen dataclass ``cls`` with these field values (every field, each
    valid), made the way ``copy`` and ``pickle`` make one: its ``__dict__`` set in one step.
    ``cls(...)`` sets every field through ``object.__setattr__`` (the frozen dataclass way),
    about 1,300 machine instructions a field on CPython 3.11: a Camera and a Scene per touch
    event cost more than the rest of the event's scene update.  The result is the same:
    equal, hashable, ``dataclasses.replace``-able, still frozen."""
    obj: Any = _new(cls)
    _setattr(obj, "__dict__", fields)
    return obj


class _Edit:
    """One scene's planes, regions and selection mode being changed by a run of commands, as
    plain mutable fields (the camera's are ``apply_all``'s locals).

    Every command of a run edits these fields in order; ``done()`` builds the new ``Scene``
    once.  Building frozen records is most of what a command costs, so a run costs one record
    instead of one per command, and each command still sees the result of the previous one,
    exactly as ``apply`` called once per command would.
    """

    __slots__ = ("boxes", "planes", "scene", "selection_mode", "spheres")

    def __init__(self, scene: Scene) -> None:
        self.scene = scene
        self.planes = scene.planes
        self.boxes = scene.boxes
        self.spheres = scene.spheres
        self.selection_mode = scene.selection_mode

    def done(self, cam: Camera) -> Scene:
        scene = self.scene
        if (cam is scene.camera and self.planes is scene.planes and self.boxes is scene.boxes
                and self.spheres is scene.spheres and self.selection_mode is scene.selection_mode):
            return scene  # every command was ignored (non-finite amounts)
        return _scene(scene, cam, self.planes, self.boxes, self.spheres, self.selection_mode)


def _scene(scene: Scene, cam: Camera, planes: Vec3, boxes: tuple[Box, ...], spheres: tuple[Sphere, ...],
           selection_mode: bool) -> Scene:
    """``scene`` with these camera, planes, regions and selection mode: the one way ``apply_all``
    builds a new Scene (a camera-only run and an ``_Edit`` alike)."""
    return _record(Scene, {"bounds": scene.bounds, "camera": cam, "planes": planes,
                           "boxes": boxes, "selection_mode": selection_mode,
                           "aspect": scene.aspect, "spheres": spheres,
                           "selection": scene.selection})


def _move_plane(edit: _Edit, command: MovePlane, settings: Settings) -> None:
    i = AXES.index(command.axis)
    if not _isfinite(command.delta):
        return
    planes = list(edit.planes)
    planes[i] = edit.scene.bounds.clamp(i, planes[i] + command.delta)
    edit.planes = (planes[0], planes[1], planes[2])


def _move_region(edit: _Edit, kind: str, index: int, delta: Vec3) -> None:
    """Box or sphere ``index`` of ``edit.<kind>`` moved by ``delta`` (clamped to the bounds):
    both shapes move the same way, only their extent (size, radius) differs and stays."""
    if not all(_isfinite(c) for c in delta):
        return
    regions = list(getattr(edit, kind))
    r = regions[index]
    c = (r.center[0] + delta[0], r.center[1] + delta[1], r.center[2] + delta[2])
    regions[index] = replace(r, center=_clamp_point(edit.scene.bounds, c))
    setattr(edit, kind, tuple(regions))


def _place_regions(edit: _Edit, kind: str, centers: tuple[Vec3 | None, ...]) -> None:
    """Each region of ``edit.<kind>`` whose touch hit a cutting plane moved to that point."""
    regions = list(getattr(edit, kind))
    for i, c in enumerate(centers):
        if c is not None and all(_isfinite(v) for v in c):
            regions[i] = replace(regions[i], center=_clamp_point(edit.scene.bounds, c))
    setattr(edit, kind, tuple(regions))


def _move_box(edit: _Edit, command: MoveBox, settings: Settings) -> None:
    _move_region(edit, "boxes", command.index, command.delta)


def _place_boxes(edit: _Edit, command: PlaceBoxes, settings: Settings) -> None:
    _place_regions(edit, "boxes", command.centers)


def _move_sphere(edit: _Edit, command: MoveSphere, settings: Settings) -> None:
    _move_region(edit, "spheres", command.index, command.delta)


def _place_spheres(edit: _Edit, command: PlaceSpheres, settings: Settings) -> None:
    _place_regions(edit, "spheres", command.centers)


def _resize_sphere(edit: _Edit, command: ResizeSphere, settings: Settings) -> None:
    factor = command.factor
    if not (_isfinite(factor) and factor > 0.0):
        return
    spheres = list(edit.spheres)
    s = spheres[command.index]
    radius = clamp(s.radius * factor, settings.sphere_radius_min_mm, settings.sphere_radius_max_mm)
    spheres[command.index] = Sphere(s.center, radius)
    edit.spheres = tuple(spheres)


def _toggle_selection(edit: _Edit, command: ToggleSelection, settings: Settings) -> None:
    edit.selection_mode = not edit.selection_mode


_APPLY = {MovePlane: _move_plane, MoveBox: _move_box, PlaceBoxes: _place_boxes,
          MoveSphere: _move_sphere, PlaceSpheres: _place_spheres, ResizeSphere: _resize_sphere,
          ToggleSelection: _toggle_selection}
"""The commands that change the scene but not its camera (``_Edit``)."""


def apply_all(scene: Scene, commands: Iterable[Command], settings: Settings,
              skip: type | None = None) -> Scene:
    """The scene after ``commands``, in order (the input scene is not changed): the same
    result, bit for bit, as ``apply`` once per command, built once (see ``_Edit``).
    ``skip``: a type of record among ``commands`` that is no command and is passed over (the
    gesture machine's output has its transitions in it); anything else is a ``TypeError``.

    This runs for every touch event of a replay or the app, the hottest loop of the
    interaction core: the camera commands (nearly every event's) change local variables,
    with no call per command; the others go through an ``_Edit``, made only for them; and
    records are built directly rather than through ``dataclasses.replace`` (3x slower).
    Non-finite amounts, and a zero quaternion (no rotation at all), are ignored.
    """
    cam = scene.camera
    rotation = cam.rotation
    pan_x, pan_y = cam.pan
    zoom = cam.zoom
    moved = False
    edit = None
    command: Any  # dispatched on ``kind is ...`` below, which a type checker does not narrow by
    for command in commands:
        kind = type(command)
        if kind is Pan:
            dx, dy = command
            if _isfinite(dx) and _isfinite(dy):
                limit = 1e3 * scene.bounds.radius  # pans further than this show nothing at all
                low = -limit
                pan_x += dx  # clamp(pan_x + dx, low, limit), written out: most events
                pan_x = low if low > pan_x else pan_x
                pan_x = limit if limit < pan_x else pan_x
                pan_y += dy
                pan_y = low if low > pan_y else pan_y
                pan_y = limit if limit < pan_y else pan_y
                moved = True
        elif kind is skip:
            continue
        elif kind is Rotate:
            w, x, y, z = q = command.q
            if _isfinite(w) and _isfinite(x) and _isfinite(y) and _isfinite(z) and any(q):
                rotation = _compose(q, rotation)
                moved = True
        elif kind is Zoom:
            factor = command.factor
            if _isfinite(factor) and factor > 0.0:
                zoom = clamp(zoom * factor, settings.zoom_min, settings.zoom_max)
                moved = True
        elif kind is RotateZ:
            if _isfinite(command.angle):
                rotation = _compose(qt.from_axis_angle((0.0, 0.0, 1.0), command.angle), rotation)
                moved = True
        else:
            handler = _APPLY.get(kind)
            if handler is None:
                raise TypeError(f"not a scene command: {command!r}")
            if edit is None:
                edit = _Edit(scene)
            handler(edit, command, settings)  # type: ignore[operator]
    if moved:
        cam = _record(Camera, {"rotation": rotation, "pan": (pan_x, pan_y), "zoom": zoom})
    if edit is not None:
        return edit.done(cam)
    if not moved:
        return scene
    return _scene(scene, cam, scene.planes, scene.boxes, scene.spheres, scene.selection_mode)


def apply(scene: Scene, command: Command, settings: Settings) -> Scene:
    """The scene after one command (the input scene is not changed)."""
    return apply_all(scene, (command,), settings)
