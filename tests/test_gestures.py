"""The gesture machine, transition by transition, with the values of the commands it emits.

Every test drives ``GestureMachine.handle`` directly with clean ``TouchEvent``s and applies
the commands to a ``Scene`` exactly as ``touchframe.replay.Session`` does, so the numbers
checked here (pan in mm, angles in radians, zoom factors, plane positions) are the ones a
replay produces.  The surface is 1600 x 900 mm with 1 px = 1 mm (aspect 16:9), so a finger
travel of ``d`` mm is ``d * 2 / 900`` view units on both axes.

The spec is the diagram in ``touchframe/gestures/states.py`` and docs/architecture.md "Gesture
machine" (``tests/test_architecture_doc.py`` checks that one against ``State``).
"""

from __future__ import annotations

import math
import re
from dataclasses import replace

import pytest
from rig import ASPECT, H_MM, SETTINGS, UNITS_PER_MM, W_MM, Rig, commands, transitions

from touchframe import quaternion as qt
from touchframe.camera import touch_to_view
from touchframe.events import CANCEL, DOUBLE_TAP, MOVE, TAP, UP, TouchEvent
from touchframe.gestures import State, Transition
from touchframe.gestures import states as states_module
from touchframe.gestures.planes import plane_lines
from touchframe.scene import Scene, apply
from touchframe.scene_commands import (
    MoveBox,
    MovePlane,
    Pan,
    PlaceBoxes,
    Rotate,
    RotateZ,
    ToggleSelection,
    Zoom,
)
from touchframe.touch_surface import Surface

# Where touches land (normalized surface coordinates): 20 mm into a band, or well inside.
IN_X, IN_Y = 20.0 / W_MM, 20.0 / H_MM
EDGES = {
    "left": (IN_X, 0.5),
    "right": (1.0 - IN_X, 0.5),
    "top": (0.5, IN_Y),
    "bottom": (0.5, 1.0 - IN_Y),
}
CORNERS = {
    "top-left": (IN_X, IN_Y),
    "top-right": (1.0 - IN_X, IN_Y),
    "bottom-left": (IN_X, 1.0 - IN_Y),
    "bottom-right": (1.0 - IN_X, 1.0 - IN_Y),
}
CENTER = (0.5, 0.5)
INSIDE_A = (0.4, 0.45)
INSIDE_B = (0.6, 0.55)


def dx(mm: float) -> float:
    return mm / W_MM


def dy(mm: float) -> float:
    return mm / H_MM



def steps(items: list) -> list[tuple[State, State, int]]:
    """(from, to, touch) of each transition; the reason text is free-form, not checked."""
    return [(i.source, i.target, i.touch) for i in items if isinstance(i, Transition)]



def view(x: float, y: float) -> tuple[float, float]:
    return touch_to_view(x, y, ASPECT)


def polar(x: float, y: float) -> float:
    u, v = view(x, y)
    return math.atan2(v, u)


def wrap(angle: float) -> float:
    return math.remainder(angle, 2.0 * math.pi)


def quat_angle(q) -> float:
    w, x, y, z = q
    return 2.0 * math.atan2(math.sqrt(x * x + y * y + z * z), abs(w))


def quat_axis(q) -> tuple[float, float, float]:
    w, x, y, z = q
    n = math.sqrt(x * x + y * y + z * z)
    s = 1.0 if w >= 0 else -1.0
    return (s * x / n, s * y / n, s * z / n)


def rotated_scene(q, **kw) -> Scene:
    scene = Scene(aspect=ASPECT, **kw)
    return replace(scene, camera=replace(scene.camera, rotation=q))


def world_at(scene: Scene, u: float, v: float) -> tuple[float, float, float]:
    """The world point seen at view point (u, v) in the plane through the scene centre."""
    proj = scene.projection(SETTINGS)
    mpu = proj.mm_per_unit
    px, py = scene.camera.pan
    p = qt.rotate(qt.conjugate(scene.camera.rotation), (u * mpu - px, v * mpu - py, 0.0))
    c = proj.center
    return (p[0] + c[0], p[1] + c[1], p[2] + c[2])


def screen_of(scene: Scene, p) -> tuple[float, float]:
    u, v, depth = scene.projection(SETTINGS).world_to_view(p)
    assert depth > 0
    return u, v


def screen_touch_of(scene: Scene, p) -> tuple[float, float]:
    """Normalized surface position (x, y) where world point p is drawn."""
    u, v = screen_of(scene, p)
    return (u / ASPECT + 1.0) * 0.5, (1.0 - v) * 0.5


def approx(value, rel=1e-9, abs=1e-9):  # same keywords as pytest.approx
    return pytest.approx(value, rel=rel, abs=abs)


# ============================================================================ state names
def _diagram() -> str:
    return states_module.__doc__ or ""


def _diagram_words() -> set[str]:
    return set(re.findall(r"\b[A-Z][A-Za-z]*\b", _diagram()))


def test_every_state_appears_in_the_diagram():
    words = _diagram_words()
    missing = [s.value for s in State if s.value not in words]
    assert missing == []


def test_state_like_words_in_the_diagram_are_states():
    """CamelCase (PlaneChoose) and all-caps (RST) words are state names; they must exist."""
    words = _diagram_words()
    state_like = {w for w in words
                  if re.fullmatch(r"[A-Z][a-z]+(?:[A-Z][a-z]*)+", w) or re.fullmatch(r"[A-Z]{2,}", w)}
    assert state_like, "the diagram has no state names at all"
    assert sorted(state_like - {s.value for s in State}) == []


def test_state_values_are_their_names():
    assert all(s.name == s.value for s in State)


# ============================================================================ Idle
@pytest.mark.parametrize("corner", sorted(CORNERS))
def test_idle_down_on_corner_enters_zoom(corner):
    rig = Rig()
    items = rig.down(7, *CORNERS[corner])
    assert steps(items) == [(State.Idle, State.Zoom, 7)]
    assert commands(items) == []
    assert rig.machine.overlay().zoom_corner == corner


@pytest.mark.parametrize("edge", sorted(EDGES))
def test_idle_down_on_edge_enters_border(edge):
    rig = Rig()
    items = rig.down(3, *EDGES[edge])
    assert steps(items) == [(State.Idle, State.Border, 3)]
    assert commands(items) == []
    assert rig.machine.overlay().edge_icon == (edge, "undecided", *EDGES[edge])


def test_idle_down_inside_enters_trackball():
    rig = Rig()
    assert transitions(rig.down(1, *CENTER)) == [("Idle", "Trackball")]
    assert commands(rig.machine.handle(TouchEvent(1.0, 1, MOVE, *CENTER), rig.scene)) == []


def test_idle_down_inside_in_selection_mode_off_the_boxes_is_trackball():
    rig = Rig(Scene(aspect=ASPECT, selection_mode=True))
    assert transitions(rig.down(1, *CENTER)) == [("Idle", "Trackball")]


def _box_top_touch(scene: Scene, box: int = 0) -> tuple[float, float]:
    b = scene.boxes[box]
    return screen_touch_of(scene, (b.center[0], b.center[1], b.center[2] + b.size[2] / 2))


def test_idle_down_on_box_face_in_selection_mode_enters_boxdrag():
    scene = Scene(aspect=ASPECT, selection_mode=True)
    rig = Rig(scene)
    items = rig.down(1, *_box_top_touch(scene, 1))
    assert steps(items) == [(State.Idle, State.BoxDrag, 1)]
    assert commands(items) == []
    assert rig.machine.overlay().lit_face == (1, 2, 1)


def test_box_face_outside_selection_mode_is_trackball():
    scene = Scene(aspect=ASPECT)
    rig = Rig(scene)
    assert transitions(rig.down(1, *_box_top_touch(scene))) == [("Idle", "Trackball")]


def test_last_touch_up_returns_to_idle():
    rig = Rig()
    rig.down(1, *CENTER)
    assert steps(rig.up(1)) == [(State.Trackball, State.Idle, 1)]
    assert rig.machine.touches == {}


# ============================================================================ Border
def test_border_waits_for_the_decision_distance():
    rig = Rig()
    rig.down(1, *EDGES["left"])
    assert rig.move_mm(1, 5.0, 5.0) == []  # 7.07 mm < 8 mm
    assert rig.move_mm(1, 0.0, 0.0) == []
    assert rig.state is State.Border
    assert rig.scene == Rig().scene


@pytest.mark.parametrize(("edge", "travel"), [
    ("left", (20.0, 0.0)), ("left", (30.0, -10.0)), ("right", (-25.0, 3.0)),
    ("top", (0.0, 20.0)), ("top", (-6.0, 12.0)), ("bottom", (4.0, -40.0)),
])
def test_border_across_edge_enters_translate_with_offset_from_the_start(edge, travel):
    """The first pan already contains the decision travel (offset from the initiation
    point), and finger down on screen (y grows) is a negative pan y."""
    rig = Rig()
    rig.down(1, *EDGES[edge])
    k = UNITS_PER_MM * rig.mpu
    items = rig.move_mm(1, *travel)
    assert transitions(items) == [("Border", "Translate")]
    (pan,) = commands(items)
    assert isinstance(pan, Pan)
    assert pan.dx == approx(travel[0] * k)
    assert pan.dy == approx(-travel[1] * k)
    assert rig.scene.camera.pan == (approx(travel[0] * k), approx(-travel[1] * k))


def test_translate_follows_the_finger_move_by_move():
    rig = Rig()
    rig.down(1, *EDGES["top"])
    k = UNITS_PER_MM * rig.mpu
    steps = [(3.0, 9.0), (10.0, 0.0), (-4.0, 25.0), (0.0, -60.0), (0.5, 0.25)]
    total_x = total_y = 0.0
    for i, (sx, sy) in enumerate(steps):
        items = rig.move_mm(1, sx, sy)
        total_x += sx
        total_y += sy
        if i == 0:
            assert transitions(items) == [("Border", "Translate")]
        (pan,) = commands(items)
        assert (pan.dx, pan.dy) == (approx(sx * k), approx(-sy * k))
    assert rig.scene.camera.pan == (approx(total_x * k), approx(-total_y * k))
    # the finger crossing back into the middle of the screen still translates
    rig.move(1, 0.5, 0.5)
    assert rig.state is State.Translate
    assert rig.scene.camera.pan[1] == approx(-(0.5 - IN_Y) * H_MM * k)


def test_translate_scales_with_the_zoom():
    scene = Scene(aspect=ASPECT)
    zoomed = replace(scene, camera=replace(scene.camera, zoom=4.0))
    rig = Rig(zoomed)
    rig.down(1, *EDGES["left"])
    (pan,) = commands(rig.move_mm(1, 40.0, 0.0))
    assert pan.dx == approx(40.0 * UNITS_PER_MM * scene.projection(SETTINGS).mm_per_unit / 4.0)


@pytest.mark.parametrize(("edge", "travel"), [
    ("left", (0.0, -20.0)), ("left", (3.0, 30.0)), ("right", (-2.0, 15.0)),
    ("top", (20.0, 0.0)), ("bottom", (-30.0, 5.0)), ("bottom", (12.0, 0.0)),
])
def test_border_along_edge_enters_rotatez_by_the_polar_angle(edge, travel):
    rig = Rig()
    x0, y0 = EDGES[edge]
    rig.down(1, x0, y0)
    items = rig.move_mm(1, *travel)
    assert transitions(items) == [("Border", "RotateZ")]
    (rot,) = commands(items)
    assert isinstance(rot, RotateZ)
    expected = wrap(polar(*rig.pos[1]) - polar(x0, y0))
    assert rot.angle == approx(expected, rel=1e-12, abs=1e-15)
    # the world turned by that angle on screen: the x axis now points at that angle
    u, v = rig.scene.projection(SETTINGS).axis_on_screen((1.0, 0.0, 0.0))
    assert math.atan2(v, u) == approx(expected)


def test_rotatez_signs_counter_clockwise_positive():
    rig = Rig()
    rig.down(1, *EDGES["bottom"])  # six o'clock
    (rot,) = commands(rig.move_mm(1, 30.0, 0.0))  # towards three o'clock: counter-clockwise
    assert rot.angle > 0.0
    rig = Rig()
    rig.down(1, *EDGES["left"])  # nine o'clock
    (rot,) = commands(rig.move_mm(1, 0.0, -30.0))  # up, towards twelve: clockwise
    assert rot.angle < 0.0


def test_rotatez_sums_to_the_total_polar_angle():
    rig = Rig()
    x0, y0 = EDGES["right"]
    rig.down(1, x0, y0)
    total = 0.0
    for step in [(0.0, -10.0), (0.0, -40.0), (-2.0, -100.0), (0.0, 55.0), (0.0, -200.0)]:
        for c in commands(rig.move_mm(1, *step)):
            total += c.angle
    assert rig.state is State.RotateZ
    assert total == approx(wrap(polar(*rig.pos[1]) - polar(x0, y0)))
    w, x, y, z = rig.scene.camera.rotation
    assert (x, y) == (0.0, 0.0)
    assert 2.0 * math.atan2(z, w) == approx(total)


@pytest.mark.parametrize("edge", sorted(EDGES))
def test_border_plus_touch_inside_enters_planechoose(edge):
    rig = Rig()
    rig.down(1, *EDGES[edge])
    items = rig.down(2, *INSIDE_B)
    assert steps(items) == [(State.Border, State.PlaneChoose, 2)]
    assert commands(items) == []


@pytest.mark.parametrize(("first", "second"), [
    (EDGES["left"], EDGES["right"]), (EDGES["top"], EDGES["top"]),
    (EDGES["bottom"], CORNERS["top-right"]), (EDGES["right"], (1.0, 0.3)),
])
def test_border_plus_touch_on_the_frame_is_invalid(first, second):
    rig = Rig()
    rig.down(1, *first)
    items = rig.down(2, second[0], second[1] + (0.01 if first == second else 0.0))
    assert transitions(items) == [("Border", "Invalid")]
    assert commands(items) == []


# ============================================================================ Trackball
R_BALL = SETTINGS.trackball_radius * min(1.0, ASPECT)


def _sphere(u: float, v: float) -> tuple[float, float, float]:
    return u, v, math.sqrt(R_BALL * R_BALL - u * u - v * v)


def test_trackball_moving_right_turns_the_front_towards_plus_x():
    rig = Rig()
    rig.down(1, *CENTER)
    (rot,) = commands(rig.move_mm(1, 10.0, 0.0))
    assert isinstance(rot, Rotate)
    front = qt.rotate(rot.q, (0.0, 0.0, 1.0))
    assert front[0] > 0.0
    assert front[1] == approx(0.0, abs=1e-15)
    assert quat_axis(rot.q) == (approx(0.0), approx(1.0), approx(0.0))
    du = 10.0 * UNITS_PER_MM
    assert quat_angle(rot.q) == approx(math.asin(du / R_BALL), rel=1e-12)
    assert abs(qt.norm(rot.q) - 1.0) < 1e-15
    # applied to the camera: the world point that faced the user now lies towards +x
    world_front = (0.0, 0.0, 1.0)  # identity camera: view +z is world +z
    assert qt.rotate(rig.scene.camera.rotation, world_front)[0] > 0.0


def test_trackball_moving_up_turns_the_front_towards_plus_y():
    rig = Rig()
    rig.down(1, *CENTER)
    (rot,) = commands(rig.move_mm(1, 0.0, -10.0))
    front = qt.rotate(rot.q, (0.0, 0.0, 1.0))
    assert front[1] > 0.0
    assert front[0] == approx(0.0, abs=1e-15)
    assert quat_axis(rot.q) == (approx(-1.0), approx(0.0), approx(0.0))


def test_trackball_rotation_maps_the_previous_sphere_point_to_the_new_one():
    rig = Rig()
    rig.down(1, 0.45, 0.55)
    a = _sphere(*view(0.45, 0.55))
    (rot,) = commands(rig.move(1, 0.47, 0.52))
    b = _sphere(*view(0.47, 0.52))
    assert qt.rotate(rot.q, a) == (approx(b[0]), approx(b[1]), approx(b[2]))
    assert rig.scene.camera.rotation == tuple(approx(c) for c in rot.q)


def test_trackball_moves_compose_on_the_camera():
    rig = Rig()
    rig.down(1, *CENTER)
    q = qt.IDENTITY
    for step in [(5.0, 0.0), (0.0, 7.0), (-3.0, -3.0), (20.0, 1.0)]:
        (rot,) = commands(rig.move_mm(1, *step))
        q = qt.compose(rot.q, q)
    assert rig.scene.camera.rotation == tuple(approx(c, abs=1e-15) for c in q)


def test_trackball_plus_touch_inside_enters_rst():
    rig = Rig()
    rig.down(1, *INSIDE_A)
    items = rig.down(2, *INSIDE_B)
    assert steps(items) == [(State.Trackball, State.RST, 2)]
    assert commands(items) == []


def test_trackball_plus_touch_inside_in_selection_mode_enters_boxplace():
    rig = Rig(Scene(aspect=ASPECT, selection_mode=True))
    rig.down(1, *INSIDE_A)
    items = rig.down(2, *INSIDE_B)
    assert transitions(items) == [("Trackball", "BoxPlace")]
    (place,) = commands(items)
    assert isinstance(place, PlaceBoxes)


@pytest.mark.parametrize("where", [EDGES["top"], EDGES["right"], CORNERS["bottom-left"],
                                   (0.0, 0.5), (0.5, 1.0)])
def test_trackball_plus_touch_on_the_frame_is_invalid(where):
    rig = Rig()
    rig.down(1, *CENTER)
    items = rig.down(2, *where)
    assert transitions(items) == [("Trackball", "Invalid")]
    assert commands(items) == []


# ============================================================================ Zoom
@pytest.mark.parametrize("corner", sorted(CORNERS))
def test_zoom_150mm_towards_the_centre_doubles_or_halves(corner):
    rig = Rig()
    rig.down(1, *CORNERS[corner])
    sx = 1.0 if corner.endswith("left") else -1.0
    sy = 1.0 if corner.startswith("top") else -1.0
    product = 1.0
    for _ in range(3):  # 3 x (25 + 25) mm of Manhattan travel towards the centre
        items = rig.move_mm(1, 25.0 * sx, 25.0 * sy)
        (zoom,) = commands(items)
        assert isinstance(zoom, Zoom)
        product *= zoom.factor
    expected = 2.0 if corner.startswith("top") else 0.5
    assert product == approx(expected, rel=1e-12)
    assert rig.scene.camera.zoom == approx(expected, rel=1e-12)
    # back out to where it started: the zoom returns to 1
    rig.move(1, *CORNERS[corner])
    assert rig.scene.camera.zoom == approx(1.0, rel=1e-12)


@pytest.mark.parametrize(("corner", "travel", "expected"), [
    ("top-left", (150.0, 0.0), 2.0),       # pure horizontal counts in full
    ("top-left", (200.0, -50.0), 2.0),     # signed: 50 mm away cancels 50 mm towards
    ("top-right", (-75.0, 225.0), 4.0),    # 300 mm: two doublings
    ("bottom-right", (-150.0, 0.0), 0.5),
    ("bottom-left", (0.0, -300.0), 0.25),
    ("top-left", (-10.0, -5.0), 2.0 ** (-15.0 / 150.0)),  # into the corner: zoom out a bit
])
def test_zoom_uses_signed_manhattan_travel(corner, travel, expected):
    rig = Rig()
    x, y = CORNERS[corner]
    rig.down(1, x, y)
    rig.move(1, x + dx(travel[0]), y + dy(travel[1]))
    assert rig.scene.camera.zoom == approx(expected, rel=1e-12)
    assert rig.state is State.Zoom


# ============================================================================ planes
def _plane_rig(scene: Scene | None = None, edge: str = "left", second=CENTER) -> Rig:
    rig = Rig(scene)
    rig.down(1, *EDGES[edge])
    rig.down(2, *second)
    assert rig.state is State.PlaneChoose
    return rig


def test_planechoose_shows_the_identity_view_lines():
    rig = _plane_rig()
    ov = rig.machine.overlay()
    assert [(p.axis, p.enabled) for p in ov.plane_lines] == [("x", True), ("y", True), ("z", False)]
    x_line, y_line, z_line = ov.plane_lines
    assert (x_line.du, x_line.dv) == (approx(1.0), approx(0.0))  # x: screen right
    assert (y_line.du, y_line.dv) == (approx(0.0), approx(1.0))  # y: screen up
    assert math.hypot(z_line.du, z_line.dv) == approx(0.0)
    assert ov.plane_origin == CENTER
    assert ov.chosen_plane is None


def test_planechoose_waits_for_the_decision_distance():
    rig = _plane_rig()
    assert rig.move_mm(2, 7.0, 0.0) == []
    assert rig.move_mm(2, -14.0, 0.0) == []  # 7 mm the other way from the start
    assert rig.state is State.PlaneChoose


@pytest.mark.parametrize(("travel", "axis", "sign"), [
    ((20.0, 0.0), "x", 1.0), ((-20.0, 0.0), "x", -1.0),
    ((0.0, -20.0), "y", 1.0), ((0.0, 20.0), "y", -1.0),
    ((20.0, -10.0), "x", 1.0), ((9.0, 20.0), "y", -1.0),
])
def test_plane_is_chosen_by_direction_and_dragged_in_mm(travel, axis, sign):
    rig = _plane_rig()
    before = rig.scene.planes
    k = UNITS_PER_MM * rig.mpu
    items = rig.move_mm(2, *travel)
    assert steps(items[:1]) == [(State.PlaneChoose, State.PlaneDrag, 2)]
    (move,) = commands(items)
    assert isinstance(move, MovePlane)
    assert move.axis == axis
    along = travel[0] if axis == "x" else -travel[1]  # screen up is +y
    assert move.delta == approx(along * k)
    assert sign * move.delta > 0
    i = "xyz".index(axis)
    assert rig.scene.planes[i] == approx(before[i] + along * k)
    assert [p for j, p in enumerate(rig.scene.planes) if j != i] == \
        [p for j, p in enumerate(before) if j != i]


def test_planedrag_moves_only_along_the_chosen_line():
    rig = _plane_rig()
    k = UNITS_PER_MM * rig.mpu
    rig.move_mm(2, 10.0, 0.0)  # chooses x
    start = rig.scene.planes[0]
    assert commands(rig.move_mm(2, 0.0, 30.0)) == []  # perpendicular: nothing
    (move,) = commands(rig.move_mm(2, 12.0, 40.0))
    assert move == MovePlane("x", approx(12.0 * k))
    (move,) = commands(rig.move_mm(2, -50.0, 0.0))
    assert move.delta == approx(-50.0 * k)
    assert rig.scene.planes[0] == approx(start - 38.0 * k)
    assert rig.machine.overlay().chosen_plane == "x"


def test_planedrag_ignores_the_edge_finger():
    rig = _plane_rig()
    rig.move_mm(2, 0.0, -10.0)
    assert rig.state is State.PlaneDrag
    assert rig.move_mm(1, 0.0, 30.0) == []
    assert rig.state is State.PlaneDrag


def test_planes_are_clamped_to_the_bounds():
    rig = _plane_rig()
    lo, hi = rig.scene.bounds.ranges[0]
    rig.move(2, 0.95, 0.5)  # 720 mm of finger: far more than the 180 mm bounds
    assert rig.scene.planes[0] == hi
    rig.move(2, 0.97, 0.5)
    assert rig.scene.planes[0] == hi
    rig.move(2, 0.05, 0.5)
    assert rig.scene.planes[0] == lo
    assert rig.state is State.PlaneDrag


def test_tilted_axis_plane_drag_follows_the_projected_line():
    """With the camera tilted 60 deg about x the z axis line has length sin 60; a finger
    travel s along it moves the plane s / sin 60 so its projection follows the finger."""
    q = qt.from_axis_angle((1.0, 0.0, 0.0), -math.radians(60.0))
    rig = _plane_rig(rotated_scene(q))
    lines = {p.axis: p for p in rig.machine.overlay().plane_lines}
    assert lines["z"].enabled
    length = math.hypot(lines["z"].du, lines["z"].dv)
    assert length == approx(math.sin(math.radians(60.0)))
    k = UNITS_PER_MM * rig.mpu
    # finger 30 mm along the z line's screen direction
    ux, uy = lines["z"].du / length, lines["z"].dv / length
    items = rig.move_mm(2, 30.0 * ux, -30.0 * uy)
    (move,) = commands(items)
    assert move.axis == "z"
    assert move.delta == approx(30.0 * k / length)


def _axis_view_rotation(axis_angle_deg: float) -> tuple[float, float, float, float]:
    """A camera whose view direction is ``axis_angle_deg`` from world z, tilted towards the
    screen diagonal (so the z line is at 45 deg to both the x and the y lines)."""
    a = 1.0 / math.sqrt(2.0)
    return qt.from_axis_angle((a, -a, 0.0), math.radians(axis_angle_deg))


@pytest.mark.parametrize(("deg", "enabled"), [(0.0, False), (10.0, False), (14.0, False),
                                               (16.0, True), (30.0, True)])
def test_plane_within_15deg_of_the_view_is_disabled(deg, enabled):
    proj = rotated_scene(_axis_view_rotation(deg)).projection(SETTINGS)
    z_view = qt.rotate(proj.camera.rotation, (0.0, 0.0, 1.0))
    assert math.degrees(math.acos(z_view[2])) == approx(deg, abs=1e-9)
    lines = {p.axis: p for p in plane_lines(proj, SETTINGS)}
    assert lines["z"].enabled is enabled
    assert lines["x"].enabled and lines["y"].enabled


def _nearly_parallel_lines(first_deg: float) -> tuple[float, float, float, float]:
    """Tilt about x by ``first_deg`` puts the y and z lines on the same screen line (lengths
    cos and sin of the tilt); a 6 deg turn about world y separates them by a few degrees."""
    tilt = qt.from_axis_angle((1.0, 0.0, 0.0), math.radians(first_deg))
    return qt.compose(tilt, qt.from_axis_angle((0.0, 1.0, 0.0), math.radians(6.0)))


@pytest.mark.parametrize(("tilt", "disabled"), [(30.0, "z"), (-30.0, "z"), (60.0, "y"),
                                                (-60.0, "y")])
def test_of_two_planes_with_the_same_screen_direction_the_more_parallel_is_disabled(
        tilt, disabled):
    proj = rotated_scene(_nearly_parallel_lines(tilt)).projection(SETTINGS)
    lines = {p.axis: p for p in plane_lines(proj, SETTINGS)}
    y, z = lines["y"], lines["z"]
    ly, lz = math.hypot(y.du, y.dv), math.hypot(z.du, z.dv)
    # preconditions: neither axis is within 15 deg of the view; the lines are < 20 deg apart
    assert min(ly, lz) > math.sin(math.radians(SETTINGS.plane_axis_min_deg))
    between = math.degrees(math.acos(abs(y.du * z.du + y.dv * z.dv) / (ly * lz)))
    assert 0.5 < between < SETTINGS.plane_separation_deg
    assert (ly < lz) == (disabled == "y")  # the shorter line is the more parallel axis
    assert {a for a, p in lines.items() if not p.enabled} == {disabled}


def test_well_separated_oblique_lines_are_all_enabled():
    q = qt.compose(qt.from_axis_angle((1.0, 0.0, 0.0), math.radians(-50.0)),
                   qt.from_axis_angle((0.0, 0.0, 1.0), math.radians(35.0)))
    lines = plane_lines(rotated_scene(q).projection(SETTINGS), SETTINGS)
    assert all(p.enabled for p in lines)


def test_a_disabled_plane_cannot_be_chosen():
    """In the 60 deg tilt y and z share a screen line; a vertical move picks z, not y."""
    rig = _plane_rig(rotated_scene(_nearly_parallel_lines(60.0)))
    assert {p.axis: p.enabled for p in rig.machine.overlay().plane_lines} == \
        {"x": True, "y": False, "z": True}
    items = rig.move_mm(2, 0.0, -20.0)
    assert transitions(items) == [("PlaneChoose", "PlaneDrag")]
    assert commands(items)[0].axis == "z"


# ============================================================================ backward
def _planedrag_rig() -> Rig:
    rig = _plane_rig()
    rig.move_mm(2, 15.0, 0.0)
    assert rig.state is State.PlaneDrag
    return rig


@pytest.mark.parametrize("make", [_plane_rig, _planedrag_rig], ids=["PlaneChoose", "PlaneDrag"])
def test_losing_the_second_finger_returns_to_border(make):
    rig = make()
    before = rig.machine.state.value
    items = rig.up(2)
    assert transitions(items) == [(before, "Border")]
    assert commands(items) == []
    # the edge finger carries on as a fresh Border touch: decision counted from here
    assert rig.move_mm(1, 5.0, 0.0) == []
    items = rig.move_mm(1, 5.0, 0.0)
    assert transitions(items) == [("Border", "Translate")]
    assert commands(items)[0].dx == approx(10.0 * UNITS_PER_MM * rig.mpu)


def test_losing_the_second_finger_after_the_first_left_the_frame_is_trackball():
    rig = _plane_rig()
    assert rig.move(1, 0.3, 0.5) == []  # the edge finger slides inside: ignored for now
    assert transitions(rig.up(2)) == [("PlaneChoose", "Trackball")]


@pytest.mark.parametrize("make", [_plane_rig, _planedrag_rig], ids=["PlaneChoose", "PlaneDrag"])
def test_losing_the_first_finger_reclassifies_the_second(make):
    rig = make()
    before = rig.machine.state.value
    items = rig.up(1)
    assert transitions(items) == [(before, "Trackball")]
    # the trackball starts where the finger is: a small move is a small rotation
    (rot,) = commands(rig.move_mm(2, 1.0, 0.0))
    assert quat_angle(rot.q) < 2.0 * UNITS_PER_MM / R_BALL


@pytest.mark.parametrize("lift", [1, 2])
def test_rst_minus_one_returns_to_trackball(lift):
    rig = Rig()
    rig.down(1, *INSIDE_A)
    rig.down(2, *INSIDE_B)
    rig.move_mm(2, 20.0, 10.0)
    items = rig.up(lift)
    assert transitions(items) == [("RST", "Trackball")]
    assert commands(items) == []
    other = 3 - lift
    (rot,) = commands(rig.move_mm(other, 1.0, 0.0))
    assert quat_angle(rot.q) < 2.0 * UNITS_PER_MM / R_BALL


def test_boxplace_minus_one_is_reclassified():
    """The remaining finger has a box right under it (BoxPlace put it there): BoxDrag."""
    rig = Rig(Scene(aspect=ASPECT, selection_mode=True))
    rig.down(1, *INSIDE_A)
    rig.down(2, *INSIDE_B)
    assert transitions(rig.up(1)) == [("BoxPlace", "BoxDrag")]
    assert rig.machine.overlay().lit_face[0] == 1


@pytest.mark.parametrize(("first", "second", "lift", "target"), [
    (EDGES["left"], EDGES["right"], 1, "Border"),        # second on the right edge remains
    (EDGES["left"], CORNERS["top-right"], 1, "Zoom"),
    (EDGES["left"], CORNERS["top-right"], 2, "Border"),
    (CENTER, EDGES["top"], 1, "Border"),                  # from Trackball + frame
    (CENTER, EDGES["top"], 2, "Trackball"),
])
def test_invalid_reclassifies_the_remaining_touch(first, second, lift, target):
    rig = Rig()
    rig.down(1, *first)
    rig.down(2, *second)
    assert rig.state is State.Invalid
    assert commands(rig.move_mm(1, 30.0, 30.0)) == []  # inert
    assert commands(rig.move_mm(2, -30.0, 20.0)) == []
    items = rig.up(lift)
    assert transitions(items) == [("Invalid", target)]
    assert commands(items) == []


def test_invalid_reclassifies_where_the_touch_is_now():
    rig = Rig()
    rig.down(1, *EDGES["left"])
    rig.down(2, *EDGES["right"])
    rig.move(2, *CENTER)  # the second finger slid inside while Invalid
    assert transitions(rig.up(1)) == [("Invalid", "Trackball")]


def _rst_rig() -> Rig:
    rig = Rig()
    rig.down(1, *INSIDE_A)
    rig.down(2, *INSIDE_B)
    return rig


def _boxplace_rig() -> Rig:
    rig = Rig(Scene(aspect=ASPECT, selection_mode=True))
    rig.down(1, *INSIDE_A)
    rig.down(2, *INSIDE_B)
    return rig


TWO_TOUCH = {"PlaneChoose": _plane_rig, "PlaneDrag": _planedrag_rig, "RST": _rst_rig,
             "BoxPlace": _boxplace_rig}


@pytest.mark.parametrize("name", sorted(TWO_TOUCH))
def test_third_touch_in_a_two_touch_state_is_invalid(name):
    rig = TWO_TOUCH[name]()
    assert rig.state.value == name
    items = rig.down(3, 0.7, 0.3)
    assert steps(items) == [(State(name), State.Invalid, 3)]
    assert commands(items) == []
    assert commands(rig.move_mm(2, 20.0, 20.0)) == []
    assert rig.up(3) == []  # two still down: still Invalid
    assert rig.state is State.Invalid
    assert len(transitions(rig.up(2))) == 1  # one left: re-classified
    assert rig.state is not State.Invalid


def _translate_rig() -> Rig:
    rig = Rig()
    rig.down(1, *EDGES["left"])
    rig.move_mm(1, 10.0, 0.0)
    return rig


def _rotatez_rig() -> Rig:
    rig = Rig()
    rig.down(1, *EDGES["left"])
    rig.move_mm(1, 0.0, -10.0)
    return rig


def _zoom_rig() -> Rig:
    rig = Rig()
    rig.down(1, *CORNERS["top-left"])
    rig.move_mm(1, 5.0, 5.0)
    return rig


def _boxdrag_rig() -> Rig:
    scene = Scene(aspect=ASPECT, selection_mode=True)
    rig = Rig(scene)
    rig.down(1, *_box_top_touch(scene))
    rig.move_mm(1, 3.0, 0.0)
    return rig


ONE_TOUCH = {"Translate": _translate_rig, "RotateZ": _rotatez_rig, "Zoom": _zoom_rig,
             "BoxDrag": _boxdrag_rig}


FRAME_EXTRAS = [EDGES["bottom"], CORNERS["bottom-right"]]
IGNORED_EXTRAS = [(name, CENTER) for name in sorted(ONE_TOUCH)] + \
    [("BoxDrag", extra) for extra in FRAME_EXTRAS]  # a box drag is no frame gesture


@pytest.mark.parametrize(("name", "extra"), IGNORED_EXTRAS)
def test_extra_touches_are_ignored_while_the_gesture_continues(name, extra):
    plain, rig = ONE_TOUCH[name](), ONE_TOUCH[name]()
    assert rig.state.value == name
    assert rig.down(2, *extra) == []
    assert rig.move_mm(2, 25.0, -25.0) == []
    assert rig.down(3, 0.3, 0.7) == []
    for step in [(6.0, -4.0), (10.0, 2.0)]:
        assert rig.move_mm(1, *step) == plain.move_mm(1, *step)
    assert rig.up(3) == []
    assert rig.up(2) == []
    assert rig.state.value == name
    assert rig.scene == plain.scene


FRAME_GESTURES = ("Translate", "RotateZ", "Zoom")


@pytest.mark.parametrize("name", FRAME_GESTURES)
@pytest.mark.parametrize("extra", FRAME_EXTRAS)
def test_a_touch_on_the_frame_during_a_frame_gesture_is_invalid(name, extra):
    """Two touches on the frame are Invalid whenever the second comes: the gesture keeps what it
    did, then nothing moves; the extra finger lifts and the first is a fresh touch where it is."""
    plain, rig = ONE_TOUCH[name](), ONE_TOUCH[name]()
    items = rig.down(2, *extra)
    assert steps(items) == [(State(name), State.Invalid, 2)] and commands(items) == []
    assert rig.scene == plain.scene
    assert rig.move_mm(1, 6.0, -4.0) == [] and rig.move_mm(2, 10.0, 0.0) == []
    fresh = Rig()
    fresh.down(1, *rig.pos[1])
    assert steps(rig.up(2)) == [(State.Invalid, fresh.state, 1)]
    assert rig.scene == plain.scene


def _send_holding(rig: Rig, kind: str, ident: int, x: float, y: float) -> list:
    """``Rig.send`` while the input pipeline holds a new contact back (the ghost filter)."""
    rig.t += rig.dt
    rig.pos[ident] = (x, y)
    items = rig.machine.handle(TouchEvent(rig.t, ident, kind, x, y), rig.scene, holding=True)
    for item in commands(items):
        rig.scene = apply(rig.scene, item, rig.settings)
    return items


@pytest.mark.parametrize("second", [EDGES["right"], CORNERS["top-right"]])
def test_border_does_not_decide_while_a_contact_is_held_back(second):
    """The bug of two edges touched 20 ms apart: the first moves 20 mm while the second is held
    by the ghost filter; no Translate is decided, and when the second arrives on the frame the
    machine is Invalid having done nothing."""
    rig = Rig()
    rig.down(1, *EDGES["left"])
    x, y = rig.pos[1]
    for mm in (5.0, 10.0, 20.0):
        assert _send_holding(rig, MOVE, 1, x + mm / W_MM, y) == []
    assert rig.state is State.Border
    assert steps(rig.down(2, *second)) == [(State.Border, State.Invalid, 2)]
    assert rig.scene == Scene(aspect=ASPECT)


def test_border_decides_with_the_whole_travel_once_the_held_contact_was_a_ghost():
    plain, rig = Rig(), Rig()
    for r in (plain, rig):
        r.down(1, *EDGES["left"])
    x, y = rig.pos[1]
    for mm in (5.0, 10.0):
        _send_holding(rig, MOVE, 1, x + mm / W_MM, y)
        plain.move(1, x + mm / W_MM, y)
    items = rig.move(1, x + 20.0 / W_MM, y)  # the held contact lifted early: a ghost, dropped
    plain.move(1, x + 20.0 / W_MM, y)
    assert [t.target for t in items if isinstance(t, Transition)] == [State.Translate]
    assert rig.scene.camera.pan == pytest.approx(plain.scene.camera.pan, abs=1e-9)


@pytest.mark.parametrize("name", FRAME_GESTURES)
def test_a_frame_gesture_pauses_while_a_contact_is_held_back_then_catches_up(name):
    plain, rig = ONE_TOUCH[name](), ONE_TOUCH[name]()
    step = (6.0, -4.0) if name != "RotateZ" else (0.0, 30.0)
    x, y = rig.pos[1]
    nx, ny = x + step[0] / W_MM, y + step[1] / H_MM
    assert _send_holding(rig, MOVE, 1, nx, ny) == []
    plain.move(1, nx, ny)
    assert rig.scene == ONE_TOUCH[name]().scene  # nothing yet
    rig.move(1, nx + 3.0 / W_MM, ny)  # the hold is over (a ghost): the travel so far applies
    plain.move(1, nx + 3.0 / W_MM, ny)
    cam, ref = rig.scene.camera, plain.scene.camera
    assert cam.pan == pytest.approx(ref.pan, abs=1e-9)
    assert cam.zoom == pytest.approx(ref.zoom, rel=1e-12)
    assert cam.rotation == pytest.approx(ref.rotation, abs=1e-12)


ALL_SETUPS = {"Border": lambda: _border_rig(), "Trackball": lambda: _trackball_rig(),
              **ONE_TOUCH, **TWO_TOUCH, "Invalid": lambda: _invalid_rig()}


def _border_rig() -> Rig:
    rig = Rig()
    rig.down(1, *EDGES["top"])
    return rig


def _trackball_rig() -> Rig:
    rig = Rig()
    rig.down(1, *CENTER)
    return rig


def _invalid_rig() -> Rig:
    rig = Rig()
    rig.down(1, *EDGES["top"])
    rig.down(2, *EDGES["bottom"])
    return rig


@pytest.mark.parametrize("name", sorted(ALL_SETUPS))
def test_cancel_returns_to_idle_and_forgets_every_touch(name):
    rig = ALL_SETUPS[name]()
    assert rig.state.value == name
    items = rig.send(CANCEL)
    assert steps(items) == [(State(name), State.Idle, 0)]
    assert commands(items) == []
    assert rig.machine.touches == {}
    # the forgotten touches' late events change nothing; a new touch starts afresh
    assert rig.send(MOVE, 1, 0.5, 0.5) == []
    assert rig.send(UP, 1, 0.5, 0.5) == []
    assert transitions(rig.down(1, *CENTER)) == [("Idle", "Trackball")]


@pytest.mark.parametrize("name", sorted(ALL_SETUPS))
def test_lifting_every_touch_returns_to_idle(name):
    rig = ALL_SETUPS[name]()
    for ident in sorted(rig.pos):
        rig.up(ident)
    assert rig.state is State.Idle
    ov = rig.machine.overlay()
    assert (ov.state, ov.border) == ("Idle", (50.0 / W_MM, 50.0 / H_MM))
    assert (ov.edge_icon, ov.zoom_corner, ov.plane_lines, ov.plane_origin, ov.chosen_plane,
            ov.lit_face) == (None, None, (), None, None, None)


def test_cancel_in_idle_says_nothing():
    rig = Rig()
    assert rig.send(CANCEL) == []
    assert rig.state is State.Idle


def test_double_tap_toggles_selection_in_idle():
    rig = Rig()
    assert rig.send(DOUBLE_TAP, 1, 0.5, 0.5) == [ToggleSelection()]
    assert rig.scene.selection_mode is True
    assert rig.state is State.Idle
    assert rig.send(DOUBLE_TAP, 1, 0.5, 0.5) == [ToggleSelection()]
    assert rig.scene.selection_mode is False


def test_single_tap_does_nothing():
    rig = Rig()
    assert rig.send(TAP, 1, 0.5, 0.5) == []
    assert rig.state is State.Idle


@pytest.mark.parametrize("name", sorted(ALL_SETUPS))
def test_double_tap_outside_idle_is_ignored(name):
    rig = ALL_SETUPS[name]()
    before = rig.scene
    assert rig.send(DOUBLE_TAP, 9, 0.5, 0.5) == []
    assert rig.state.value == name
    assert rig.scene.selection_mode == before.selection_mode


# ============================================================================ boxes
def test_boxplace_puts_the_boxes_on_the_cutting_planes_under_the_fingers():
    q = qt.compose(qt.from_axis_angle((1.0, 0.0, 0.0), math.radians(-55.0)),
                   qt.from_axis_angle((0.0, 0.0, 1.0), math.radians(25.0)))
    for scene in (Scene(aspect=ASPECT, selection_mode=True),
                  rotated_scene(q, selection_mode=True)):
        rig = Rig(scene)
        rig.down(1, 0.45, 0.45)
        (place,) = commands(rig.down(2, 0.55, 0.6))
        fingers = [(0.45, 0.45), (0.55, 0.6)]
        for step in range(3):
            for center, finger in zip(place.centers, fingers, strict=True):
                assert center is not None
                assert rig.scene.bounds.contains(center, tol=0.0)
                on_plane = [i for i in range(3) if center[i] == rig.scene.planes[i]]
                assert on_plane, (center, rig.scene.planes)
                u, v = screen_of(rig.scene, center)
                assert (u, v) == (approx(view(*finger)[0]), approx(view(*finger)[1]))
            assert [b.center for b in rig.scene.boxes] == list(place.centers)
            fingers[step % 2] = (0.42 + 0.02 * step, 0.5 - 0.03 * step)
            (place,) = commands(rig.move(1 + step % 2, *fingers[step % 2]))


def test_boxplace_keeps_a_box_where_its_ray_misses_every_plane():
    rig = Rig(Scene(aspect=ASPECT, selection_mode=True))
    rig.down(1, *CENTER)
    old = rig.scene.boxes[1].center
    (place,) = commands(rig.down(2, 0.9, 0.85))  # outside the bounds' shadow
    assert place.centers[0] is not None
    assert place.centers[1] is None
    assert rig.scene.boxes[1].center == old


def test_boxdrag_of_a_head_on_face_moves_parallel_to_the_view():
    scene = Scene(aspect=ASPECT, selection_mode=True)
    rig = Rig(scene)
    rig.down(1, *_box_top_touch(scene))
    assert rig.machine.overlay().lit_face == (0, 2, 1)
    k = UNITS_PER_MM * rig.mpu
    start = rig.scene.boxes[0].center
    (move,) = commands(rig.move_mm(1, 20.0, -10.0))
    assert isinstance(move, MoveBox)
    assert move.index == 0
    assert move.mode == "view"
    assert move.delta == (approx(20.0 * k), approx(10.0 * k), approx(0.0))
    assert rig.scene.boxes[0].center == (approx(start[0] + 20.0 * k),
                                         approx(start[1] + 10.0 * k), start[2])
    assert rig.scene.boxes[1] == scene.boxes[1]


def test_boxdrag_of_a_nearly_head_on_face_moves_in_the_view_plane():
    q = qt.from_axis_angle((1.0, 0.0, 0.0), -math.radians(15.0))  # < box_headon_deg
    scene = rotated_scene(q, selection_mode=True)
    rig = Rig(scene)
    rig.down(1, *_box_top_touch(scene))
    assert rig.machine.overlay().lit_face == (0, 2, 1)
    (move,) = commands(rig.move_mm(1, 5.0, 12.0))
    assert move.mode == "view"
    view_dir = qt.rotate(qt.conjugate(q), (0.0, 0.0, 1.0))
    assert sum(a * b for a, b in zip(move.delta, view_dir, strict=True)) == approx(0.0)
    k = UNITS_PER_MM * rig.mpu
    assert math.hypot(*move.delta) == approx(k * math.hypot(5.0, 12.0))


def test_boxdrag_of_an_oblique_face_moves_along_its_normal():
    q = qt.from_axis_angle((1.0, 0.0, 0.0), -math.radians(60.0))
    scene = rotated_scene(q, selection_mode=True)
    rig = Rig(scene)
    rig.down(1, *_box_top_touch(scene))
    assert rig.machine.overlay().lit_face == (0, 2, 1)
    nu, nv = scene.projection(SETTINGS).axis_on_screen((0.0, 0.0, 1.0))
    length = math.hypot(nu, nv)
    k = UNITS_PER_MM * rig.mpu
    # 24 mm of finger along the normal's screen direction
    (move,) = commands(rig.move_mm(1, 24.0 * nu / length, -24.0 * nv / length))
    assert move.mode == "normal"
    assert move.delta == (0.0, 0.0, approx(24.0 * k / length))
    # the opposite way moves the box back
    (move,) = commands(rig.move_mm(1, -24.0 * nu / length, 24.0 * nv / length))
    assert move.delta[2] == approx(-24.0 * k / length)
    assert rig.scene.boxes[0].center == (scene.boxes[0].center[0], scene.boxes[0].center[1],
                                         approx(scene.boxes[0].center[2]))


def test_boxdrag_keeps_the_box_inside_the_bounds():
    scene = Scene(aspect=ASPECT, selection_mode=True)
    rig = Rig(scene)
    rig.down(1, *_box_top_touch(scene))
    rig.move(1, 0.0, 0.0)
    lo_x, lo_y = rig.scene.bounds.ranges[0][0], rig.scene.bounds.ranges[1][1]
    assert rig.scene.boxes[0].center[:2] == (lo_x, lo_y)


# ============================================================================ RST
def _check_fixed(before: Scene, after: Scene, old_uv, new_uv) -> None:
    p = world_at(before, *old_uv)
    u, v = screen_of(after, p)
    assert (u, v) == (approx(new_uv[0], abs=1e-9), approx(new_uv[1], abs=1e-9))


def _centroid(rig: Rig) -> tuple[float, float]:
    (ax, ay), (bx, by) = rig.pos[1], rig.pos[2]
    return view(0.5 * (ax + bx), 0.5 * (ay + by))


def test_rst_pinch_zooms_by_the_distance_ratio_about_the_centroid():
    rig = Rig()
    c = (0.3, 0.65)  # off-centre
    rig.down(1, c[0] - dx(50.0), c[1])
    rig.down(2, c[0] + dx(50.0), c[1])
    uv = view(*c)
    for a, b, ratio in [(100.0, 100.0, 2.0), (150.0, 150.0, 1.5), (60.0, 60.0, 0.4)]:
        before, z0 = rig.scene, rig.scene.camera.zoom
        rig.move(1, c[0] - dx(a), c[1])
        rig.move(2, c[0] + dx(b), c[1])
        assert rig.scene.camera.zoom == approx(z0 * ratio, rel=1e-12)
        _check_fixed(before, rig.scene, uv, uv)
    assert rig.scene.camera.zoom == approx(1.2, rel=1e-12)
    assert rig.scene.camera.rotation == qt.IDENTITY


def test_rst_one_finger_pinch_keeps_the_point_under_the_centroid():
    rig = Rig()
    rig.down(1, 0.3, 0.4)
    rig.down(2, 0.4, 0.4)
    for step in [(40.0, 0.0), (-100.0, 0.0), (30.0, 0.0)]:
        before, old = rig.scene, _centroid(rig)
        old_len = abs(rig.pos[2][0] - rig.pos[1][0])
        z0 = rig.scene.camera.zoom
        rig.move_mm(2, *step)
        new_len = abs(rig.pos[2][0] - rig.pos[1][0])
        assert rig.scene.camera.zoom == approx(z0 * new_len / old_len, rel=1e-12)
        _check_fixed(before, rig.scene, old, _centroid(rig))


def test_rst_drag_with_both_fingers_pans_with_them():
    rig = Rig()
    rig.down(1, 0.4, 0.5)
    rig.down(2, 0.5, 0.5)
    k = UNITS_PER_MM * rig.mpu
    pan = commands(rig.move_mm(1, 30.0, -20.0))[0]
    # one finger moving alone also changes scale and angle; the centroid pan comes first
    assert isinstance(pan, Pan)
    assert (pan.dx, pan.dy) == (approx(15.0 * k), approx(10.0 * k))


def test_rst_twist_rotates_by_the_angle_of_the_finger_pair():
    rig = Rig()
    rig.down(1, 0.5 - dx(100.0), 0.5)
    rig.down(2, 0.5 + dx(100.0), 0.5)
    a = math.radians(25.0)
    rig.move(2, 0.5 - dx(100.0) + dx(200.0 * math.cos(a)), 0.5 - dy(200.0 * math.sin(a)))
    rotz = [c for c in commands(rig.move(1, *rig.pos[1])) if isinstance(c, RotateZ)]
    assert rotz == []  # a zero-length move: nothing
    w, x, y, z = rig.scene.camera.rotation
    assert (x, y) == (0.0, 0.0)
    assert 2.0 * math.atan2(z, w) == approx(a, rel=1e-12)
    assert rig.scene.camera.zoom == approx(1.0, rel=1e-12)


def test_rst_twist_keeps_the_point_under_the_fingers():
    """Rotate-scale-translate: the content under the fingers stays under them.  Finger 1
    holds still off-centre while finger 2 turns 20 deg around it: the world point under
    finger 1 must stay under finger 1 (and the old centroid's point go to the new one)."""
    rig = Rig()
    pivot = (0.25, 0.3)
    rig.down(1, *pivot)
    rig.down(2, pivot[0] + dx(100.0), pivot[1])
    before = rig.scene
    a = math.radians(20.0)
    old_c = _centroid(rig)
    rig.move(2, pivot[0] + dx(100.0 * math.cos(a)), pivot[1] - dy(100.0 * math.sin(a)))
    _check_fixed(before, rig.scene, view(*pivot), view(*pivot))
    _check_fixed(before, rig.scene, old_c, _centroid(rig))


def test_rst_zoom_is_clamped_and_the_centroid_point_still_fixed():
    scene = Scene(aspect=ASPECT)
    rig = Rig(replace(scene, camera=replace(scene.camera, zoom=SETTINGS.zoom_max / 1.5)))
    rig.down(1, 0.6, 0.3)
    rig.down(2, 0.6 + dx(20.0), 0.3)
    before, uv = rig.scene, _centroid(rig)
    rig.move(1, 0.6 - dx(40.0), 0.3)
    rig.move(2, 0.6 + dx(60.0), 0.3)  # x5 would exceed zoom_max
    assert rig.scene.camera.zoom == SETTINGS.zoom_max
    _check_fixed(before, rig.scene, uv, _centroid(rig))


# ============================================================================ overlay
BORDER_FRACTIONS = (50.0 / W_MM, 50.0 / H_MM)


@pytest.mark.parametrize("edge", sorted(EDGES))
def test_overlay_edge_icon_follows_the_border_decision(edge):
    for travel, kind in [(None, "undecided"), ("across", "translate"), ("along", "rotate")]:
        rig = Rig()
        rig.down(1, *EDGES[edge])
        if travel is not None:
            horizontal = edge in ("top", "bottom")
            step = (0.0, 20.0) if horizontal == (travel == "across") else (20.0, 0.0)
            sign = -1.0 if edge in ("right", "bottom") else 1.0
            rig.move_mm(1, sign * step[0], sign * step[1])
        ov = rig.machine.overlay()
        assert ov.state == rig.state.value
        assert ov.border == BORDER_FRACTIONS
        assert ov.edge_icon == (edge, kind, *rig.pos[1])
        assert ov.plane_lines == ()
        assert ov.lit_face is None


def test_overlay_in_plane_states():
    rig = _plane_rig(edge="bottom", second=(0.3, 0.4))
    ov = rig.machine.overlay()
    assert ov.state == "PlaneChoose"
    assert ov.edge_icon == ("bottom", "undecided", *EDGES["bottom"])
    assert [(p.axis, p.enabled) for p in ov.plane_lines] == [("x", True), ("y", True),
                                                             ("z", False)]
    assert ov.plane_origin == (0.3, 0.4)
    rig.move_mm(2, 0.0, -30.0)
    ov = rig.machine.overlay()
    assert ov.state == "PlaneDrag"
    assert ov.chosen_plane == "y"
    assert [p.axis for p in ov.plane_lines] == ["y"]
    assert ov.plane_origin == (0.3, 0.4)  # the lines stay where the finger went down


def test_overlay_lines_match_plane_lines_for_a_rotated_view():
    scene = rotated_scene(_nearly_parallel_lines(60.0))
    rig = _plane_rig(scene)
    assert rig.machine.overlay().plane_lines == plane_lines(scene.projection(SETTINGS), SETTINGS)


def test_overlay_in_zoom_boxdrag_trackball_rst():
    ov = _zoom_rig().machine.overlay()
    assert (ov.state, ov.border, ov.zoom_corner) == ("Zoom", BORDER_FRACTIONS, "top-left")
    assert (ov.edge_icon, ov.plane_lines, ov.lit_face) == (None, (), None)
    rig = _boxdrag_rig()
    ov = rig.machine.overlay()
    assert (ov.state, ov.lit_face, ov.edge_icon) == ("BoxDrag", (0, 2, 1), None)
    for make in (_trackball_rig, _rst_rig, _invalid_rig):
        ov = make().machine.overlay()
        assert ov.border == BORDER_FRACTIONS
        assert (ov.edge_icon, ov.zoom_corner, ov.plane_lines, ov.lit_face) == (None, None, (), None)


def test_overlay_border_fractions_on_a_surface_of_unknown_size():
    surface = Surface(1920, 1080)  # shorter side assumed 650 mm
    rig = Rig(Scene(aspect=surface.aspect), surface=surface)
    w, h = surface.size_mm()
    assert rig.machine.overlay().border == (approx(50.0 / w), approx(50.0 / h))
    assert h == 650.0
