"""The hierarchical frame-border gesture machine.

``GestureMachine.handle(event, scene)`` takes one clean ``TouchEvent`` and the current scene
(read only: for the camera scale and hit tests) and returns what happened, in order:
``Transition`` records and scene commands.  The caller applies the commands.  No clock, no
I/O: replaying the same events gives the same output, bit for bit.

One handler per state (``_on_<state>``) says what each event does there; the shared rules are
in ``handle`` (cancel, last touch up) and ``_restart`` (re-classify a remaining touch).
The diagram in ``states.py`` is the spec (with the rule for two touches on the frame and
for touches the pipeline still holds back).  ``overlay()`` is the machine's second output:
the hints a renderer draws for the current state, read once per frame.
"""

from __future__ import annotations

import logging
import math
from typing import NamedTuple

from touchframe import quaternion as qt
from touchframe.camera import Projection, mm_per_unit_at_zoom_1, touch_to_view
from touchframe.events import CANCEL, DOUBLE_TAP, DOWN, MOVE, UP, TouchEvent, record
from touchframe.gestures.frame_zones import CORNER, EDGE, Zone, frame_zone
from touchframe.gestures.overlay import Overlay, PlaneLine
from touchframe.gestures.planes import choose_plane, plane_lines
from touchframe.gestures.states import State
from touchframe.picking import FaceHit, SphereHit, pick_box, pick_sphere, ray_planes, ray_view_plane
from touchframe.scene import AXES, Scene, clamp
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
from touchframe.settings import Settings, Thresholds
from touchframe.touch_surface import Surface

_TINY = 1e-12
log = logging.getLogger(__name__)


class Transition(NamedTuple):
    source: State
    target: State
    touch: int
    reason: str


class _Touch:
    """A finger the machine follows: where it went down (the anchor) and where it is."""

    __slots__ = ("id", "u", "u0", "v", "v0", "x", "x0", "y", "y0")

    def __init__(self, ident: int, x: float, y: float, aspect: float) -> None:
        self.id = ident
        self.x = self.x0 = x
        self.y = self.y0 = y
        self.u, self.v = touch_to_view(x, y, aspect)
        self.u0, self.v0 = self.u, self.v

    def anchor(self) -> None:
        self.x0, self.y0, self.u0, self.v0 = self.x, self.y, self.u, self.v


class GestureMachine:
    def __init__(self, settings: Settings, surface: Surface) -> None:
        self.settings = settings
        self.th: Thresholds = settings.resolve(surface)
        self.aspect = surface.aspect
        self._ball_radius = settings.trackball_radius * min(1.0, self.aspect)  # view units
        self.state = State.Idle
        self.touches: dict[int, _Touch] = {}
        self.first: _Touch | None = None
        self.second: _Touch | None = None
        # per-gesture context
        self.region: Zone | None = None
        self.prev = (0.0, 0.0)  # last (u, v) or last amount, per gesture
        self.prev2 = (0.0, 0.0)
        self.lines: tuple[PlaneLine, ...] = ()
        self.plane: PlaneLine | None = None
        self.face: FaceHit | None = None
        self.sphere: SphereHit | None = None
        self.grab = (0.0, 0.0, 0.0)  # SphereDrag: sphere centre minus the finger's view-plane point
        self.resize = (0.0, 0.0)  # SphereResize: (radius, finger distance) when it started
        self._out: list[Transition | Command] = []
        self._scene: Scene | None = None
        self._proj: Projection | None = None
        self._mpu_radius = math.nan  # bounds radius that _mpu_1 was computed for
        self._mpu_1 = math.nan
        self._handlers = {state: getattr(self, name) for state, name in _HANDLERS.items()}
        self._handler = self._handlers[self.state]  # the current state's, kept by _enter
        self._holding = False  # this event's ``holding`` (see ``handle``)

    # ------------------------------------------------------------------ entry point
    def handle(self, e: TouchEvent, scene: Scene, holding: bool = False) -> list[Transition | Command]:
        """What ``e`` does.  ``holding``: the input pipeline is holding back a contact that went
        down (the ghost filter's wait): a frame gesture neither decides nor acts until that
        contact's fate is known, since a second touch on the frame makes it Invalid."""
        self._out = out = []
        self._scene = scene
        self._proj = None
        self._holding = holding
        _, ident, kind, x, y = e  # one unpack: cheaper than reading the fields by name
        if kind == MOVE:  # most events: tested first
            touch = self.touches.get(ident)
            if touch is None:
                return out  # an event for a touch this machine never saw
            if touch.x == x and touch.y == y:
                return out  # a zero-length move changes nothing, in any state
            touch.x, touch.y = x, y
            touch.u, touch.v = touch_to_view(x, y, self.aspect)
        elif kind == DOWN:
            if ident in self.touches:
                return out  # cannot happen after the pipeline; never let it corrupt state
            touch = _Touch(ident, x, y, self.aspect)
            self.touches[ident] = touch
        elif kind == UP:
            touch = self.touches.pop(ident, None)  # type: ignore[assignment]
            if touch is None:
                return out
            if not self.touches:
                self.first = self.second = None
                self._enter(State.Idle, ident, "released")
                return out
        elif kind == CANCEL:
            self.touches.clear()
            self.first = self.second = None
            if self.state is not State.Idle:
                self._enter(State.Idle, 0, "cancel")
            return out
        elif kind == DOUBLE_TAP:
            if self.state is State.Idle:
                out.append(ToggleSelection())
            return out
        else:
            return out  # single taps have no meaning in this interface (yet)
        self._handler(kind, touch)
        return out

    # ------------------------------------------------------------------ helpers
    @property
    def proj(self) -> Projection:
        if self._proj is None:
            self._proj = self._scene.projection(self.settings)  # type: ignore[union-attr]
        return self._proj

    @property
    def mpu(self) -> float:
        """``proj.mm_per_unit`` without building the projection: pans and drags need it on
        every move, and only the zoom changes it while the bounds stay."""
        scene = self._scene
        radius = scene.bounds.radius  # type: ignore[union-attr]
        if radius != self._mpu_radius:
            self._mpu_radius = radius
            self._mpu_1 = mm_per_unit_at_zoom_1(radius, self.settings.fov_deg)
        return self._mpu_1 / scene.camera.zoom  # type: ignore[union-attr]

    def _enter(self, target: State, touch: int, reason: str) -> None:
        if target is not self.state:
            self._out.append(Transition(self.state, target, touch, reason))
            log.debug("%s -> %s (touch %d: %s)", self.state.value, target.value, touch, reason)
            self.state = target
            self._handler = self._handlers[target]

    def _mm(self, t: _Touch) -> tuple[float, float]:
        """Travel since the anchor in surface millimetres (x right, y down)."""
        return (t.x - t.x0) * self.th.width_mm, (t.y - t.y0) * self.th.height_mm

    def _restart(self, touch: _Touch, reason: str) -> None:
        """Make ``touch`` the only gesture touch, classified where it is now."""
        touch.anchor()
        self.first, self.second = touch, None
        self.prev = (touch.u, touch.v)
        self.region = region = frame_zone(touch.x, touch.y, self.th)
        if region.kind == CORNER:
            self.prev = (0.0, 0.0)
            self._enter(State.Zoom, touch.id, f"{reason}: corner {region.where}")
        elif region.kind == EDGE:
            self._enter(State.Border, touch.id, f"{reason}: edge {region.where}")
        else:
            face = None
            scene = self._scene
            if scene.selection_mode:  # type: ignore[union-attr]
                origin, direction = self.proj.ray(touch.u, touch.v)
                if scene.selection == "spheres":  # type: ignore[union-attr]
                    hit = pick_sphere(origin, direction, scene.spheres)  # type: ignore[union-attr,arg-type]
                    if hit is not None and self._grab_sphere(hit, touch):
                        self._enter(State.SphereDrag, touch.id, f"{reason}: sphere {hit.sphere + 1}")
                        return
                else:
                    face = pick_box(origin, direction, scene.boxes)  # type: ignore[union-attr,arg-type]
            self.face = face
            if face is not None:
                self._enter(State.BoxDrag, touch.id, f"{reason}: box {face.box + 1} face "
                                                     f"{'-+'[face.sign > 0]}{AXES[face.axis]}")
            else:
                self._enter(State.Trackball, touch.id, f"{reason}: inside")

    def _lost_finger(self, touch: _Touch) -> None:
        """``touch`` lifted while others stay down.  An ignored extra touch changes nothing;
        when a gesture finger lifts, a single remaining touch carries on, re-classified where
        it is now; with several remaining there is no gesture to continue."""
        if touch is not self.first and touch is not self.second:
            return
        if len(self.touches) == 1:
            self._restart(next(iter(self.touches.values())), "finger lifted")
        else:
            self.first = self.second = None
            self._enter(State.Invalid, touch.id, "gesture finger lifted among extra touches")

    def _frame_gesture_down(self, touch: _Touch) -> None:
        """Another finger during Translate, RotateZ or Zoom: on the frame it is Invalid, as two
        frame touches are whenever they come (the gesture keeps what it did before); inside it
        is ignored and the gesture goes on."""
        region = frame_zone(touch.x, touch.y, self.th)
        if region.kind != "inside":
            self._enter(State.Invalid, touch.id, f"touch on the frame during {self.state.value} "
                                                 f"({self.region.where} + {region.where})")  # type: ignore[union-attr]

    def _second_down(self, touch: _Touch) -> bool:
        """Common start of a two-touch state; False means the touch is an extra one."""
        if len(self.touches) > 2:
            self._enter(State.Invalid, touch.id, "more than two touches")
            return False
        self.second = touch
        return True

    # ------------------------------------------------------------------ Idle
    def _on_idle(self, kind: str, touch: _Touch) -> None:
        if kind == DOWN:
            self._restart(touch, "down")

    # ------------------------------------------------------------------ one touch
    def _on_trackball(self, kind: str, touch: _Touch) -> None:
        if kind == DOWN:
            if not self._second_down(touch):
                return
            region = frame_zone(touch.x, touch.y, self.th)
            if region.kind != "inside":
                self._enter(State.Invalid, touch.id, f"trackball + touch on the frame ({region.where})")
            elif self._scene.selection_mode:  # type: ignore[union-attr]
                if self._scene.selection == "spheres":  # type: ignore[union-attr]
                    self._enter(State.SpherePlace, touch.id, "second touch inside, sphere selection")
                else:
                    self._enter(State.BoxPlace, touch.id, "second touch inside, selection mode")
                self._place_boxes()
            else:
                self.first.anchor()  # type: ignore[union-attr]
                touch.anchor()
                self.prev = (self.first.u, self.first.v)  # type: ignore[union-attr]
                self.prev2 = (touch.u, touch.v)
                self._enter(State.RST, touch.id, "second touch inside")
        elif kind == MOVE and touch is self.first:
            r = self._ball_radius
            a = _trackball_point(*self.prev, r)
            b = _trackball_point(touch.u, touch.v, r)
            self.prev = (touch.u, touch.v)
            q = qt.between(a, b)
            if q != qt.IDENTITY:
                self._out.append(record(Rotate, (q,)))
        elif kind == UP:
            self._lost_finger(touch)

    def _on_border(self, kind: str, touch: _Touch) -> None:
        if kind == DOWN:
            if not self._second_down(touch):
                return
            region = frame_zone(touch.x, touch.y, self.th)
            if region.kind != "inside":
                self._enter(State.Invalid, touch.id, f"two touches on the frame "
                                                     f"({self.region.where} + {region.where})")  # type: ignore[union-attr]
                return
            touch.anchor()
            self.lines = plane_lines(self.proj, self.settings)
            self.plane = None
            self._enter(State.PlaneChoose, touch.id, "edge + touch inside")
        elif kind == MOVE and touch is self.first:
            dx, dy = self._mm(touch)
            if math.hypot(dx, dy) < self.settings.decision_mm or self._holding:
                return  # undecided; or a held-back touch may still land on the frame: wait
            horizontal_edge = self.region.where in ("top", "bottom")  # type: ignore[union-attr]
            perpendicular, parallel = (abs(dy), abs(dx)) if horizontal_edge else (abs(dx), abs(dy))
            # The offset counts from where the finger went down: apply the travel so far.
            self.prev = (touch.u0, touch.v0)
            if perpendicular >= parallel:
                self._enter(State.Translate, touch.id, "moved across the edge")
                self._on_translate(MOVE, touch)
            else:
                self._enter(State.RotateZ, touch.id, "moved along the edge")
                self._on_rotatez(MOVE, touch)
        elif kind == UP:
            self._lost_finger(touch)

    def _on_translate(self, kind: str, touch: _Touch) -> None:
        if kind == MOVE and touch is self.first:
            if self._holding:
                return  # pan later, from where it stopped (self.prev), if still Translate
            mpu = self.mpu
            pu, pv = self.prev
            self.prev = (touch.u, touch.v)
            if (touch.u, touch.v) != (pu, pv):
                self._out.append(record(Pan, ((touch.u - pu) * mpu, (touch.v - pv) * mpu)))
        elif kind == DOWN:
            self._frame_gesture_down(touch)
        elif kind == UP:
            self._lost_finger(touch)

    def _on_rotatez(self, kind: str, touch: _Touch) -> None:
        if kind == MOVE and touch is self.first:
            if self._holding:
                return  # turn later, from where it stopped (self.prev), if still RotateZ
            angle = _angle_between(self.prev, (touch.u, touch.v))
            self.prev = (touch.u, touch.v)
            if angle != 0.0:
                self._out.append(record(RotateZ, (angle,)))
        elif kind == DOWN:
            self._frame_gesture_down(touch)
        elif kind == UP:
            self._lost_finger(touch)

    def _on_zoom(self, kind: str, touch: _Touch) -> None:
        if kind == MOVE and touch is self.first:
            if self._holding:
                return  # zoom later, from the progress so far (self.prev), if still Zoom
            where = self.region.where  # type: ignore[union-attr]
            sx = 1.0 if where.endswith("left") else -1.0  # type: ignore[union-attr]
            sy = 1.0 if where.startswith("top") else -1.0  # type: ignore[union-attr]
            dx, dy = self._mm(touch)
            progress = sx * dx + sy * dy  # signed Manhattan travel towards the centre
            step = progress - self.prev[0]
            self.prev = (progress, 0.0)
            if step != 0.0:
                exponent = step / self.settings.zoom_doubling_mm
                self._out.append(record(Zoom, (2.0 ** (exponent if sy > 0 else -exponent),)))
        elif kind == DOWN:
            self._frame_gesture_down(touch)
        elif kind == UP:
            self._lost_finger(touch)

    def _on_boxdrag(self, kind: str, touch: _Touch) -> None:
        if kind == MOVE and touch is self.first:
            pu, pv = self.prev
            du, dv = touch.u - pu, touch.v - pv
            self.prev = (touch.u, touch.v)
            if du == 0.0 and dv == 0.0:
                return
            face = self.face
            proj = self.proj
            mpu = self.mpu
            normal = [0.0, 0.0, 0.0]
            normal[face.axis] = float(face.sign)  # type: ignore[union-attr]
            nu, nv = proj.axis_on_screen(tuple(normal))  # type: ignore[arg-type]
            length = math.hypot(nu, nv)
            if length < math.sin(math.radians(self.settings.box_headon_deg)):
                delta = proj.view_to_world_direction(du * mpu, dv * mpu)
                self._out.append(record(MoveBox, (face.box, delta, "view")))  # type: ignore[union-attr]
            else:
                amount = (du * nu + dv * nv) / (length * length) * mpu
                delta = (normal[0] * amount, normal[1] * amount, normal[2] * amount)
                self._out.append(record(MoveBox, (face.box, delta, "normal")))  # type: ignore[union-attr]
        elif kind == UP:
            self._lost_finger(touch)

    def _grab_sphere(self, hit: SphereHit, touch: _Touch) -> bool:
        """Start dragging sphere ``hit.sphere`` with ``touch``: remember the offset from the
        finger's point in the view plane through the centre, so the sphere does not jump."""
        center = self._scene.spheres[hit.sphere].center  # type: ignore[union-attr,index]
        p = self._view_plane_point(touch, center)
        if p is None:
            return False
        self.sphere = hit
        self.grab = (center[0] - p[0], center[1] - p[1], center[2] - p[2])
        return True

    def _view_plane_point(self, touch: _Touch, point: tuple[float, float, float]
                          ) -> tuple[float, float, float] | None:
        """Where the finger's ray meets the plane parallel to the view through ``point``."""
        proj = self.proj
        origin, direction = proj.ray(touch.u, touch.v)
        return ray_view_plane(origin, direction, proj.view_axis(), point)

    def _on_spheredrag(self, kind: str, touch: _Touch) -> None:
        if kind == MOVE and touch is self.first:
            index = self.sphere.sphere  # type: ignore[union-attr]
            c = self._scene.spheres[index].center  # type: ignore[union-attr,index]
            p = self._view_plane_point(touch, c)
            if p is None:
                return
            gx, gy, gz = self.grab
            delta = (p[0] + gx - c[0], p[1] + gy - c[1], p[2] + gz - c[2])
            if delta != (0.0, 0.0, 0.0):
                self._out.append(record(MoveSphere, (index, delta)))
        elif kind == DOWN:
            if len(self.touches) != 2:
                return  # a third finger: ignored, as any extra touch is here
            origin, direction = self.proj.ray(touch.u, touch.v)
            hit = pick_sphere(origin, direction, self._scene.spheres)  # type: ignore[union-attr,arg-type]
            if hit is None or hit.sphere != self.sphere.sphere:  # type: ignore[union-attr]
                return  # not on the dragged sphere: ignored, the drag goes on
            self.second = touch
            touch.anchor()
            radius = self._scene.spheres[hit.sphere].radius  # type: ignore[union-attr,index]
            self.resize = (radius, self._finger_distance())
            self._enter(State.SphereResize, touch.id, f"second touch on sphere {hit.sphere + 1}")
        elif kind == UP:
            self._lost_finger(touch)

    def _finger_distance(self) -> float:
        a, b = self.first, self.second
        return math.hypot(b.u - a.u, b.v - a.v)  # type: ignore[union-attr]

    def _on_sphereresize(self, kind: str, touch: _Touch) -> None:
        if not self._two_touch_common(kind, touch):
            return
        index = self.sphere.sphere  # type: ignore[union-attr]
        current = self._scene.spheres[index].radius  # type: ignore[union-attr,index]
        d = self._finger_distance()
        radius0, d0 = self.resize
        # two jitter widths, in view units (as RST): closer fingers give no reliable ratio
        min_len = 4.0 * self.settings.jitter_mm / self.th.height_mm
        if d0 < min_len:
            self.resize = (current, d)  # measure from where the fingers are apart enough
            return
        if d < min_len:
            return
        s = self.settings
        target = clamp(radius0 * d / d0, s.sphere_radius_min_mm, s.sphere_radius_max_mm)
        factor = target / current
        if factor != 1.0:
            self._out.append(record(ResizeSphere, (index, factor)))

    # ------------------------------------------------------------------ two touches
    def _two_touch_common(self, kind: str, touch: _Touch) -> bool:
        """Shared by every two-touch state: a third finger invalidates, a lift re-classifies.
        Returns True when the event is a move of one of the two gesture fingers."""
        if kind == DOWN:
            self._enter(State.Invalid, touch.id, "more than two touches")
            return False
        if kind == UP:
            self._lost_finger(touch)
            return False
        return touch is self.first or touch is self.second

    def _on_planechoose(self, kind: str, touch: _Touch) -> None:
        if not self._two_touch_common(kind, touch) or touch is not self.second:
            return
        dx, dy = self._mm(touch)
        if math.hypot(dx, dy) < self.settings.decision_mm:
            return
        line = choose_plane(self.lines, touch.u - touch.u0, touch.v - touch.v0)
        if line is None:
            return
        self.plane = line
        self.prev = (touch.u0, touch.v0)
        self._enter(State.PlaneDrag, touch.id, f"chose the {line.axis} plane")
        self._on_planedrag(MOVE, touch)

    def _on_planedrag(self, kind: str, touch: _Touch) -> None:
        if not self._two_touch_common(kind, touch) or touch is not self.second:
            return
        pu, pv = self.prev
        self.prev = (touch.u, touch.v)
        line = self.plane
        length_sq = line.du * line.du + line.dv * line.dv  # type: ignore[union-attr]
        along = ((touch.u - pu) * line.du + (touch.v - pv) * line.dv) / length_sq  # type: ignore[union-attr]
        if along != 0.0:
            self._out.append(record(MovePlane, (line.axis, along * self.mpu)))  # type: ignore[union-attr]

    def _on_rst(self, kind: str, touch: _Touch) -> None:
        if not self._two_touch_common(kind, touch):
            return
        a, b = self.first, self.second
        (au, av), (bu, bv) = self.prev, self.prev2
        self.prev, self.prev2 = (a.u, a.v), (b.u, b.v)  # type: ignore[union-attr]
        mpu = self.mpu
        # A view-plane point a (mm, = rotate(q, p - c)) shows at (a + pan) / mpu view units.
        # Each step below keeps the world point under the finger centroid m under it.
        pan_x, pan_y = self._scene.camera.pan  # type: ignore[union-attr]
        # translate: centroid travel
        mu, mv = 0.5 * (a.u + b.u), 0.5 * (a.v + b.v)  # type: ignore[union-attr]
        du, dv = mu - 0.5 * (au + bu), mv - 0.5 * (av + bv)
        if du != 0.0 or dv != 0.0:
            self._out.append(record(Pan, (du * mpu, dv * mpu)))
            pan_x += du * mpu
            pan_y += dv * mpu
        old = (bu - au, bv - av)
        new = (b.u - a.u, b.v - a.v)  # type: ignore[union-attr]
        old_len, new_len = math.hypot(*old), math.hypot(*new)
        # two jitter widths, in view units (1 mm = 2 / height_mm on both axes)
        min_len = 4.0 * self.settings.jitter_mm / self.th.height_mm
        if old_len < min_len or new_len < min_len:
            return  # fingers (almost) on top of each other: no reliable scale or angle
        # rotate by the turn of the finger pair, about the centroid: rotating about the view
        # axis turns a, so pan by a - turn(a) to bring the centroid's point back
        angle = _angle_between(old, new)
        if angle != 0.0:
            ax, ay = mu * mpu - pan_x, mv * mpu - pan_y
            c, sn = math.cos(angle), math.sin(angle)
            self._out.append(record(RotateZ, (angle,)))
            self._out.append(record(Pan, (ax - (c * ax - sn * ay), ay - (sn * ax + c * ay))))
        # scale by the distance ratio, about the centroid: mm-per-unit becomes mpu / factor,
        # so pan by m * (mpu / factor - mpu)
        zoom = self._scene.camera.zoom  # type: ignore[union-attr]
        s = self.settings
        target = clamp(zoom * new_len / old_len, s.zoom_min, s.zoom_max)
        factor = target / zoom
        if factor != 1.0:
            shift = mpu / factor - mpu
            self._out.append(record(Zoom, (factor,)))
            self._out.append(record(Pan, (mu * shift, mv * shift)))

    def _on_boxplace(self, kind: str, touch: _Touch) -> None:
        if self._two_touch_common(kind, touch):
            self._place_boxes()

    _on_sphereplace = _on_boxplace

    def _place_boxes(self) -> None:
        """Both selection regions (boxes or spheres, as the scene selects) to where the two
        fingers' rays meet the cutting planes."""
        scene = self._scene
        centers = []
        for t in (self.first, self.second):
            origin, direction = self.proj.ray(t.u, t.v)  # type: ignore[union-attr]
            centers.append(ray_planes(origin, direction, scene.planes, scene.bounds))  # type: ignore[union-attr,arg-type]
        if any(c is not None for c in centers):
            place = PlaceSpheres if scene.selection == "spheres" else PlaceBoxes  # type: ignore[union-attr]
            self._out.append(place(tuple(centers)))

    def _on_invalid(self, kind: str, touch: _Touch) -> None:
        """Inert until touches lift; the last one left restarts as a fresh first touch."""
        if kind == UP and len(self.touches) == 1:
            self._restart(next(iter(self.touches.values())), "finger lifted")

    # ------------------------------------------------------------------ overlay
    def overlay(self) -> Overlay:
        """Hints for the renderer in the current state (see ``gestures.overlay``)."""
        th = self.th
        border = (th.settings.border_mm / th.width_mm, th.settings.border_mm / th.height_mm)
        state = self.state
        first = self.first
        if state is State.Border or state in (State.Translate, State.RotateZ):
            kind = {State.Border: "undecided", State.Translate: "translate",
                    State.RotateZ: "rotate"}[state]
            return Overlay(state.value, border, (self.region.where, kind, first.x, first.y))  # type: ignore[union-attr]
        if state is State.Zoom:
            return Overlay(state.value, border, zoom_corner=self.region.where)  # type: ignore[union-attr]
        if state in (State.PlaneChoose, State.PlaneDrag):
            lines = self.lines if state is State.PlaneChoose else (self.plane,)
            return Overlay(state.value, border, (self.region.where, "undecided", first.x, first.y),  # type: ignore[union-attr]
                           plane_lines=lines,  # type: ignore[arg-type]
                           plane_origin=(self.second.x0, self.second.y0),  # type: ignore[union-attr]
                           chosen_plane=self.plane.axis if self.plane else None)
        if state is State.BoxDrag:
            f = self.face
            return Overlay(state.value, border, lit_face=(f.box, f.axis, f.sign))  # type: ignore[union-attr]
        if state in (State.SphereDrag, State.SphereResize):
            return Overlay(state.value, border, lit_sphere=self.sphere.sphere)  # type: ignore[union-attr]
        return Overlay(state.value, border)


def _trackball_point(u: float, v: float, r: float) -> tuple[float, float, float]:
    """Bell's virtual trackball: a sphere of radius r in the middle, joined smoothly to a
    hyperbolic sheet z = r^2 / (2 d) outside, so a touch anywhere (even far outside the
    sphere, in a corner of a wide wall) gives a finite point and rotations stay smooth.
    The sheet branch only runs for d >= r / sqrt(2) > 0, so it never divides by zero."""
    d2 = u * u + v * v
    r2 = r * r
    if d2 <= 0.5 * r2:
        return u, v, math.sqrt(r2 - d2)
    return u, v, r2 / (2.0 * math.sqrt(d2))


def _angle_between(a: tuple[float, float], b: tuple[float, float]) -> float:
    """Signed angle (counter-clockwise, view units y up) from vector a to vector b; 0 if
    either is (nearly) zero — e.g. a touch exactly at the centre of the screen."""
    cross = a[0] * b[1] - a[1] * b[0]
    dot = a[0] * b[0] + a[1] * b[1]
    if abs(cross) < _TINY and abs(dot) < _TINY:
        return 0.0
    return math.atan2(cross, dot)


_HANDLERS = {state: f"_on_{state.value.lower()}" for state in State}
