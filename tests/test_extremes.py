"""Extremes: long accumulations, bounds, exact border lines, degenerate geometry.

Each test pushes one thing to its limit and checks a number: a million trackball steps keep
a unit quaternion, a million z-rotations stay about z and add up, the zoom sticks to its
bounds, touches exactly on a border line are on the frame, zero-length moves are silent,
identical timestamps change nothing, views and rays exactly parallel to a plane stay finite;
boxes touching a streamline exactly at a vertex select it; a wrapping 16-bit device scan time
and identical report times change nothing; constant, all-zero and one-voxel-thick volumes give
empty meshes (no crash) through the data layer and the GPU marching cubes; hatching 1e5 mm
from the origin and at zoom_max looks like hatching at the origin; a view exactly parallel to
the cutting planes draws what one of its neighbours draws.

Extremes that live next to their code (not repeated here): zero-size boxes as points and
box faces/edges/corners touching segments (test_fibers_select.py), HID values beyond the
logical range and time going backwards (test_hid_digitizer.py), touch-log values outside
[0, 1] and non-finite numbers (test_touchlog.py), RST zoom clamped at zoom_max
(test_gestures.py), empty iso-surfaces and one-voxel grids (test_isosurface.py).
"""

from __future__ import annotations

import itertools
import math
from dataclasses import replace

import numpy as np
import pytest
from rig import ASPECT, H_MM, SETTINGS, SURFACE, UNITS_PER_MM, W_MM, Rig, commands

from touchframe import quaternion as qt
from touchframe.camera import touch_to_view
from touchframe.events import DOWN, MOVE, UP, Contact, TouchEvent
from touchframe.gestures import GestureMachine, State, Transition
from touchframe.gestures.frame_zones import CORNER, EDGE, INSIDE, frame_zone
from touchframe.gestures.planes import plane_lines
from touchframe.picking import pick_box, ray_box, ray_planes
from touchframe.replay import Session
from touchframe.scene import MNI_BRAIN, Bounds, Box, Scene, apply
from touchframe.scene_commands import MovePlane, Pan, PlaceBoxes, Rotate, RotateZ, Zoom
from touchframe.touch_surface import Surface

B = SETTINGS.border_mm

_S = math.sqrt(0.5)
LOOK_ALONG_X = (_S, 0.0, -_S, 0.0)
"""World +x points at the viewer: the view looks exactly along the x axis."""
LOOK_ALONG_Y = (_S, _S, 0.0, 0.0)
"""World +y points at the viewer."""



def rotated_scene(q, **kw) -> Scene:
    scene = Scene(aspect=ASPECT, **kw)
    return replace(scene, camera=replace(scene.camera, rotation=q))


def quat_angle(q) -> float:
    w, x, y, z = q
    return 2.0 * math.atan2(math.sqrt(x * x + y * y + z * z), abs(w))


def all_finite(values) -> bool:
    out = []

    def walk(v):
        if isinstance(v, tuple | list):
            for item in v:
                walk(item)
        elif isinstance(v, float | int) and not isinstance(v, bool):
            out.append(math.isfinite(v))

    walk(values)
    return all(out)


# ============================================================================ accumulations
def test_a_million_trackball_steps_keep_a_unit_quaternion():
    """10^6 tiny trackball moves (seven laps of an ellipse that leaves the sphere for the
    hyperbolic sheet), each rotation composed onto the camera the way ``scene.apply`` does."""
    machine = GestureMachine(SETTINGS, SURFACE)
    scene = Scene(aspect=ASPECT)
    handle = machine.handle
    compose = qt.compose
    n = 10**6
    machine.handle(TouchEvent(0.0, 1, DOWN, 0.3, 0.5), scene)
    q = qt.IDENTITY
    rotations = 0
    worst = 0.0
    step = 14.0 * math.pi / n
    for i in range(1, n + 1):
        a = step * i
        items = handle(TouchEvent(i * 1e-3, 1, MOVE, 0.5 + 0.2 * math.cos(a) - 0.2,
                                  0.5 + 0.3 * math.sin(a)), scene)
        for item in items:
            q = compose(item.q, q)
            rotations += 1
        if i % 1000 == 0:
            worst = max(worst, abs(qt.norm(q) - 1.0))
    assert machine.state is State.Trackball
    assert rotations == n  # every step moved: none lost, none doubled
    assert worst <= 1e-9
    assert abs(qt.norm(q) - 1.0) <= 1e-9
    # renormalized at every step, it is in fact a few ulps off (without: ~3e-13)
    assert worst <= 1e-14
    assert all(math.isfinite(c) for c in q)
    # the scene accepts the result and keeps it a unit quaternion
    final = apply(scene, Rotate(q), SETTINGS).camera.rotation
    assert abs(qt.norm(final) - 1.0) <= 1e-9


def test_a_million_tiny_z_rotations_stay_about_z_and_add_up():
    scene = Scene(aspect=ASPECT)
    angles = (1e-5, 3e-6, -2e-6, 7.5e-6)
    total = 0.0
    for i in range(10**6):
        a = angles[i & 3]
        total += a
        scene = apply(scene, RotateZ(a), SETTINGS)
    w, x, y, z = scene.camera.rotation
    assert abs(x) < 1e-9 and abs(y) < 1e-9
    assert abs(qt.norm(scene.camera.rotation) - 1.0) <= 1e-9
    assert abs(qt.norm(scene.camera.rotation) - 1.0) <= 1e-14  # renormalized (without: ~2e-11)
    assert total == pytest.approx(4.625, rel=1e-9)
    assert math.remainder(2.0 * math.atan2(z, w) - total, 2.0 * math.pi) == pytest.approx(
        0.0, abs=1e-8)


def test_many_rotatez_moves_sum_to_the_finger_angle():
    """10^5 sub-millimetre moves down the right edge: the angles add up exactly to the
    polar angle the finger swept about the screen centre."""
    rig = Rig()
    x0, y0 = 1.0 - 20.0 / W_MM, 0.2
    rig.down(1, x0, y0)
    rig.move(1, x0, y0 + 10.0 / H_MM)  # commit to RotateZ
    assert rig.state is State.RotateZ
    n = 10**5
    total = 0.0
    handle, scene = rig.machine.handle, rig.scene
    y = y0 + 10.0 / H_MM
    for i in range(1, n + 1):
        y = y0 + 10.0 / H_MM + 0.6 * i / n
        for item in handle(TouchEvent(1.0 + i * 1e-3, 1, MOVE, x0, y), scene):
            total += item.angle
    first = commands(rig.machine.handle(TouchEvent(2e3, 1, MOVE, x0, y), scene))
    assert first == []  # zero-length: nothing
    u0, v0 = touch_to_view(x0, y0 + 10.0 / H_MM, ASPECT)
    u1, v1 = touch_to_view(x0, y, ASPECT)
    assert total == pytest.approx(math.atan2(v1, u1) - math.atan2(v0, u0), rel=1e-10)


# ============================================================================ zoom bounds
def _zoom_gesture(rig: Rig, corner: str) -> None:
    top, left = corner.startswith("top"), corner.endswith("left")
    x = 20.0 / W_MM if left else 1.0 - 20.0 / W_MM
    y = 20.0 / H_MM if top else 1.0 - 20.0 / H_MM
    rig.down(1, x, y)
    rig.move(1, x + (1 if left else -1) * 150.0 / W_MM, y + (1 if top else -1) * 150.0 / H_MM)
    rig.up(1)


@pytest.mark.parametrize(("corner", "bound"), [("top-left", "zoom_max"),
                                               ("top-right", "zoom_max"),
                                               ("bottom-left", "zoom_min"),
                                               ("bottom-right", "zoom_min")])
def test_ten_thousand_zoom_gestures_stay_at_the_bound(corner, bound):
    rig = Rig()
    for i in range(10**4):
        _zoom_gesture(rig, corner)  # x4 or /4 each
        if i < 20:
            zoom = rig.scene.camera.zoom
            assert SETTINGS.zoom_min <= zoom <= SETTINGS.zoom_max
    assert rig.scene.camera.zoom == getattr(SETTINGS, bound)
    assert rig.state is State.Idle
    proj = rig.scene.projection(SETTINGS)
    assert math.isfinite(proj.mm_per_unit) and proj.mm_per_unit > 0.0


@pytest.mark.parametrize("factor", [1e300, 1e308, 2.0**1023, math.inf, math.nan, -math.inf,
                                    0.0, -0.0, -2.0, 1e-300, 5e-324, 1.0])
@pytest.mark.parametrize("start", [1.0, SETTINGS.zoom_min, SETTINGS.zoom_max])
def test_zoom_factors_of_any_size_keep_the_zoom_in_bounds(factor, start):
    scene = Scene(aspect=ASPECT)
    scene = replace(scene, camera=replace(scene.camera, zoom=start))
    zoom = apply(scene, Zoom(factor), SETTINGS).camera.zoom
    assert math.isfinite(zoom)
    assert SETTINGS.zoom_min <= zoom <= SETTINGS.zoom_max
    if not (math.isfinite(factor) and factor > 0.0):
        assert zoom == start  # ignored
    elif factor >= 1e300:
        assert zoom == SETTINGS.zoom_max
    elif factor <= 1e-300:
        assert zoom == SETTINGS.zoom_min


def test_repeated_huge_and_tiny_zoom_factors():
    scene = Scene(aspect=ASPECT)
    for _ in range(10**4):
        scene = apply(scene, Zoom(1e200), SETTINGS)
    assert scene.camera.zoom == SETTINGS.zoom_max
    for _ in range(10**4):
        scene = apply(scene, Zoom(1e-200), SETTINGS)
    assert scene.camera.zoom == SETTINGS.zoom_min


@pytest.mark.parametrize("zoom", [SETTINGS.zoom_min, SETTINGS.zoom_max])
def test_projection_at_the_zoom_bounds_is_finite(zoom):
    scene = Scene(aspect=ASPECT)
    scene = replace(scene, camera=replace(scene.camera, zoom=zoom))
    proj = scene.projection(SETTINGS)
    assert math.isfinite(proj.mm_per_unit) and proj.mm_per_unit > 0.0
    for u, v in [(0.0, 0.0), (-ASPECT, -1.0), (ASPECT, 1.0), (0.3, -0.7)]:
        origin, direction = proj.ray(u, v)
        assert all_finite((origin, direction))
        assert math.fsum(d * d for d in direction) == pytest.approx(1.0, abs=1e-12)
        # a point on the ray projects back onto (u, v)
        p = tuple(o + proj.distance * d for o, d in zip(origin, direction, strict=True))
        pu, pv, depth = proj.world_to_view(p)
        assert depth > 0.0
        assert (pu, pv) == (pytest.approx(u, abs=1e-9), pytest.approx(v, abs=1e-9))
    assert all_finite(proj.world_to_view(proj.center))
    # a 1 mm finger pan at either bound is finite and not zero
    rig = Rig(scene)
    rig.down(1, 20.0 / W_MM, 0.5)
    (pan,) = commands(rig.move_mm(1, 9.0, 0.0))
    assert isinstance(pan, Pan)
    assert math.isfinite(pan.dx) and pan.dx > 0.0


# ============================================================================ border lines
SURFACES = [
    Surface(1600, 900, 1600.0, 900.0),
    Surface(1920, 1080),  # unknown size: shorter side assumed 650 mm
    Surface(1920, 1080, 1150.0, 650.0),
    Surface(3840, 2160, 1650.0, 928.0),
    Surface(1366, 768),
    Surface(1024, 768, 203.2, 152.4),
]


@pytest.mark.parametrize("surface", SURFACES, ids=lambda s: f"{s.width_px}x{s.height_px}-{s.width_mm}")
def test_a_touch_exactly_border_mm_from_an_edge_is_on_the_edge(surface):
    """Inclusive rule: exactly ``border_mm`` from an edge is on that edge, on every side;
    where two such lines cross is the corner."""
    th = SETTINGS.resolve(surface)
    bx, by = B / th.width_mm, B / th.height_mm
    lines_x = {"left": bx, "right": 1.0 - bx}
    lines_y = {"top": by, "bottom": 1.0 - by}
    got = {}
    for name, x in lines_x.items():
        got[name] = frame_zone(x, 0.5, th)
    for name, y in lines_y.items():
        got[name] = frame_zone(0.5, y, th)
    for vname, y in lines_y.items():
        for hname, x in lines_x.items():
            got[f"{vname}-{hname}"] = frame_zone(x, y, th)
    expected = {name: ((CORNER if "-" in name else EDGE), name) for name in got}
    assert {k: tuple(v) for k, v in got.items()} == expected


@pytest.mark.parametrize("surface", SURFACES, ids=lambda s: f"{s.width_px}x{s.height_px}-{s.width_mm}")
def test_just_inside_the_border_lines_is_inside(surface):
    th = SETTINGS.resolve(surface)
    eps = 1e-6  # mm
    bx, by = (B + eps) / th.width_mm, (B + eps) / th.height_mm
    for x, y in [(bx, 0.5), (1.0 - bx, 0.5), (0.5, by), (0.5, 1.0 - by), (bx, by),
                 (1.0 - bx, 1.0 - by)]:
        assert frame_zone(x, y, th) == (INSIDE, None), (x, y)


@pytest.mark.parametrize(("x", "y", "region"), [
    (0.0, 0.5, (EDGE, "left")), (1.0, 0.5, (EDGE, "right")),
    (0.5, 0.0, (EDGE, "top")), (0.5, 1.0, (EDGE, "bottom")),
    (0.0, 0.0, (CORNER, "top-left")), (1.0, 0.0, (CORNER, "top-right")),
    (0.0, 1.0, (CORNER, "bottom-left")), (1.0, 1.0, (CORNER, "bottom-right")),
    (0.0, B / H_MM, (CORNER, "top-left")), (B / W_MM, 1.0, (CORNER, "bottom-left")),
    (0.5, 0.5, (INSIDE, None)),
])
def test_surface_limits_are_on_the_frame(x, y, region):
    assert tuple(frame_zone(x, y, SETTINGS.resolve(SURFACE))) == region


@pytest.mark.parametrize(("x", "y", "state"), [
    (B / W_MM, 0.5, State.Border), (1.0 - B / W_MM, 0.3, State.Border),
    (0.4, B / H_MM, State.Border), (0.6, 1.0 - B / H_MM, State.Border),
    (B / W_MM, B / H_MM, State.Zoom), (1.0 - B / W_MM, 1.0 - B / H_MM, State.Zoom),
    (1.0 - B / W_MM, B / H_MM, State.Zoom), (B / W_MM, 1.0 - B / H_MM, State.Zoom),
    (0.0, 0.0, State.Zoom), (1.0, 1.0, State.Zoom), (0.0, 0.5, State.Border),
    (1.0, 0.5, State.Border), (0.5, 1.0, State.Border),
])
def test_the_machine_starts_the_frame_gesture_exactly_on_the_lines(x, y, state):
    rig = Rig()
    rig.down(1, x, y)
    assert rig.state is state


def _beyond(v: float) -> float:
    return v + 0.25 if v == 1.0 else v - 0.25 if v == 0.0 else v


@pytest.mark.parametrize(("x", "y", "where"), [
    (0.0, 0.5, "left"), (1.0, 0.5, "right"), (0.5, 0.0, "top"), (0.5, 1.0, "bottom"),
    (0.0, 0.0, "top-left"), (1.0, 1.0, "bottom-right"), (1.0, 0.0, "top-right"),
])
def test_surface_limits_through_the_pipeline(x, y, where):
    """Exact 0 / 1 samples (and samples beyond them, clamped) reach the machine intact."""
    for sx, sy in ((x, y), (_beyond(x), _beyond(y))):
        session = Session(SETTINGS, SURFACE, Scene(aspect=ASPECT))
        session.push(Contact(0.0, 5, DOWN, sx, sy))
        ov = session.machine.overlay()
        if "-" in where:
            assert session.machine.state is State.Zoom
            assert ov.zoom_corner == where
        else:
            assert session.machine.state is State.Border
            assert ov.edge_icon == (where, "undecided", x, y)


# ============================================================================ zero-length
def _setups() -> dict:
    sel = Scene(aspect=ASPECT, selection_mode=True)
    box = sel.boxes[0]
    top = sel.projection(SETTINGS).world_to_view((box.center[0], box.center[1],
                                                   box.center[2] + 10.0))
    box_xy = ((top[0] / ASPECT + 1.0) * 0.5, (1.0 - top[1]) * 0.5)
    left, centre = (20.0 / W_MM, 0.5), (0.5, 0.5)
    return {
        "Border": (None, [(1, left)], []),
        "Translate": (None, [(1, left)], [(1, 20.0, 0.0)]),
        "RotateZ": (None, [(1, left)], [(1, 0.0, 20.0)]),
        "Zoom": (None, [(1, (20.0 / W_MM, 20.0 / H_MM))], [(1, 30.0, 30.0)]),
        "Trackball": (None, [(1, centre)], [(1, 10.0, 5.0)]),
        "BoxDrag": (sel, [(1, box_xy)], [(1, 5.0, 5.0)]),
        "PlaneChoose": (None, [(1, left), (2, centre)], [(2, 3.0, 0.0)]),
        "PlaneDrag": (None, [(1, left), (2, centre)], [(2, 20.0, 0.0)]),
        "RST": (None, [(1, (0.4, 0.5)), (2, (0.6, 0.5))], [(2, 10.0, 10.0)]),
        "BoxPlace": (sel, [(1, (0.4, 0.5)), (2, (0.6, 0.5))], [(2, 10.0, 10.0)]),
        "Invalid": (None, [(1, left), (2, (1.0, 0.5))], [(2, -10.0, 0.0)]),
    }


@pytest.mark.parametrize("name", sorted(_setups()))
def test_zero_length_moves_produce_no_commands(name):
    scene, downs, moves = _setups()[name]
    rig = Rig(scene)
    for ident, (x, y) in downs:
        rig.down(ident, x, y)
    for ident, mx, my in moves:
        rig.move_mm(ident, mx, my)
    assert rig.state.value == name
    before = rig.scene
    for _ in range(3):
        for ident in sorted(rig.pos):
            assert rig.move(ident, *rig.pos[ident]) == [], (name, ident)
    assert rig.scene == before


def test_zero_length_moves_through_the_pipeline_add_nothing():
    trace = []
    session = Session(SETTINGS, SURFACE, Scene(aspect=ASPECT),
                      on_item=lambda t, item: trace.append(item))
    session.push(Contact(0.0, 1, DOWN, 0.5, 0.5))
    session.push(Contact(0.016, 1, MOVE, 0.52, 0.5))
    n = len(trace)
    for i in range(100):
        session.push(Contact(0.032 + 0.016 * i, 1, MOVE, 0.52, 0.5))
    assert len(trace) == n


# ============================================================================ timestamps
def _drag_contacts(times: list[float]) -> list[Contact]:
    x0 = 20.0 / W_MM
    out = [Contact(times[0], 1, DOWN, x0, 0.5)]
    for i, t in enumerate(times[1:-1], start=1):
        out.append(Contact(t, 1, MOVE, x0 + 5.0 * i / W_MM, 0.5 - 0.2 * i / H_MM))
    n = len(times) - 2
    out.append(Contact(times[-1], 1, UP, x0 + 5.0 * n / W_MM, 0.5 - 0.2 * n / H_MM))
    return out


def test_identical_timestamps_give_the_same_scene_as_spaced_ones():
    """A burst of samples all stamped t = 0 (a stalled clock) is the same drag."""
    finals = []
    for times in ([0.0] * 22, [0.016 * i for i in range(22)], [0.0] * 10 + [0.5] * 12):
        session = Session(SETTINGS, SURFACE, Scene(aspect=ASPECT))
        for c in _drag_contacts(times):
            session.push(c)
        session.tick(times[-1] + 1.0)
        assert session.machine.state is State.Idle
        finals.append(session.scene)
    assert finals[0] == finals[1] == finals[2]
    mpu = finals[0].projection(SETTINGS).mm_per_unit
    k = UNITS_PER_MM * mpu
    pan = finals[0].camera.pan
    assert session.machine.state is State.Idle
    assert pan == (pytest.approx(100.0 * k), pytest.approx(4.0 * k))  # 100 mm right, 4 mm up


def test_two_contacts_in_the_same_frame_share_a_timestamp():
    """A two-touch board reports both contacts of a frame at the same t."""
    session = Session(SETTINGS, SURFACE, Scene(aspect=ASPECT))
    edge, t = 20.0 / W_MM, 0.0
    session.push(Contact(t, 1, DOWN, edge, 0.5))
    session.push(Contact(t, 2, DOWN, 0.5, 0.5))
    for i in range(1, 11):
        t = 0.016 * i
        session.push(Contact(t, 1, MOVE, edge, 0.5))
        session.push(Contact(t, 2, MOVE, 0.5 + 5.0 * i / W_MM, 0.5))
    assert session.machine.state is State.PlaneDrag
    session.push(Contact(t, 2, UP, 0.5 + 50.0 / W_MM, 0.5))
    session.push(Contact(t, 1, UP, edge, 0.5))
    session.tick(t + 1.0)
    assert session.machine.state is State.Idle
    k = UNITS_PER_MM * session.scene.projection(SETTINGS).mm_per_unit
    assert session.scene.planes[0] == pytest.approx(50.0 * k)


def test_the_machine_has_no_clock():
    """The same events with identical or spaced timestamps give the same output."""
    events = [(DOWN, 1, 0.5, 0.5), (MOVE, 1, 0.52, 0.5), (DOWN, 2, 0.7, 0.6),
              (MOVE, 2, 0.75, 0.62), (UP, 1, 0.52, 0.5), (MOVE, 2, 0.7, 0.6), (UP, 2, 0.7, 0.6),
              (DOWN, 3, 0.01, 0.5), (MOVE, 3, 0.05, 0.5), (UP, 3, 0.05, 0.5)]
    outputs = []
    for stamp in (lambda i: 0.0, lambda i: 0.1 * i, lambda i: 1e9):
        machine, scene, out = GestureMachine(SETTINGS, SURFACE), Scene(aspect=ASPECT), []
        for i, (kind, ident, x, y) in enumerate(events):
            items = machine.handle(TouchEvent(stamp(i), ident, kind, x, y), scene)
            for item in items:
                if not isinstance(item, Transition):
                    scene = apply(scene, item, SETTINGS)
            out.append(items)
        outputs.append((out, scene))
    assert outputs[0] == outputs[1] == outputs[2]


# ============================================================================ parallel views
def test_view_exactly_along_x_disables_the_x_plane():
    proj = rotated_scene(LOOK_ALONG_X).projection(SETTINGS)
    x_view = qt.rotate(LOOK_ALONG_X, (1.0, 0.0, 0.0))
    assert x_view == (pytest.approx(0.0, abs=1e-15), 0.0, pytest.approx(1.0))
    lines = {p.axis: p for p in plane_lines(proj, SETTINGS)}
    assert {a: p.enabled for a, p in lines.items()} == {"x": False, "y": True, "z": True}
    assert (lines["y"].du, lines["y"].dv) == (pytest.approx(0.0), pytest.approx(1.0))
    assert (lines["z"].du, lines["z"].dv) == (pytest.approx(-1.0), pytest.approx(0.0, abs=1e-15))


def test_view_exactly_along_y_disables_the_y_plane():
    lines = plane_lines(rotated_scene(LOOK_ALONG_Y).projection(SETTINGS), SETTINGS)
    assert [(p.axis, p.enabled) for p in lines] == [("x", True), ("y", False), ("z", True)]


@pytest.mark.parametrize(("travel", "axis"), [((30.0, 0.0), "z"), ((-30.0, 0.0), "z"),
                                              ((0.0, -30.0), "y"), ((0.0, 30.0), "y"),
                                              ((21.0, 21.0), None)])
def test_plane_drags_looking_along_x_are_finite(travel, axis):
    rig = Rig(rotated_scene(LOOK_ALONG_X))
    rig.down(1, 20.0 / W_MM, 0.5)
    rig.down(2, 0.5, 0.5)
    x_before = rig.scene.planes[0]
    k = UNITS_PER_MM * rig.mpu
    items = commands(rig.move_mm(2, *travel))
    assert rig.state is State.PlaneDrag
    (move,) = items
    assert isinstance(move, MovePlane)
    assert move.axis != "x"
    if axis is not None:
        assert move.axis == axis
        assert abs(move.delta) == pytest.approx(30.0 * k)
    for _ in range(50):
        for c in commands(rig.move_mm(2, 7.0, -7.0)):
            assert math.isfinite(c.delta)
    assert rig.scene.planes[0] == x_before
    assert rig.scene.bounds.contains(rig.scene.planes, tol=0.0)


def test_box_place_looking_along_x_is_finite():
    """Looking exactly along x (pan 0) the eye lies in the y and z planes and the central
    ray is parallel to them: only the x plane can be hit, by every ray."""
    boxes = (Box((-25.0, 60.0, 80.0), (20.0, 20.0, 20.0)),  # off the central ray
             Box((25.0, -100.0, -50.0), (20.0, 20.0, 20.0)))
    rig = Rig(rotated_scene(LOOK_ALONG_X, selection_mode=True, boxes=boxes))
    assert rig.down(1, 0.5, 0.5)[0].target is State.Trackball
    (place,) = commands(rig.down(2, 0.55, 0.45))
    assert isinstance(place, PlaceBoxes)
    for c in place.centers:
        assert c is not None
        assert all_finite(c)
        assert rig.scene.bounds.contains(c, tol=0.0)
        assert c[0] == rig.scene.planes[0]
    assert place.centers[0] == (0.0, pytest.approx(-18.0), pytest.approx(18.0))


def test_rays_exactly_parallel_to_the_planes():
    bounds = Bounds()
    planes = bounds.center
    cx, cy, cz = planes
    # straight down, inside the x and y planes themselves: only the z plane is hit
    hit = ray_planes((cx, cy, 500.0), (0.0, 0.0, -1.0), planes, bounds)
    assert hit == (cx, cy, cz)
    # parallel to every plane it could meet in front of it, going away: nothing
    assert ray_planes((cx, cy, 500.0), (0.0, 0.0, 1.0), planes, bounds) is None
    # parallel to the z plane and lying in it: meets x and y planes, never divides by 0
    for d in [(1.0, 0.0, 0.0), (0.0, -1.0, 0.0), (-0.0, 1.0, 0.0), (_S, _S, 0.0)]:
        p = ray_planes((-500.0 * d[0] + cx, -500.0 * d[1] + cy, cz), d, planes, bounds)
        assert p is not None
        assert all_finite(p)
        assert p[2] == cz
    # a direction component far below the tolerance, but not zero
    p = ray_planes((cx, cy, 500.0), (1e-300, -1e-300, -1.0), planes, bounds)
    assert p is not None and all_finite(p)
    assert p == (pytest.approx(cx, abs=1e-290), pytest.approx(cy), cz)


def test_box_rays_exactly_parallel_to_the_faces():
    box = Box((0.0, 0.0, 0.0), (20.0, 20.0, 20.0))
    # grazing along a face plane (x = 10 exactly), straight down: enters through the top
    hit = ray_box((10.0, 0.0, 100.0), (0.0, 0.0, -1.0), box)
    assert hit == (90.0, 2, 1)
    # parallel to x faces and outside the slab: a miss, not a NaN
    assert ray_box((10.0 + 1e-9, 0.0, 100.0), (0.0, 0.0, -1.0), box) is None
    # parallel and behind
    assert ray_box((0.0, 0.0, 100.0), (0.0, 0.0, 1.0), box) is None
    hit = pick_box((0.0, -100.0, 0.0), (0.0, 1.0, 0.0), (box, Box((0.0, 50.0, 0.0), (4, 4, 4))))
    assert hit is not None and (hit.box, hit.axis, hit.sign, hit.distance) == (0, 1, -1, 90.0)


def test_projection_rays_looking_along_x_are_finite():
    proj = rotated_scene(LOOK_ALONG_X).projection(SETTINGS)
    for u, v in [(0.0, 0.0), (ASPECT, 1.0), (-ASPECT, -1.0)]:
        origin, direction = proj.ray(u, v)
        assert all_finite((origin, direction))
        assert direction[0] < 0.0  # into the screen is world -x
    _, direction = proj.ray(0.0, 0.0)
    assert direction == (pytest.approx(-1.0), pytest.approx(0.0, abs=1e-15),
                         pytest.approx(0.0, abs=1e-15))


# ============================================================================ trackball
def test_trackball_far_outside_the_sphere_is_finite_and_gentle():
    """A 1 km wide wall (aspect 1000): a touch near the far corner is ~1000 trackball radii
    from the centre, on the hyperbolic sheet.  1 mm finger steps give finite, tiny turns."""
    surface = Surface(100000, 100, 1e6, 1000.0)
    rig = Rig(Scene(aspect=surface.aspect), surface=surface)
    rig.down(1, 1.0 - 1000.0 / 1e6, 0.9)  # 1 m from the right edge, 100 mm from the bottom
    assert rig.state is State.Trackball
    r = SETTINGS.trackball_radius
    one_mm = 2.0 / 1000.0  # view units
    for step in [(1.0, 0.0), (-1.0, 0.0), (0.0, -1.0), (0.0, 1.0), (0.7, -0.7)]:
        rig.pos[1] = (rig.pos[1][0] + step[0] / 1e6, rig.pos[1][1] + step[1] / 1000.0)
        (rot,) = commands(rig.move(1, *rig.pos[1]))
        assert all_finite(rot.q)
        assert abs(qt.norm(rot.q) - 1.0) <= 1e-12
        assert 0.0 < quat_angle(rot.q) <= one_mm / r
    assert abs(qt.norm(rig.scene.camera.rotation) - 1.0) <= 1e-12


def test_trackball_is_smooth_across_the_edge_of_the_sphere():
    """Equal finger steps from the centre out across the sphere's rim onto the sheet: the
    turn per step changes gradually (the sheet joins the sphere with the same slope)."""
    for y in (0.5, 0.3):
        rig = Rig()
        rig.down(1, 0.5, y)
        per_step = []
        for i in range(1, 470):
            (rot,) = commands(rig.move(1, 0.5 + 0.001 * i, y))
            per_step.append(quat_angle(rot.q))
        jumps = [abs(a - b) for a, b in itertools.pairwise(per_step)]
        assert max(jumps) < 0.02 * max(per_step)
        assert min(per_step) > 0.0


def test_trackball_touch_exactly_at_the_centre_and_on_the_rim():
    rig = Rig()
    rig.down(1, 0.5, 0.5)  # (u, v) = (0, 0) exactly: the top of the sphere
    r = SETTINGS.trackball_radius
    rim_x = 0.5 + r / math.sqrt(2.0) / (2.0 * ASPECT)  # d = r / sqrt(2): sphere meets sheet
    for x in (rim_x, math.nextafter(rim_x, 1.0), math.nextafter(rim_x, 0.0), 0.5):
        for c in commands(rig.move(1, x, 0.5)):
            assert all_finite(c.q)
    assert abs(qt.norm(rig.scene.camera.rotation) - 1.0) <= 1e-12


# ============================================================================ RST degenerate
def test_rst_with_both_fingers_on_the_same_point():
    rig = Rig()
    rig.down(1, 0.5, 0.5)
    assert commands(rig.down(2, 0.5, 0.5)) == []
    assert rig.state is State.RST
    assert rig.move(2, 0.5, 0.5) == []
    # one finger leaves the other: the old distance is 0, so no scale or angle yet
    items = commands(rig.move_mm(2, 5.0, 0.0))
    assert [type(c) for c in items] == [Pan]
    assert all_finite(items)
    # now apart: a normal pinch
    z0 = rig.scene.camera.zoom
    items = commands(rig.move_mm(2, 5.0, 0.0))
    assert all_finite(items)
    assert rig.scene.camera.zoom == pytest.approx(2.0 * z0)
    # back onto the same point: the new distance is 0, no division by zero
    items = commands(rig.move(2, 0.5, 0.5))
    assert [type(c) for c in items] == [Pan]
    assert all_finite(items)
    # both fingers move together while on the same point: pans only
    for _ in range(5):
        for ident in (1, 2):
            for c in commands(rig.move_mm(ident, 3.0, -2.0)):
                assert isinstance(c, Pan) and all_finite(c)
    cam = rig.scene.camera
    assert all_finite((cam.rotation, cam.pan, cam.zoom))


# ============================================================================ scene extremes
def test_malformed_and_huge_scene_commands_keep_the_scene_valid():
    scene = Scene(aspect=ASPECT)
    bounds = scene.bounds
    for command in [Pan(math.nan, 0.0), Pan(math.inf, 1.0), Pan(1e308, -1e308),
                    MovePlane("x", math.nan), MovePlane("y", 1e308), MovePlane("z", -math.inf),
                    Rotate((math.nan, 0.0, 0.0, 0.0)), RotateZ(math.inf), RotateZ(1e300)]:
        scene = apply(scene, command, SETTINGS)
        cam = scene.camera
        assert all_finite((cam.rotation, cam.pan, cam.zoom)), command
        assert abs(qt.norm(cam.rotation) - 1.0) <= 1e-9
        assert bounds.contains(scene.planes, tol=0.0)
    assert scene.planes[1] == bounds.ranges[1][1]
    assert max(abs(p) for p in scene.camera.pan) <= 1e3 * bounds.radius


_TURN = qt.from_axis_angle((0.0, 0.0, 1.0), 0.3)


@pytest.mark.parametrize(("q", "turn"), [
    ((0.0, 0.0, 0.0, 0.0), qt.IDENTITY),         # no rotation at all: ignored
    ((1e200, 0.0, 0.0, 0.0), qt.IDENTITY),       # a scaled identity: squares overflow
    ((1e-200, 0.0, 0.0, 0.0), qt.IDENTITY),      # a scaled identity: squares underflow
    (tuple(1e200 * c for c in _TURN), _TURN),    # a scaled turn is that turn
    (tuple(1e-170 * c for c in _TURN), _TURN),
])
def test_rotate_commands_with_scaled_or_zero_quaternions_keep_the_view(q, turn):
    """A Rotate is a direction in quaternion space: its scale must not matter, and a zero
    quaternion (no rotation) must not throw the user's view back to the identity."""
    start = qt.from_axis_angle((1.0, 0.0, 0.0), 0.7)
    scene = rotated_scene(start)
    rotation = apply(scene, Rotate(q), SETTINGS).camera.rotation
    expected = qt.compose(turn, start)
    assert rotation == tuple(pytest.approx(c, abs=1e-12) for c in expected)


# ============================================================================ Bounds.parse
@pytest.mark.parametrize("text", [
    "", "1,2,3,4,5", "1,2,3,4,5,6,7", "a,b,c,d,e,f", "1,2,3,4,5,x", "1,2,,4,5,6",
    "0,0,0,1,0,1", "2,1,0,1,0,1", "0,1,0,1,5,-5", "nan,1,0,1,0,1", "0,inf,0,1,0,1",
    "-inf,0,0,1,0,1", "1;2;3;4;5;6",
])
def test_bounds_parse_rejects_bad_text(text):
    with pytest.raises(ValueError, match="bounds"):
        Bounds.parse(text)


def test_bounds_parse_accepts_six_numbers():
    assert Bounds.parse("-90,90,-126,90,-72,108").ranges == MNI_BRAIN
    assert Bounds.parse(" -1.5e1, 2 ,0,1e-3, -7 ,7").ranges == ((-15.0, 2.0), (0.0, 0.001),
                                                                  (-7.0, 7.0))


def test_bounds_constructor_checks_its_ranges():
    with pytest.raises(ValueError, match="three"):
        Bounds(((0.0, 1.0), (0.0, 1.0)))
    with pytest.raises(ValueError, match="y"):
        Bounds(((0.0, 1.0), (1.0, 1.0), (0.0, 1.0)))


# ============================================================================ fiber boxes at vertices
# (more in test_fibers_select.py: zero-size boxes as points, touching faces/edges/corners)
def test_boxes_touching_a_streamline_exactly_at_a_vertex():
    """A box face, edge or corner through a vertex selects the streamline, by the segment test
    and by the vertex-only test, in the index at three cell sizes as in brute force (``both``)."""
    from test_fibers_select import both, lines

    tr = lines([(0.0, 0.0, 0.0), (1.0, 0.0, 0.0), (2.0, 0.0, 0.0)], [(0.0, 3.0, 0.0), (2.0, 3.0, 0.0)])
    face = Box((2.5, 0.0, 0.0), (1.0, 1.0, 1.0))       # x in [2, 3]: its face holds the last vertex
    corner = Box((1.5, 0.5, 0.5), (1.0, 1.0, 1.0))     # min corner = the middle vertex
    edge = Box((1.0, -0.5, -0.5), (1.0, 1.0, 1.0))     # the segment runs along its edge y = z = 0
    for box in (face, corner, edge):
        assert both(tr, [box]) == [0], box
        assert both(tr, [box], vertex_only=True) == [0], box
    just_past = Box((2.5 + 1e-9, 0.0, 0.0), (1.0, 1.0, 1.0))
    assert both(tr, [just_past]) == [] and both(tr, [just_past], vertex_only=True) == []


def test_zero_size_boxes_at_float32_vertices_and_between_them():
    """Streamlines are float32: a point box at a vertex's own (float32) coordinates is a hit;
    a point box on the segment between two vertices is a hit for the segment test only."""
    from test_fibers_select import both, lines

    tr = lines([(0.1, 0.2, 0.3), (0.7, 0.2, 0.3)])
    x0, y, z = (float(np.float32(v)) for v in (0.1, 0.2, 0.3))
    at_vertex = Box((x0, y, z), (0.0, 0.0, 0.0))
    between = Box((0.4, y, z), (0.0, 0.0, 0.0))
    assert both(tr, [at_vertex]) == [0] and both(tr, [at_vertex], vertex_only=True) == [0]
    assert both(tr, [between]) == [0] and both(tr, [between], vertex_only=True) == []
    assert both(tr, [at_vertex, between]) == [0]
    assert both(tr, [Box((0.4, y + 1e-6, z), (0.0, 0.0, 0.0))]) == []


# ============================================================================ device extremes
def _threem(fingers, count, scan_time):
    """test_hid_digitizer's 3M report with its 16-bit Scan Time (bytes 62..63) filled in."""
    from test_hid_digitizer import threem_report

    buf = bytearray(threem_report(fingers, count))
    buf[62:64] = (scan_time & 0xFFFF).to_bytes(2, "little")
    return bytes(buf)


def test_a_wrapping_16_bit_scan_time_does_not_move_time_backwards():
    """The decoder stamps contacts with the host's clock (the transport's ``t``), not with the
    device's Scan Time counter, so the counter wrapping 0xFFFF -> 0 changes nothing."""
    from devices.hid import fixture
    from devices.hid.digitizer import DigitizerDecoder

    wrapping = DigitizerDecoder.from_descriptor(fixture("hybrid"))
    steady = DigitizerDecoder.from_descriptor(fixture("hybrid"))
    outs = ([], [])
    for k in range(40):
        t = 0.005 * k
        fingers = [(1, 1, 100 + 50 * k, 200)]
        outs[0].extend(wrapping.decode(_threem(fingers, 1, 0xFF00 + 50 * k), t))  # wraps at k = 6
        outs[1].extend(steady.decode(_threem(fingers, 1, 50 * k), t))
    assert outs[0] == outs[1]
    assert [c.t for c in outs[0]] == [0.005 * k for k in range(40)]
    assert not wrapping.warnings


def test_identical_report_times_and_exact_ends_of_the_logical_range():
    from devices.hid import fixture
    from devices.hid.digitizer import DigitizerDecoder

    d = DigitizerDecoder.from_descriptor(fixture("hybrid"))
    a = d.decode(_threem([(1, 1, 0, 32767)], 1, 7), 1.0)
    b = d.decode(_threem([(1, 1, 32767, 0)], 1, 7), 1.0)  # same scan, same host time
    assert [(c.t, c.type, c.x, c.y) for c in a + b] == [(1.0, DOWN, 0.0, 1.0), (1.0, MOVE, 1.0, 0.0)]
    assert not d.warnings
    # a miscalibrated device beyond its logical maximum: clamped to exactly 1, and counted
    (c,) = d.decode(_threem([(1, 1, 40000, 65535)], 1, 8), 1.0)
    assert (c.x, c.y) == (1.0, 1.0)
    assert d.warnings["X above logical maximum"] == d.warnings["Y above logical maximum"] == 1


# ============================================================================ degenerate volumes
@pytest.fixture(scope="module")
def gl():
    from render_rig import gl_context

    yield from gl_context()


def _nifti(tmp_path, name, data):
    import nibabel as nib

    path = tmp_path / f"{name}.nii.gz"
    nib.save(nib.Nifti1Image(np.asarray(data, np.float32), np.eye(4)), path)
    return path


_SLAB = np.zeros((12, 12, 12))
_SLAB[:, :, 6] = 1.0


@pytest.mark.gl
@pytest.mark.parametrize(("name", "data", "iso", "triangles"), [
    ("constant", np.full((12, 12, 12), 7.0), 7.0, 0),        # iso exactly at the constant
    ("constant_below", np.full((12, 12, 12), 7.0), 6.5, 0),  # all inside: no boundary in the grid
    ("zero", np.zeros((12, 12, 12)), 0.5, 0),
    ("one_voxel_thick", np.ones((1, 12, 12)), 0.5, 0),       # no cell at all
    ("slab", _SLAB, 0.5, None),                              # one voxel thick inside the grid
])
def test_degenerate_volumes_through_the_data_layer_and_gpu_marching_cubes(gl, tmp_path, name, data, iso,
                                                                          triangles):
    from renderers.isosurface import IsoVolume
    from touchframe.data.volumes import Volume

    vol = Volume.from_path(_nifti(tmp_path, name, data))
    assert vol.data.shape == data.shape and not vol.warnings
    mesh = IsoVolume(gl.ctx, vol.data, vol.affine).mesh(iso)
    vertices, _ = mesh.read_back()
    if triangles is not None:
        assert mesh.triangle_count == triangles and vertices.shape == (0, 3)
    else:  # the two faces of the slab, half a voxel either side of z = 6
        assert mesh.triangle_count >= 2 * 2 * 11 * 11
        assert set(np.round(vertices[:, 2], 6)) == {5.5, 6.5}
        assert vertices[:, :2].min() >= 0.0 and vertices[:, :2].max() <= 11.0


@pytest.mark.gl
def test_an_all_zero_context_renders_white_with_one_warning(gl, tmp_path):
    from renderers.frame import OffscreenFrame
    from renderers.illustrative import IllustrativeRenderer
    from touchframe.camera import Camera, Projection
    from touchframe.commands.scene_inputs import render_scene
    from touchframe.data.from_toml import load_scene

    _nifti(tmp_path, "zero", np.zeros((12, 12, 12)))
    (tmp_path / "zero.toml").write_text('[scene]\nname = "zero"\n\n[[context]]\nname = "v"\n'
                                        'file = "zero.nii.gz"\nlabel = 1\n')
    spec = load_scene(tmp_path / "zero.toml")
    scene = render_scene(spec, spec.bounds())
    r = IllustrativeRenderer()
    try:
        r.prepare(gl, scene)
        projection = Projection(Camera(), scene.bounds.center, scene.bounds.radius, 1.0, 30.0)
        image = OffscreenFrame(gl).render(r, projection, (32, 32), 1)
        warnings = [w for w in r.warnings if "empty" in w]
    finally:
        r.release()
        gl.targets.release()
        gl.ctx.detect_framebuffer(0).use()
    assert (image == 255).all()
    assert warnings == ["surface 'v' is empty (nothing at the iso-value)"]


# ============================================================================ rendering far away and up close
def _ball_scene(offset):
    """A 36 mm ball (a distance field on a 48^3 grid) whose affine puts it at ``offset`` mm."""
    from renderers.base import RenderScene, VolumeSurface

    n, c = 48, 23.8
    g = np.indices((n, n, n), dtype=np.float64)
    field = (18.0 - np.sqrt(((g - c) ** 2).sum(axis=0))).astype(np.float32)
    affine = np.eye(4)
    affine[:3, 3] = offset
    centre = np.asarray(offset, dtype=np.float64) + c
    bounds = Bounds(tuple((float(x) - 24.0, float(x) + 24.0) for x in centre))  # type: ignore[arg-type]
    return RenderScene(bounds, (VolumeSurface("ball", field, affine, 0.0),))


def _ink(gl, scene, camera, size=96, planes=None):
    from renderers.base import FrameState
    from renderers.frame import OffscreenFrame
    from renderers.illustrative import IllustrativeRenderer
    from touchframe.camera import Projection

    r = IllustrativeRenderer()
    try:
        r.prepare(gl, scene)
        projection = Projection(camera, scene.bounds.center, scene.bounds.radius, 1.0, 30.0)
        image = OffscreenFrame(gl).render(r, projection, (size, size), 1, state=FrameState(planes=planes))
    finally:
        r.release()
        gl.targets.release()
        # the iso-surface extractor re-binds the framebuffer that was bound: not a released one
        gl.ctx.detect_framebuffer(0).use()
    return np.all(image == 0, axis=2)


@pytest.mark.gl
@pytest.mark.parametrize("zoom", [1.0, 8.0, SETTINGS.zoom_max])
def test_hatching_10_5_mm_from_the_origin_matches_the_origin(gl, zoom):
    """float32 world positions ~1e5 mm step by 0.008 mm; at zoom_max the line spacing is a few
    hundredths of a mm, so a plane test on raw world coordinates would lose the lines. The
    strokes far away must look like the strokes at the origin: same ink, same count of strokes
    across the image, no more jagged."""
    from touchframe.camera import Camera
    from touchframe.commands.bench.render_trades import jaggedness

    near = _ink(gl, _ball_scene((0.0, 0.0, 0.0)), Camera(zoom=zoom))
    far = _ink(gl, _ball_scene((1e5, -1e5, 3e4)), Camera(zoom=zoom))
    assert near.mean() > 0.03
    assert far.mean() == pytest.approx(near.mean(), abs=0.01)
    row = far.shape[0] // 2 + 5
    strokes = [int(np.count_nonzero(np.diff(ink[row].astype(np.int8)) == 1)) for ink in (near, far)]
    assert abs(strokes[0] - strokes[1]) <= 1 and strokes[0] >= 3, strokes
    assert jaggedness(far) <= jaggedness(near) + 0.06


@pytest.mark.gl
def test_a_view_exactly_parallel_to_the_cutting_planes(gl):
    """Looking exactly along x, the y and z planes are seen edge-on: which side of them is cut
    away is a tie. The picture must be one of its neighbours' (the view turned 1e-4 rad either
    way), pixel for pixel, not a third, broken one."""
    from touchframe.camera import Camera

    scene = _ball_scene((0.0, 0.0, 0.0))
    planes = tuple(float(c) for c in scene.bounds.center)
    exact = _ink(gl, scene, Camera(rotation=LOOK_ALONG_X), planes=planes)
    plain = _ink(gl, scene, Camera(rotation=LOOK_ALONG_X))
    assert (exact != plain).mean() > 0.005  # the cut shows
    differ = []
    for axis in ((0.0, 1.0, 0.0), (0.0, 0.0, 1.0)):
        for turn in (1e-4, -1e-4):
            q = qt.compose(qt.from_axis_angle(axis, turn), LOOK_ALONG_X)
            differ.append(float((exact != _ink(gl, scene, Camera(rotation=q), planes=planes)).mean()))
    assert min(differ) <= 0.002, differ
