"""Classifying touches, the step before the gesture handlers: what a touch lands on (its frame
zone, the box face or sphere under it) and which gesture event each touch event becomes.

The frame zones' own edges (a touch exactly on a border line) are in ``test_extremes.py``.
"""

from __future__ import annotations

from dataclasses import replace

import pytest
from rig import ASPECT, H_MM, SETTINGS, SURFACE, W_MM, Rig

from touchframe.camera import touch_to_view
from touchframe.gestures.classify import Down, Lift, Touch, classify
from touchframe.gestures.frame_zones import CORNER, EDGE, INSIDE
from touchframe.gestures.handlers import HANDLERS
from touchframe.gestures.states import State
from touchframe.scene import Scene

TH = SETTINGS.resolve(SURFACE)
IN_X, IN_Y = 20.0 / W_MM, 20.0 / H_MM  # 20 mm into the frame band


def at(x: float, y: float, ident: int = 1) -> Touch:
    return Touch(ident, x, y, ASPECT)


def on_screen(scene: Scene, p) -> tuple[float, float]:
    """Normalized surface position (y down) of world point p."""
    u, v, _ = scene.projection(SETTINGS).world_to_view(p)
    return (u / ASPECT + 1.0) / 2.0, (1.0 - v) / 2.0


@pytest.mark.parametrize(("x", "y", "zone"), [
    (IN_X, IN_Y, (CORNER, "top-left")), (1.0 - IN_X, 1.0 - IN_Y, (CORNER, "bottom-right")),
    (IN_X, 0.5, (EDGE, "left")), (0.5, 1.0 - IN_Y, (EDGE, "bottom")),
    (0.5, 0.5, (INSIDE, None)),
])
def test_a_down_says_its_frame_zone_and_nothing_under_it_outside_selection(x, y, zone):
    down = classify(at(x, y), Scene(aspect=ASPECT), TH)
    assert isinstance(down, Down)
    assert tuple(down.zone) == zone
    assert (down.face, down.sphere, down.grab) == (None, None, None)


def _box_top(scene: Scene, box: int) -> tuple[float, float]:
    b = scene.boxes[box]
    return on_screen(scene, (b.center[0], b.center[1], b.center[2] + b.size[2] / 2))


def test_a_box_face_is_found_in_box_selection_mode_inside_the_frame():
    scene = Scene(aspect=ASPECT, selection_mode=True)
    down = classify(at(*_box_top(scene, 1)), scene, TH)
    assert tuple(down.zone) == (INSIDE, None)
    assert (down.face.box, down.face.axis, down.face.sign) == (1, 2, 1)
    assert down.sphere is None
    assert classify(at(*_box_top(scene, 1)), replace(scene, selection_mode=False), TH).face is None


def test_a_sphere_is_found_anywhere_when_the_regions_are_spheres():
    """Selection mode or not, frame or not: a sphere drag under way asks whether a second
    finger is on its sphere wherever it lands."""
    scene = Scene(aspect=ASPECT, selection="spheres")
    center = scene.spheres[0].center
    down = classify(at(*on_screen(scene, center)), scene, TH)
    assert down.sphere.sphere == 0
    assert down.grab == pytest.approx((0.0, 0.0, 0.0), abs=1e-9)  # grabbed at its centre
    assert down.face is None
    assert classify(at(0.5, IN_Y), scene, TH).sphere is None  # on the frame, off the spheres


def test_the_grab_is_the_centre_minus_the_finger_in_the_view_plane():
    scene = Scene(aspect=ASPECT, selection="spheres", selection_mode=True)
    center, radius = scene.spheres[1].center, scene.spheres[1].radius
    x, y = on_screen(scene, (center[0] + 0.5 * radius, center[1], center[2]))  # right of the centre
    down = classify(at(x, y), scene, TH)
    assert down.sphere.sphere == 1
    assert down.grab == pytest.approx((-0.5 * radius, 0.0, 0.0), abs=1e-6)


def test_touch_events_become_gesture_events(monkeypatch):
    """Downs carry what they landed on, a move is the moved touch (with where it was), a lift
    the touch left when one is left; the last finger up reaches no handler."""
    seen = []

    def spy(ctx, rec, event):
        if isinstance(event, Down):
            seen.append(("down", event.touch.id, tuple(event.zone)))
        elif isinstance(event, Lift):
            rest = event.rest
            seen.append(("lift", event.touch.id, rest and (rest.touch.id, tuple(rest.zone))))
        else:
            seen.append(("move", event.id, (event.x, event.y), (event.pu, event.pv)))
        return rec, [], None

    monkeypatch.setitem(HANDLERS, State.Idle, spy)  # the machine never leaves Idle
    rig = Rig()
    rig.down(1, 0.3, 0.5)
    rig.down(2, IN_X, 0.5)
    rig.move(1, 0.35, 0.5)
    rig.move(1, 0.35, 0.5)  # zero-length: no event
    rig.move(2, 0.5, 0.5)  # the touch left inside: the lift says so
    rig.up(2)
    rig.down(2, 0.6, 0.5)
    rig.down(3, 0.6, IN_Y)
    rig.up(3)  # two are left: no touch to carry on with
    rig.up(2)
    rig.up(1)
    assert seen == [
        ("down", 1, (INSIDE, None)),
        ("down", 2, (EDGE, "left")),
        ("move", 1, (0.35, 0.5), touch_to_view(0.3, 0.5, ASPECT)),
        ("move", 2, (0.5, 0.5), touch_to_view(IN_X, 0.5, ASPECT)),
        ("lift", 2, (1, (INSIDE, None))),
        ("down", 2, (INSIDE, None)),
        ("down", 3, (EDGE, "top")),
        ("lift", 3, None),
        ("lift", 2, (1, (INSIDE, None))),
    ]
    assert rig.machine.touches == {}


def test_the_machine_classifies_with_its_contexts_one_projection_per_scene(monkeypatch):
    """A finger landing on a sphere, a second landing beside it and lifting: each classify hit-tests
    with the gesture context's cached projection (``Context.proj``), so one scene (a down and a
    lift change nothing) builds one projection in all, not one more per classify."""
    scene = Scene(aspect=ASPECT, selection="spheres", selection_mode=True)
    built = []
    real = Scene.projection

    def counted(self, settings):
        built.append(self)
        return real(self, settings)

    rig = Rig(scene)
    x, y = on_screen(scene, scene.spheres[0].center)
    monkeypatch.setattr(Scene, "projection", counted)
    rig.down(1, x, y)
    rig.down(2, 0.5, 0.5)
    rig.send("up", 2, 0.5, 0.5)
    assert rig.scene is scene and built == [scene]
    assert rig.machine.state == State.SphereDrag
    assert classify(at(x, y), scene, TH, projection=lambda: real(scene, SETTINGS)).sphere.sphere == 0
    assert built == [scene]  # a given projection is the one used
