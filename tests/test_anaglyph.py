"""Anaglyph stereo: the off-axis eye views (numbers), then red/cyan images on llvmpipe."""

from __future__ import annotations

import numpy as np
import pytest
from render_rig import RED, gl_context, projection, scene, sphere_mesh

from renderers.anaglyph import Stereo
from renderers.base import FrameState
from renderers.frame import OffscreenFrame
from renderers.gl import memory_report
from renderers.overlay.shapes import frame_rect
from renderers.png import read_png
from renderers.shaded import ShadedRenderer
from renderers.view import View
from touchframe import quaternion as qt
from touchframe.camera import Camera
from touchframe.gestures.overlay import Overlay

TURNED = Camera(qt.normalize((0.9, 0.3, 0.25, 0.1)), (6.0, -4.0), 1.3)


def depth_of(view: View, points: np.ndarray) -> np.ndarray:
    return -(np.hstack([points, np.ones((len(points), 1))]) @ view.view_matrix.T)[:, 2]


@pytest.mark.parametrize("camera", [Camera(), TURNED])
def test_eye_views_have_zero_parallax_at_the_eye_distance(camera):
    proj = projection(camera, 1.5)
    left_mm, right_mm = Stereo().eye_offsets(proj)
    assert right_mm == pytest.approx(-left_mm) == pytest.approx(proj.distance / 60)
    mono = View.from_projection(proj, 150, 100)
    eyes = [View.from_projection(proj, 150, 100, eye_offset_mm=e) for e in (left_mm, right_mm)]
    rng = np.random.default_rng(3)
    points = rng.uniform(-50, 50, size=(40, 3))
    depth = depth_of(mono, points)
    for eye in eyes:
        shift = eye.world_to_pixel(points) - mono.world_to_pixel(points)
        assert np.abs(shift[:, 1]).max() < 1e-9  # no vertical parallax (no toe-in)
        assert shift[:, 0] == pytest.approx(eye.stereo_parallax_px(depth), abs=1e-9)
        # the scene centre (pan included) lies at depth D: zero parallax there
        centre = np.linalg.solve(mono.view_matrix, [0.0, 0.0, -proj.distance, 1.0])[:3]
        assert np.abs(eye.world_to_pixel(centre[None]) - mono.world_to_pixel(centre[None])).max() < 1e-9
    behind = depth > proj.distance
    right_minus_left = eyes[1].world_to_pixel(points)[:, 0] - eyes[0].world_to_pixel(points)[:, 0]
    assert np.all(right_minus_left[behind] > 0) and np.all(right_minus_left[~behind] < 0)


def test_crop_keeps_the_eye():
    proj = projection(TURNED, 2.0)
    eye = View.from_projection(proj, 200, 100, eye_offset_mm=4.0)
    tile = eye.crop(50, 20, 64, 48)
    points = np.random.default_rng(4).uniform(-40, 40, size=(10, 3))
    assert tile.eye_offset_mm == 4.0
    shifted = tile.world_to_pixel(points) + np.array([50.0, 20.0])
    assert np.abs(shifted - eye.world_to_pixel(points)).max() < 1e-9
    depth = depth_of(eye, points)
    assert tile.stereo_parallax_px(depth) == pytest.approx(eye.stereo_parallax_px(depth))


def test_separation_must_be_a_fraction():
    with pytest.raises(ValueError, match="eye separation"):
        Stereo(0.0)


# -- images -------------------------------------------------------------------------------------

gl = pytest.fixture(scope="module", name="gl")(gl_context)
SIZE = (120, 96)
WIDE = Stereo(0.25)
"""Wider than the default, so the parallax measured is several pixels."""


def centroid_x(mask: np.ndarray) -> float:
    return float(np.nonzero(mask)[1].mean())


def render(gl, surfaces, anaglyph, ssaa=1, max_tile=None, state=None):
    gl.targets.release()  # targets outlive a frame of the same size: start from none
    renderer = ShadedRenderer()
    renderer.prepare(gl, scene(surfaces))
    frame = OffscreenFrame(gl)
    image = frame.render(renderer, projection(None, SIZE[0] / SIZE[1]), SIZE, ssaa, max_tile=max_tile,
                         anaglyph=anaglyph, state=state)
    names = [e.name for e in memory_report(gl, renderer)]
    frame.release()
    renderer.release()
    return image, names


@pytest.mark.gl
@pytest.mark.parametrize(("z", "ssaa"), [(-45.0, 1), (40.0, 2), (0.0, 1)])
def test_red_and_cyan_differ_by_the_predicted_parallax(gl, z, ssaa):
    """A small sphere behind (z < 0: the camera looks down -z), in front of or at the centre."""
    ball = sphere_mesh(radius=8.0, center=(0.0, 0.0, z))
    image, names = render(gl, [ball], WIDE, ssaa)
    mono, mono_names = render(gl, [ball], False, ssaa)
    assert "target:anaglyph" in names and "target:anaglyph" not in mono_names
    red, cyan = image[..., 0] < 250, image[..., 1] < 250
    assert np.array_equal(image[..., 1], image[..., 2])  # green = blue = the right eye's luminance
    proj = projection(None, SIZE[0] / SIZE[1])
    left = View.from_projection(proj, *SIZE, eye_offset_mm=WIDE.eye_offsets(proj)[0])
    depth = proj.distance - z
    predicted = -2.0 * float(left.stereo_parallax_px(depth))  # right eye minus left eye
    measured = centroid_x(cyan) - centroid_x(red)
    assert measured == pytest.approx(predicted, abs=1.0)
    if z == 0.0:
        assert abs(measured) < 0.5  # on the convergence plane the two images coincide
    else:
        assert abs(predicted) > 3.0 and np.sign(measured) == np.sign(-z)
    # each channel is the mono picture shifted by half the parallax
    assert centroid_x(red) == pytest.approx(centroid_x(mono.min(axis=2) < 250) - predicted / 2, abs=1.0)


@pytest.mark.gl
def test_anaglyph_tiles_match_the_whole_image_and_overlays_lie_on_the_screen(gl):
    ball = sphere_mesh(radius=20.0, center=(0.0, 0.0, -20.0))
    whole, _ = render(gl, [ball], WIDE)
    tiled, _ = render(gl, [ball], WIDE, max_tile=40)
    assert np.mean(np.any(whole != tiled, axis=2)) < 0.01
    hints = FrameState(overlay=Overlay("Idle", (0.05, 0.05)))
    marked, _ = render(gl, [ball], WIDE, state=hints)
    x0, y0, x1, y1 = (round(c) for c in frame_rect((0.05, 0.05), SIZE))
    line = marked[y0 - 1:y0 + 1, x0 + 2:x1 - 2]  # the frame's top line
    assert line.min() < 200 and np.array_equal(line[..., 0], line[..., 1])  # the same in both eyes
    assert np.array_equal(marked[y0 + 3:y1 - 3, x0 + 3:x1 - 3], whole[y0 + 3:y1 - 3, x0 + 3:x1 - 3])


@pytest.mark.gl
def test_mono_output_is_unchanged_when_anaglyph_is_off(gl):
    ball = sphere_mesh(RED, radius=20.0)
    off, names = render(gl, [ball], False)
    default = ShadedRenderer()
    default.prepare(gl, scene([ball]))
    frame = OffscreenFrame(gl)
    plain = frame.render(default, projection(None, SIZE[0] / SIZE[1]), SIZE)
    frame.release()
    default.release()
    assert np.array_equal(off, plain)
    assert not np.array_equal(off[..., 0], off[..., 1])  # the shaded sphere keeps its colour
    assert "target:anaglyph" not in names


def run(*argv: str) -> int:
    import argparse

    from renderers.render_cli import add_arguments, run_render

    parser = argparse.ArgumentParser()
    add_arguments(parser)
    return run_render(parser.parse_args(list(argv)))


def assert_anaglyph(path) -> np.ndarray:
    image, _ = read_png(path.read_bytes())
    assert np.array_equal(image[..., 1], image[..., 2])
    differ = image[..., 0] != image[..., 1]
    assert 0 < differ.mean() < 0.5  # the eyes disagree where depth is off the centre plane
    return image


@pytest.mark.gl
def test_cli_anaglyph_flag(tmp_path, capsys):
    out = tmp_path / "a.png"
    assert run("--out", str(out), "--size", "96x80", "--ssaa", "1", "--renderer", "illustrative",
               "--anaglyph", "--memory") == 0
    text = capsys.readouterr().out
    assert "anaglyph" in text.splitlines()[0] and "target:anaglyph" in text
    assert assert_anaglyph(out).shape == (80, 96, 3)


@pytest.mark.gl
def test_scene_style_turns_anaglyph_on(tmp_path):
    from touchframe.data.scene_file import sample_path

    mask = sample_path().parent / "brain_mask.nii.gz"
    scene_file = tmp_path / "stereo.toml"
    scene_file.write_text(f'[style]\nanaglyph = true\n\n[[context]]\nname = "brain"\nfile = "{mask}"\n'
                          f'label = 1\n')
    out = tmp_path / "s.png"
    assert run(str(scene_file), "--out", str(out), "--size", "64x48", "--ssaa", "1") == 0
    assert_anaglyph(out)
