"""scene.apply_all: one event's commands as one run gives what apply once per command gives,
and the records it builds without their __init__ are ordinary frozen dataclasses."""

from __future__ import annotations

import dataclasses

import pytest

from touchframe import scene_commands as cmd
from touchframe.camera import Camera
from touchframe.scene import Bounds, Scene, apply, apply_all, clamp
from touchframe.settings import Settings

S = Settings()
RUN = [cmd.Pan(3.0, -2.0), cmd.RotateZ(0.3), cmd.Pan(1e9, 0.5), cmd.Zoom(80.0), cmd.Pan(0.25, 0.125),
       cmd.Rotate((0.9, 0.1, -0.2, 0.3)), cmd.Pan(float("nan"), 1.0), cmd.Zoom(0.0),
       cmd.MovePlane("y", 500.0),
       cmd.MoveBox(1, (2.0, -1.0, 0.5), "normal"), cmd.PlaceBoxes(((1.0, 2.0, 3.0), None)),
       cmd.ToggleSelection(), cmd.MovePlane("x", float("inf"))]


def test_a_run_is_the_commands_one_by_one_bit_for_bit():
    one_by_one = Scene(bounds=Bounds(((-10.0, 10.0), (-20.0, 20.0), (-5.0, 5.0))))
    start = one_by_one
    for command in RUN:
        one_by_one = apply(one_by_one, command, S)
    run = apply_all(start, RUN, S)
    assert run == one_by_one
    assert run.camera.zoom == S.zoom_max  # clamped on the way, as one by one
    assert run.camera.pan[0] == 1e3 * start.bounds.radius


def test_built_records_are_ordinary_frozen_dataclasses():
    scene = apply_all(Scene(), [cmd.Pan(1.0, 2.0), cmd.Zoom(2.0)], S)
    assert type(scene) is Scene and type(scene.camera) is Camera
    assert set(vars(scene)) == {f.name for f in dataclasses.fields(Scene)}
    assert set(vars(scene.camera)) == {f.name for f in dataclasses.fields(Camera)}
    made = Scene(scene.bounds, Camera(scene.camera.rotation, scene.camera.pan, 2.0), scene.planes,
                 scene.boxes, False, scene.aspect)
    assert scene == made and hash(scene) == hash(made)
    with pytest.raises(dataclasses.FrozenInstanceError):
        scene.camera.zoom = 3.0  # type: ignore[misc]
    with pytest.raises(dataclasses.FrozenInstanceError):
        scene.selection_mode = True  # type: ignore[misc]
    assert dataclasses.replace(scene, selection_mode=True).camera is scene.camera


def test_a_camera_run_and_an_edit_run_build_their_scene_the_one_same_way():
    names = [f.name for f in dataclasses.fields(Scene)]
    start = Scene(selection="spheres", aspect=1.5)
    camera_only = apply_all(start, [cmd.Zoom(2.0)], S)
    edited = apply_all(start, [cmd.Zoom(2.0), cmd.ToggleSelection()], S)
    assert list(vars(camera_only)) == list(vars(edited)) == names
    assert camera_only == dataclasses.replace(start, camera=camera_only.camera)
    assert edited == dataclasses.replace(start, camera=camera_only.camera, selection_mode=True)


def test_ignored_commands_give_the_same_scene():
    scene = Scene()
    ignored = [cmd.Pan(float("nan"), 0.0), cmd.Zoom(-1.0), cmd.RotateZ(float("inf"))]
    assert apply_all(scene, ignored, S) is scene
    with pytest.raises(TypeError):
        apply_all(scene, ["pan"], S)  # type: ignore[list-item]
    with pytest.raises(TypeError):
        apply_all(scene, [cmd.Pan(1.0, 0.0), "pan"], S, skip=int)  # type: ignore[list-item]
    assert apply_all(scene, [3, cmd.Pan(1.0, 0.0), 4], S, skip=int) == apply(scene, cmd.Pan(1.0, 0.0), S)  # type: ignore[list-item]


@pytest.mark.parametrize("value", [-2.0, -1.0, -0.0, 0.0, 0.5, 1.0, 3.0, float("inf"), float("-inf"),
                                   float("nan")])
def test_clamp_is_min_of_max(value):
    expected = min(max(value, -1.0), 1.0)
    got = clamp(value, -1.0, 1.0)
    assert repr(got) == repr(expected)
