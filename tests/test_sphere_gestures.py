"""Sphere regions of interest: placed by two fingers, dragged parallel to the view, resized.

The drag is exact: the finger's ray meets the plane parallel to the view through the sphere's
centre, and the centre keeps its offset from that point, so a sphere grabbed at its centre
projects under the finger after every move (checked to 1e-6 view units).
"""

from __future__ import annotations

import math

import pytest

from tests.rig import ASPECT, SETTINGS, Rig, commands, transitions
from touchframe import quaternion as qt
from touchframe.camera import Camera
from touchframe.gestures import State
from touchframe.scene import Scene, Sphere, apply
from touchframe.scene_commands import MoveSphere, PlaceSpheres, ResizeSphere

CENTER = (0.5, 0.5)
TURNED = Camera(qt.normalize(qt.compose(qt.from_axis_angle((1.0, 0.0, 0.0), 0.7),
                                        qt.from_axis_angle((0.0, 0.0, 1.0), 0.4))), (12.0, -7.0), 1.7)


def sphere_scene(camera: Camera | None = None, **kw) -> Scene:
    return Scene(aspect=ASPECT, selection_mode=True, selection="spheres",
                 camera=camera or Camera(), **kw)


def touch_of(scene: Scene, p) -> tuple[float, float]:
    """Normalized surface position (y down) of world point p."""
    u, v, _ = scene.projection(SETTINGS).world_to_view(p)
    return (u / ASPECT + 1.0) / 2.0, (1.0 - v) / 2.0


def view_of(scene: Scene, p) -> tuple[float, float]:
    u, v, _ = scene.projection(SETTINGS).world_to_view(p)
    return u, v


def finger_view(x: float, y: float) -> tuple[float, float]:
    return (2.0 * x - 1.0) * ASPECT, 1.0 - 2.0 * y


def test_touch_on_a_sphere_in_sphere_selection_enters_spheredrag_and_lights_it():
    scene = sphere_scene()
    rig = Rig(scene)
    items = rig.down(1, *touch_of(scene, scene.spheres[1].center))
    assert transitions(items) == [("Idle", "SphereDrag")]
    assert rig.machine.overlay().lit_sphere == 1
    assert rig.machine.overlay().lit_face is None


def test_sphere_positions_are_trackball_outside_selection_mode_and_with_boxes():
    for scene in (Scene(aspect=ASPECT, selection="spheres"),
                  Scene(aspect=ASPECT, selection_mode=True,
                        spheres=(Sphere((-60.0, 40.0, 0.0), 10.0), Sphere((60.0, 40.0, 0.0), 10.0)))):
        rig = Rig(scene)
        assert transitions(rig.down(1, *touch_of(scene, scene.spheres[0].center))) == [
            ("Idle", "Trackball")]


@pytest.mark.parametrize("camera", [Camera(), TURNED], ids=["top", "turned"])
def test_drag_keeps_the_centre_under_the_finger(camera):
    scene = sphere_scene(camera)
    rig = Rig(scene)
    start = scene.spheres[0].center
    depth0 = scene.projection(SETTINGS).world_to_view(start)[2]
    x, y = touch_of(scene, start)
    rig.down(1, x, y)
    assert rig.state is State.SphereDrag
    for k, (dx, dy) in enumerate([(0.01, 0.0), (0.02, -0.015), (-0.03, 0.04), (0.005, 0.011)]):
        x, y = x + dx, y + dy
        items = rig.move(1, x, y)
        assert [type(c) for c in commands(items)] == [MoveSphere], k
        c = rig.scene.spheres[0].center
        u, v = view_of(rig.scene, c)
        fu, fv = finger_view(x, y)
        assert abs(u - fu) <= 1e-6 and abs(v - fv) <= 1e-6, (k, u - fu, v - fv)
        # parallel to the view: the depth does not change
        assert rig.scene.projection(SETTINGS).world_to_view(c)[2] == pytest.approx(depth0, abs=1e-9)
    assert rig.scene.spheres[1] == scene.spheres[1]
    assert rig.scene.spheres[0].radius == scene.spheres[0].radius
    assert rig.scene.boxes == scene.boxes


def test_drag_grabbed_off_centre_keeps_the_offset_and_does_not_jump():
    scene = sphere_scene(TURNED)
    rig = Rig(scene)
    s = scene.spheres[0]
    grab = (s.center[0] + 4.0, s.center[1] - 3.0, s.center[2] + 2.0)  # inside the sphere
    x, y = touch_of(scene, grab)
    centre_view = view_of(scene, s.center)
    offset = (centre_view[0] - finger_view(x, y)[0], centre_view[1] - finger_view(x, y)[1])
    assert commands(rig.down(1, x, y)) == []
    x, y = x + 0.04, y - 0.03
    rig.move(1, x, y)
    u, v = view_of(rig.scene, rig.scene.spheres[0].center)
    fu, fv = finger_view(x, y)
    assert (u - fu, v - fv) == pytest.approx(offset, abs=1e-6)


def test_drag_stays_inside_the_bounds():
    scene = sphere_scene()
    rig = Rig(scene)
    rig.down(1, *touch_of(scene, scene.spheres[0].center))
    rig.move(1, 0.001, 0.5)  # far left: beyond the bounds
    assert scene.bounds.contains(rig.scene.spheres[0].center)


def test_two_fingers_on_one_sphere_resize_by_the_distance_ratio():
    scene = sphere_scene()
    rig = Rig(scene)
    c = scene.spheres[0].center
    r0 = scene.spheres[0].radius
    rig.down(1, *touch_of(scene, (c[0] - 5.0, c[1], c[2])))
    items = rig.down(2, *touch_of(scene, (c[0] + 5.0, c[1], c[2])))
    assert transitions(items) == [("SphereDrag", "SphereResize")]
    assert rig.machine.overlay().lit_sphere == 0
    a, b = rig.pos[1], rig.pos[2]
    d0 = math.hypot(*(p - q for p, q in zip(finger_view(*b), finger_view(*a), strict=True)))
    rig.move(2, b[0] + 0.01, b[1])
    rig.move(1, a[0] - 0.01, a[1])
    d = math.hypot(*(p - q for p, q in zip(finger_view(*rig.pos[2]), finger_view(*rig.pos[1]),
                                           strict=True)))
    assert rig.scene.spheres[0].radius == pytest.approx(r0 * d / d0, rel=1e-12)
    assert rig.scene.spheres[0].center == c  # resizing does not move it
    # back together: the radius comes back exactly as the ratio says (no drift)
    rig.move(1, *a)
    rig.move(2, *b)
    assert rig.scene.spheres[0].radius == pytest.approx(r0, rel=1e-12)
    # lifting one finger: the other drags on, where it is (no jump)
    items = rig.up(2)
    assert transitions(items) == [("SphereResize", "SphereDrag")]
    assert commands(items) == []


def test_resize_is_clamped_to_the_settings_radii():
    scene = sphere_scene()
    rig = Rig(scene)
    c = scene.spheres[0].center
    rig.down(1, *touch_of(scene, (c[0] - 9.5, c[1], c[2])))
    rig.down(2, *touch_of(scene, (c[0] + 9.5, c[1], c[2])))
    rig.move(1, 0.06, 0.5)
    rig.move(2, 0.94, 0.5)
    assert rig.scene.spheres[0].radius == SETTINGS.sphere_radius_max_mm
    x, y = touch_of(scene, c)
    rig.move(1, x - 0.0017, y)  # 0.012 view units apart: a tenth of the start, still > 2 jitters
    rig.move(2, x + 0.0017, y)
    assert rig.scene.spheres[0].radius == SETTINGS.sphere_radius_min_mm


def test_a_second_touch_off_the_dragged_sphere_is_ignored():
    scene = sphere_scene()
    rig = Rig(scene)
    rig.down(1, *touch_of(scene, scene.spheres[0].center))
    assert transitions(rig.down(2, *touch_of(scene, scene.spheres[1].center))) == []
    assert transitions(rig.down(3, 0.5, 0.9)) == []
    assert rig.state is State.SphereDrag
    items = rig.move(1, rig.pos[1][0] + 0.01, rig.pos[1][1])
    assert [type(c) for c in commands(items)] == [MoveSphere]


def test_two_fingers_inside_place_both_spheres_on_the_cutting_planes():
    scene = sphere_scene()
    rig = Rig(scene)
    rig.down(1, 0.42, 0.6)
    items = rig.down(2, 0.58, 0.4)
    assert transitions(items) == [("Trackball", "SpherePlace")]
    (place,) = commands(items)
    assert isinstance(place, PlaceSpheres)
    for i, (x, y) in enumerate(((0.42, 0.6), (0.58, 0.4))):
        s = rig.scene.spheres[i]
        assert s.radius == scene.spheres[i].radius
        assert s.center[2] == pytest.approx(scene.planes[2])  # seen from above: the z plane
        assert touch_of(rig.scene, s.center) == pytest.approx((x, y), abs=1e-9)
    assert rig.scene.boxes == scene.boxes


def test_scene_commands_clamp_and_ignore_bad_amounts():
    scene = sphere_scene()
    same = apply(apply(scene, ResizeSphere(0, math.nan), SETTINGS), MoveSphere(0, (math.inf, 0.0, 0.0)),
                 SETTINGS)
    assert same.spheres == scene.spheres
    big = apply(scene, ResizeSphere(1, 1e9), SETTINGS)
    assert big.spheres[1].radius == SETTINGS.sphere_radius_max_mm
    assert apply(scene, ResizeSphere(1, -2.0), SETTINGS).spheres == scene.spheres
    with pytest.raises(ValueError, match="selection must be one of boxes, spheres"):
        Scene(selection="cubes")


def test_final_json_has_spheres_beside_boxes():
    final = sphere_scene().to_json("Idle")
    assert final["selection"] == "spheres"
    assert [set(s) for s in final["spheres"]] == [{"center", "radius"}] * 2
    assert len(final["boxes"]) == 2


def _cli(*args: str):
    import subprocess
    import sys

    return subprocess.run([sys.executable, "-m", "touchframe.commands.main", *args], capture_output=True,
                          text=True, timeout=60)


def test_replay_selection_option_and_header(tmp_path):
    import json
    from pathlib import Path

    log = Path(__file__).resolve().parents[1] / "recordings" / "box_place.jsonl"
    result = _cli("replay", "--selection", "spheres", "--trace", "--final", str(log))
    assert result.returncode == 0, result.stderr
    lines = [json.loads(line) for line in result.stdout.splitlines()]
    final = lines[-1]
    assert final["selection"] == "spheres"
    assert any(i.get("to") == "SpherePlace" for i in lines)
    assert any(i.get("command") == "place_spheres" for i in lines)
    assert not any(i.get("command") == "place_boxes" for i in lines)
    assert final["boxes"] == Scene().to_json("Idle")["boxes"]  # the boxes stay where they were
    # a header naming another shape: one line, no traceback
    text = log.read_text().splitlines()
    header = json.loads(text[0])
    header["selection"] = "cubes"
    bad = tmp_path / "bad.jsonl"
    bad.write_text("\n".join([json.dumps(header), *text[1:]]) + "\n")
    result = _cli("replay", str(bad))
    assert result.returncode != 0
    assert result.stderr.strip().count("\n") == 0
    assert "selection must be one of boxes, spheres" in result.stderr
