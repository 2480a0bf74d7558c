"""Property tests: arbitrary event sequences can never break the machine or the scene.

``RawSessionMachine`` feeds raw device samples (down / move / up for device ids 1..3, at
positions that include exactly 0 and 1, the border lines and the corners, with time steps
that include 0: identical timestamps) through ``Session`` (pipeline + gesture machine +
scene).  ``CleanEventMachine`` feeds arbitrary clean ``TouchEvent``s straight to the machine,
including the ones the pipeline never produces (a second ``down`` for a touch, events for
unknown touches, taps and double taps at any time, cancels).

Invariants after every step: nothing raises; the rotation is a unit quaternion to 1e-9; the
zoom is finite and in ``[zoom_min, zoom_max]``; pan is finite; the planes and the box centres
are inside the bounds; ``selection_mode`` is a bool; the overlay can be drawn.  And: once no
contact is down and the clock moves on 1 s, the machine is Idle.
"""

from __future__ import annotations

import math
from dataclasses import replace

from hypothesis import HealthCheck, settings
from hypothesis import strategies as st
from hypothesis.stateful import (
    RuleBasedStateMachine,
    initialize,
    invariant,
    precondition,
    rule,
)

from touchframe import quaternion as qt
from touchframe.events import CANCEL, DOUBLE_TAP, DOWN, MOVE, TAP, UP, Contact, TouchEvent
from touchframe.gestures import GestureMachine, State, Transition
from touchframe.replay import Session
from touchframe.scene import Scene, apply
from touchframe.settings import Settings
from touchframe.touch_surface import Surface

SETTINGS = Settings()
SURFACE = Surface(1920, 1080, 1150.0, 650.0)
W_MM, H_MM = SURFACE.size_mm()
BX, BY = SETTINGS.border_mm / W_MM, SETTINGS.border_mm / H_MM


def _specials(b: float) -> list[float]:
    """0, 1, both border lines (and one ulp either side), the middle."""
    lines = [b, 1.0 - b]
    near = [math.nextafter(v, d) for v in lines for d in (0.0, 1.0)]
    return [0.0, 1.0, 0.5, 0.25, *lines, *near, math.nextafter(0.0, 1.0),
            math.nextafter(1.0, 0.0)]


X_SPECIAL = _specials(BX)
Y_SPECIAL = _specials(BY)
XS = st.one_of(st.sampled_from(X_SPECIAL), st.floats(0.0, 1.0))
YS = st.one_of(st.sampled_from(Y_SPECIAL), st.floats(0.0, 1.0))
# raw samples may also lie a little outside the surface, or be garbage (the pipeline
# clamps or drops them)
RAW_XS = st.one_of(XS, st.sampled_from([-0.1, 1.2, math.nan, math.inf]))
RAW_YS = st.one_of(YS, st.sampled_from([-0.1, 1.2, math.nan, -math.inf]))
DTS = st.sampled_from([0.0, 0.0, 0.0, 0.001, 0.008, 0.016, 0.029, 0.03, 0.031, 0.1, 0.119,
                       0.12, 0.121, 0.2, 0.34, 0.5])
IDS = st.integers(1, 3)

_S = math.sqrt(0.5)
CAMERAS = [
    qt.IDENTITY,
    (_S, 0.0, -_S, 0.0),  # looking exactly along x
    (_S, _S, 0.0, 0.0),  # looking exactly along y
    qt.from_axis_angle((1.0, 0.0, 0.0), -math.radians(60.0)),
    qt.compose(qt.from_axis_angle((1.0, 0.0, 0.0), math.radians(-50.0)),
               qt.from_axis_angle((0.0, 0.0, 1.0), math.radians(35.0))),
]
ZOOMS = [1.0, SETTINGS.zoom_min, SETTINGS.zoom_max, 3.0]

PROPERTY_SETTINGS = settings(max_examples=150, stateful_step_count=40, deadline=None,
                             suppress_health_check=[HealthCheck.too_slow])


PLANES = ["centre", "min", "max"]
"""Where the cutting planes (and the boxes) start: at the bounds, any drag outwards must
be clamped."""


SHAPES = ["boxes", "spheres"]
"""The selection shape (``Scene.selection``): box faces or spheres to grab."""


def _make_scene(selection: bool, camera: int, zoom: float, planes: str = "centre",
                shape: str = "boxes") -> Scene:
    scene = Scene(aspect=SURFACE.aspect, selection_mode=selection, selection=shape)
    if planes != "centre":
        end = 0 if planes == "min" else 1
        corner = tuple(r[end] for r in scene.bounds.ranges)
        boxes = tuple(replace(b, center=corner) for b in scene.boxes)
        spheres = tuple(replace(b, center=corner) for b in scene.spheres)
        scene = replace(scene, planes=corner, boxes=boxes, spheres=spheres)
    return replace(scene, camera=replace(scene.camera, rotation=CAMERAS[camera], zoom=zoom))


def box_touch(scene: Scene, box: int) -> tuple[float, float] | None:
    """Where box (or sphere) ``box``'s centre is drawn (normalized surface coordinates), if on
    screen: the selection's shape (``Scene.regions``)."""
    u, v, depth = scene.projection(SETTINGS).world_to_view(scene.regions[box].center)
    if not (depth > 0.0 and math.isfinite(u) and math.isfinite(v)):
        return None
    x, y = (u / SURFACE.aspect + 1.0) * 0.5, (1.0 - v) * 0.5
    return (x, y) if 0.0 <= x <= 1.0 and 0.0 <= y <= 1.0 else None


def check_scene(scene: Scene) -> None:
    cam = scene.camera
    assert abs(qt.norm(cam.rotation) - 1.0) <= 1e-9, cam.rotation
    assert math.isfinite(cam.zoom)
    assert SETTINGS.zoom_min <= cam.zoom <= SETTINGS.zoom_max, cam.zoom
    assert all(math.isfinite(p) for p in cam.pan), cam.pan
    bounds = scene.bounds
    assert bounds.contains(scene.planes, tol=0.0), scene.planes
    assert len(scene.boxes) == 2
    for box in scene.boxes:
        assert bounds.contains(box.center, tol=0.0), box.center
    assert len(scene.spheres) == 2
    for sphere in scene.spheres:
        assert bounds.contains(sphere.center, tol=0.0), sphere.center
        assert SETTINGS.sphere_radius_min_mm <= sphere.radius <= SETTINGS.sphere_radius_max_mm
    assert type(scene.selection_mode) is bool


class RawSessionMachine(RuleBasedStateMachine):
    """Raw contacts through the whole core, as a device or a log would deliver them."""

    @initialize(selection=st.booleans(), max_contacts=st.sampled_from([None, 3]),
                camera=st.integers(0, len(CAMERAS) - 1), zoom=st.sampled_from(ZOOMS),
                planes=st.sampled_from(PLANES), shape=st.sampled_from(SHAPES))
    def start(self, selection, max_contacts, camera, zoom, planes, shape):
        self.session = Session(SETTINGS, SURFACE, _make_scene(selection, camera, zoom, planes, shape),
                               max_contacts)
        self.t = 0.0
        self.raw_down: set[int] = set()
        self.pos: dict[int, tuple[float, float]] = {}

    def _push(self, kind: str, ident: int, x: float, y: float, dt: float) -> None:
        self.t += dt
        self.session.push(Contact(self.t, ident, kind, x, y))
        if not (math.isfinite(x) and math.isfinite(y)):
            return  # dropped by the pipeline: the device state did not change
        self.pos[ident] = (min(max(x, 0.0), 1.0), min(max(y, 0.0), 1.0))
        if kind == UP:
            self.raw_down.discard(ident)
        else:
            self.raw_down.add(ident)  # a move for an unknown id is an implicit down

    @rule(ident=IDS, x=RAW_XS, y=RAW_YS, dt=DTS)
    def down(self, ident, x, y, dt):
        self._push(DOWN, ident, x, y, dt)

    @rule(ident=IDS, x=RAW_XS, y=RAW_YS, dt=DTS)
    def move(self, ident, x, y, dt):
        self._push(MOVE, ident, x, y, dt)

    @rule(ident=IDS, dx=st.sampled_from([0.0, 1e-9, 0.001, -0.002, 0.01, 0.05]),
          dy=st.sampled_from([0.0, -1e-9, 0.001, 0.003, -0.01, 0.05]), dt=DTS, steps=st.integers(1, 6))
    def drag(self, ident, dx, dy, dt, steps):
        """A few small steps of one contact, the way a finger really moves."""
        x, y = self.pos.get(ident, (0.5, 0.5))
        for _ in range(steps):
            x, y = min(max(x + dx, 0.0), 1.0), min(max(y + dy, 0.0), 1.0)
            self._push(MOVE, ident, x, y, dt)

    @rule(ident=IDS, box=st.integers(0, 1), dt=DTS)
    def down_on_box(self, ident, box, dt):
        """Aim at a box, so selection-mode box drags happen often."""
        where = box_touch(self.session.scene, box)
        if where is not None:
            self._push(DOWN, ident, *where, dt)

    @rule(ident=IDS, x=RAW_XS, y=RAW_YS, dt=DTS)
    def up(self, ident, x, y, dt):
        self._push(UP, ident, x, y, dt)

    @rule(dt=DTS)
    def tick(self, dt):
        self.t += dt
        self.session.tick(self.t)

    @rule(dt=DTS)
    def cancel(self, dt):
        self.t += dt
        self.session.cancel(self.t)
        self.raw_down.clear()
        assert self.session.machine.state is State.Idle

    @precondition(lambda self: not self.raw_down)
    @rule()
    def all_up_then_idle(self):
        self.t += 1.0
        self.session.tick(self.t)
        assert self.session.machine.state is State.Idle
        assert self.session.machine.touches == {}

    @invariant()
    def scene_is_valid(self):
        check_scene(self.session.scene)

    @invariant()
    def machine_is_consistent(self):
        machine = self.session.machine
        assert isinstance(machine.state, State)
        assert machine.overlay().state == machine.state.value

    def teardown(self):
        if not hasattr(self, "session"):
            return
        for ident in sorted(self.raw_down):
            self._push(UP, ident, 0.5, 0.5, 0.0)
        self.t += 1.0
        self.session.tick(self.t)
        assert self.session.machine.state is State.Idle
        check_scene(self.session.scene)


class CleanEventMachine(RuleBasedStateMachine):
    """Clean events straight into the machine, including ones the pipeline never makes."""

    @initialize(selection=st.booleans(), camera=st.integers(0, len(CAMERAS) - 1),
                zoom=st.sampled_from(ZOOMS), planes=st.sampled_from(PLANES),
                shape=st.sampled_from(SHAPES))
    def start(self, selection, camera, zoom, planes, shape):
        self.machine = GestureMachine(SETTINGS, SURFACE)
        self.scene = _make_scene(selection, camera, zoom, planes, shape)
        self.t = 0.0
        self.down_ids: set[int] = set()

    def _send(self, kind: str, ident: int, x: float, y: float, dt: float) -> list:
        self.t += dt
        items = self.machine.handle(TouchEvent(self.t, ident, kind, x, y), self.scene)
        for item in items:
            if isinstance(item, Transition):
                assert item.source is not item.target
            else:
                self.scene = apply(self.scene, item, SETTINGS)
                check_scene(self.scene)
        return items

    @rule(ident=IDS, x=XS, y=YS, dt=DTS)
    def down(self, ident, x, y, dt):
        self._send(DOWN, ident, x, y, dt)
        self.down_ids.add(ident)

    @rule(ident=IDS, box=st.integers(0, 1), dt=DTS)
    def down_on_box(self, ident, box, dt):
        where = box_touch(self.scene, box)
        if where is not None:
            self.down(ident, *where, dt)

    @rule(ident=IDS, x=XS, y=YS, dt=DTS)
    def move(self, ident, x, y, dt):
        self._send(MOVE, ident, x, y, dt)

    @rule(ident=IDS, dx=st.sampled_from([0.0, 1e-9, 0.004, -0.006, 0.02, -0.05]),
          dy=st.sampled_from([0.0, -1e-9, 0.004, 0.007, -0.02, 0.05]), dt=DTS,
          steps=st.integers(1, 6))
    def drag(self, ident, dx, dy, dt, steps):
        touch = self.machine.touches.get(ident)
        if touch is None:
            return
        x, y = touch.x, touch.y
        for _ in range(steps):
            x, y = min(max(x + dx, 0.0), 1.0), min(max(y + dy, 0.0), 1.0)
            self._send(MOVE, ident, x, y, dt)

    @rule(ident=IDS, dt=DTS)
    def repeat(self, ident, dt):
        """A move to where the touch already is: a zero-length move is no command."""
        touch = self.machine.touches.get(ident)
        if touch is None:
            return
        items = self._send(MOVE, ident, touch.x, touch.y, dt)
        assert items == []

    @rule(ident=IDS, x=XS, y=YS, dt=DTS)
    def up(self, ident, x, y, dt):
        self._send(UP, ident, x, y, dt)
        self.down_ids.discard(ident)
        if not self.down_ids:
            assert self.machine.state is State.Idle

    @rule(kind=st.sampled_from([TAP, DOUBLE_TAP]), ident=IDS, x=XS, y=YS, dt=DTS)
    def tap(self, kind, ident, x, y, dt):
        before, state = self.scene.selection_mode, self.machine.state
        self._send(kind, ident, x, y, dt)
        toggled = kind == DOUBLE_TAP and state is State.Idle
        assert self.scene.selection_mode is (not before if toggled else before)
        assert self.machine.state is state

    @rule(dt=DTS)
    def cancel(self, dt):
        self._send(CANCEL, 0, 0.0, 0.0, dt)
        self.down_ids.clear()
        assert self.machine.state is State.Idle
        assert self.machine.touches == {}

    @invariant()
    def scene_is_valid(self):
        check_scene(self.scene)

    @invariant()
    def touches_match(self):
        assert set(self.machine.touches) == self.down_ids
        assert (self.machine.state is State.Idle) == (not self.down_ids)
        assert self.machine.overlay().state == self.machine.state.value


TestRawSession = RawSessionMachine.TestCase
TestRawSession.settings = PROPERTY_SETTINGS
TestCleanEvents = CleanEventMachine.TestCase
TestCleanEvents.settings = PROPERTY_SETTINGS
