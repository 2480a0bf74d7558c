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

    from touchframe.commands.render import add_arguments
    from touchframe.commands.render import run as run_render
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
    from touchframe.data.from_toml import sample_path

    mask = sample_path().parent / "brain_mask.nii.gz"
    scene_file = tmp_path / "stereo.toml"
    scene_file.write_text(f'[style]\nanaglyph = true\n\n[[context]]\nname = "brain"\nfile = "{mask}"\n'
                          f'label = 1\n')
    out = tmp_path / "s.png"
    assert run(str(scene_file), "--out", str(out), "--size", "64x48", "--ssaa", "1") == 0
    assert_anaglyph(out)


# -- both eyes see one scene: every choice from the cyclopean camera ------------------------------
#
# The eyes straddle a cutting plane whenever the camera looks down it: on the default view
# (from above, planes through the centre) a cut chosen per eye opened the upper left quadrant
# for the left eye and the upper right for the right eye. An eye view with its ``center``
# stripped (``dataclasses.replace(view, center=None)``) decides from its own camera again: the
# old behaviour, kept below to show that each test fails the way the bug did.

STEP_MM = 2.0
CUT_STATE = FrameState(planes=(0.0, 0.0, 0.0))
EYES = Stereo(0.1)
"""Disparity of a few pixels at 200x160, zoom 2: enough for 'within a pixel' to mean something."""
SPHERE_SIZE = (200, 160)


def sphere_volume_scene():
    """A 30 mm sphere (a volume: the planes cut it) with gray matter in a shell (stipples)."""
    from render_rig import BOUNDS

    from renderers.base import RenderScene, TissueMap, VolumeSurface

    n = 50
    g = (np.arange(n) - (n - 1) / 2) * STEP_MM
    affine = np.diag([STEP_MM, STEP_MM, STEP_MM, 1.0])
    affine[:3, 3] = g[0]
    x, y, z = np.meshgrid(g, g, g, indexing="ij")
    r = np.sqrt(x * x + y * y + z * z)
    shell = ((r > 18.0) & (r < 30.0)).astype(np.float32)
    return RenderScene(BOUNDS, (VolumeSurface("sphere", (r < 30.0).astype(np.float32), affine, 0.5),),
                       gray_matter=TissueMap("shell", shell, affine, 0.5))


def eye_views(proj, size, state=CUT_STATE, stereo=EYES, per_eye=False) -> list[View]:
    """(left, right) eye views; ``per_eye``: without their cyclopean view (the old behaviour)."""
    import dataclasses

    views = [View.from_projection(proj, *size, state=state, eye_offset_mm=e)
             for e in stereo.eye_offsets(proj)]
    return [dataclasses.replace(v, center=None) for v in views] if per_eye else views


def test_eye_views_carry_their_cyclopean_view():
    proj = projection(TURNED, 1.5)
    state = FrameState(planes=(1.0, 2.0, 3.0))
    mono = View.from_projection(proj, 150, 100, state=state)
    assert mono.cyclopean is mono and mono.crop(10, 20, 40, 30).cyclopean.center is None
    for eye in eye_views(proj, (150, 100), state):
        centre = eye.cyclopean
        assert centre.eye_offset_mm == 0.0 and centre.state is eye.state is state
        assert np.array_equal(centre.mvp, mono.mvp) and not np.array_equal(eye.mvp, mono.mvp)
        tile = eye.crop(10, 20, 40, 30)
        assert np.array_equal(tile.cyclopean.mvp, mono.crop(10, 20, 40, 30).mvp)
        assert tile.cyclopean.origin_px == tile.origin_px == (10, 20)


def test_the_cut_is_decided_from_the_centre_eye():
    from renderers.illustrative.slices import cut_of

    scene = sphere_volume_scene()
    proj = projection(None, 4 / 3)
    mono = cut_of(scene, View.from_projection(proj, 160, 120, state=CUT_STATE))
    for stereo in (Stereo(), EYES):
        cuts = [cut_of(scene, v) for v in eye_views(proj, (160, 120), stereo=stereo)]
        assert all(np.array_equal(c[1], mono[1]) for c in cuts)
        old = [cut_of(scene, v)[1] for v in eye_views(proj, (160, 120), stereo=stereo, per_eye=True)]
        assert old[0][0] == -old[1][0]  # per eye, the x side flips between the eyes


def test_stipple_walk_keeps_the_same_dots_in_both_eyes():
    """Levels and counts from the cyclopean view, culling per eye: the dots inside both eyes'
    images are one set (per eye, the projected areas differ and so do the counts)."""
    from renderers.stipple.tiles import default_tiles
    from renderers.stipple.walk import Face, walk

    proj = projection(Camera(TURNED.rotation, zoom=3.0), 4 / 3)
    size = (160, 120)
    faces = [Face((0.0, 0.0, 0.0), (1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (-50.0, 50.0), (-50.0, 50.0), 3, 2),
             Face((0.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0), (-50.0, 50.0), (-50.0, 50.0), 1, 0)]
    tiles = default_tiles()
    eyes = eye_views(proj, size)

    def both_inside(points):
        ok = np.ones(len(points), bool)
        for v in eyes:
            ok &= np.all(np.abs(v.world_to_ndc(points[:, :3].astype(np.float64))[:, :2]) < 1.0, axis=1)
        return {tuple(q) for q in points[ok].tolist()}

    now = [walk(tiles, faces, v.cyclopean.mvp, size, 0.05, cull=v.mvp) for v in eyes]
    before = [walk(tiles, faces, v.mvp, size, 0.05) for v in eyes]
    left, right = (both_inside(p) for p in now)
    assert len(left) > 500 and left == right
    old_left, old_right = (both_inside(p) for p in before)
    assert len(old_left ^ old_right) > 50
    mono = View.from_projection(proj, *size)
    assert np.array_equal(walk(tiles, faces, mono.mvp, size, 0.05), walk(tiles, faces, mono.mvp, size, 0.05,
                                                                         cull=mono.mvp))


def read_target(gl, name: str, size) -> np.ndarray:
    """(H, W, C) uint8 of a render target, top row first."""
    from renderers.gl import TARGETS

    w, h = size
    data = np.frombuffer(gl.targets.get(name).read(alignment=1), np.uint8)
    return data.reshape(h, w, TARGETS[name].components)[::-1]


def draw_eye(gl, renderer, view: View) -> dict:
    """One eye drawn alone: its ink, G-buffer (depth, ids, world positions), dots and cut."""
    from renderers.illustrative.gbuffer import read_depth, read_normals, world_positions

    size = (view.width, view.height)
    renderer.render(view, gl.targets.framebuffer(renderer.output_targets))
    depth = read_depth(gl, *size)
    layer = renderer.slice_layer
    dots = (read_target(gl, "stipple", size)[..., 0] > 127) if layer.stippled else np.zeros(depth.shape, bool)
    return {"ink": read_target(gl, renderer.output_targets[0], size)[..., 0] < 128, "dots": dots,
            "depth": depth[::-1], "ids": read_normals(gl, *size)[1][::-1],
            "world": world_positions(depth, view)[::-1], "cut": layer.cut, "view": view}


def near_edges(eye: dict, k: int) -> np.ndarray:
    """Pixels within ``k`` px of an id change or a depth step (silhouettes, per eye by nature,
    and where one eye sees past an edge the other does not), of the background, or of the border."""
    ids, depth = eye["ids"], eye["depth"]
    out = ids == 0
    for dy in range(-k, k + 1):
        for dx in range(-k, k + 1):
            i, d = np.roll(ids, (dy, dx), (0, 1)), np.roll(depth, (dy, dx), (0, 1))
            out |= (i != ids) | (np.abs(d - depth) > 0.02 * depth)
    out[:k + 1] = out[-k - 1:] = out[:, :k + 1] = out[:, -k - 1:] = True
    return out


def unmatched(a: dict, b: dict, key: str, edge_px: int = 5) -> tuple[float, int]:
    """(fraction, count) of eye ``a``'s ``key`` pixels (ink or dots) away from edges whose surface
    point, projected into eye ``b``, is not the surface ``b`` shows there or has no ``b`` pixel of
    the same kind within one pixel."""
    chosen = a[key] & ~near_edges(a, edge_px)
    points, ids = a["world"][chosen], a["ids"][chosen]
    vb = b["view"]
    px = np.floor(vb.world_to_pixel(points)).astype(int)
    h, w = b["ids"].shape
    keep = (px[:, 0] >= 0) & (px[:, 0] < w) & (px[:, 1] >= 0) & (px[:, 1] < h)
    points, ids, (x, y) = points[keep], ids[keep], px[keep].T
    depth = depth_of(vb, points)
    same_surface = (np.abs(b["depth"][y, x] - depth) < 0.01 * depth) & (b["ids"][y, x] == ids)
    grown = b[key].copy()
    for dy in (-1, 0, 1):
        for dx in (-1, 0, 1):
            grown |= np.roll(b[key], (dy, dx), (0, 1))
    miss = ~(same_surface & grown[y, x])
    return float(miss.mean()) if len(miss) else 0.0, len(miss)


SPHERE_VIEWS = {"above": (Camera(zoom=2.0), 1.0), "turned": (Camera(TURNED.rotation, zoom=3.0), 4.0)}
"""Camera and stipple density: the default view (the eyes straddle the x plane), and one that
sees all three faces with many dots (per eye, the walk's counts differ)."""


@pytest.fixture(scope="module")
def sphere_eyes(gl):
    """The cut sphere with stipples: {(view name, per eye): (left, right) eye drawings}."""
    from renderers.illustrative import IllustrativeRenderer
    from renderers.illustrative.slices import StippleStyle

    renderer = IllustrativeRenderer()
    renderer.prepare(gl, sphere_volume_scene())
    gl.targets.resize(SPHERE_SIZE, SPHERE_SIZE)
    renderer.resize(*SPHERE_SIZE)
    pairs = {}
    for name, (camera, density) in SPHERE_VIEWS.items():
        renderer.stipple = StippleStyle(size_px=2.0, density=density)
        proj = projection(camera, SPHERE_SIZE[0] / SPHERE_SIZE[1])
        for old in (False, True):
            pairs[name, old] = [draw_eye(gl, renderer, v) for v in eye_views(proj, SPHERE_SIZE, per_eye=old)]
    renderer.release()
    return pairs


def faces_seen(eye: dict) -> dict[int, np.ndarray]:
    """Slice id -> the mean world point of its pixels, for faces covering >= 0.5 % of the image."""
    ids = eye["ids"]
    return {int(i): eye["world"][ids == i].mean(axis=0) for i in (-1, -2, -3) if (ids == i).mean() >= 0.005}


@pytest.mark.gl
def test_both_eyes_cut_the_same_octant_and_see_the_same_slice_faces(sphere_eyes):
    left, right = sphere_eyes["above", False]
    assert np.array_equal(left["cut"][1], right["cut"][1])
    seen = [faces_seen(e) for e in (left, right)]
    assert seen[0].keys() == seen[1].keys() and -3 in seen[0]          # the z face, from above
    for face in seen[0]:
        assert np.abs(seen[0][face] - seen[1][face]).max() < 2.0, face    # the same part of it
    old_left, old_right = sphere_eyes["above", True]
    assert old_left["cut"][1][0] == -old_right["cut"][1][0]
    x_of_z_face = [faces_seen(e)[-3][0] for e in (old_left, old_right)]
    assert x_of_z_face[0] < -5.0 < 5.0 < x_of_z_face[1]                 # opened on either side


@pytest.mark.gl
def test_strokes_and_dots_of_one_eye_land_on_the_others(sphere_eyes):
    """Each eye's ink (hatching strokes, the slices' iso-lines) and gray-matter dots, taken back
    to the surface through its G-buffer and projected into the other eye, meet the same surface
    and ink of the same kind within one pixel there (silhouettes excepted). Measured: none
    unmatched; per eye, from above 28 % of the ink and every dot (the cut), turned 2.5-4 % of the
    dots (the walk's counts; before the dots' gray matter was sampled at their centres, the
    pixel under a centre also lost 1-5 % of the dots near the gray-matter boundary)."""
    for name in SPHERE_VIEWS:
        left, right = sphere_eyes[name, False]
        assert abs(left["view"].stereo_parallax_px(300.0)) > 1.0        # the eyes do differ
        for key, least in (("ink", 500), ("dots", 20)):
            for a, b in ((left, right), (right, left)):
                fraction, count = unmatched(a, b, key)
                assert count >= least and fraction <= 0.01, (name, key, fraction, count)
    old_left, old_right = sphere_eyes["above", True]
    assert unmatched(old_left, old_right, "ink")[0] > 0.2
    assert unmatched(old_left, old_right, "dots")[0] > 0.5
    old_left, old_right = sphere_eyes["turned", True]
    assert min(unmatched(old_left, old_right, "dots")[0], unmatched(old_right, old_left, "dots")[0]) > 0.015


@pytest.mark.gl
def test_both_eyes_draw_the_same_fibers_at_the_same_level(gl):
    """Fibers on the zero-parallax plane (z = 0, seen from above): whatever subset and level an
    eye draws shows directly, so the two eyes' images must agree, moving (simplified) or not."""
    from render_rig import fiber

    from renderers.illustrative import IllustrativeRenderer
    from renderers.illustrative.fiber_style import FiberStyle

    t = np.linspace(-40.0, 40.0, 161)
    wavy = [np.stack([t, 12.0 + 4.0 * np.sin(t / 3.0), np.zeros_like(t)], axis=1),
            np.stack([t, -12.0 + 4.0 * np.sin(t / 3.0), np.zeros_like(t)], axis=1)]
    s = scene(fibers=[fiber(wavy, name="cst")])
    renderer = IllustrativeRenderer(fibers=FiberStyle(line_px=2.0, halo_px=2.0, moving_tolerance_mm=3.0))
    renderer.prepare(gl, s)
    frame = OffscreenFrame(gl)
    images = {}
    for moving in (False, True):
        state = FrameState(selection_mode=True, selected={"cst": np.array([True, False])}, moving=moving)
        images[moving] = frame.render(renderer, projection(None, SIZE[0] / SIZE[1]), SIZE, 1, state=state,
                                      anaglyph=WIDE)
    frame.release()
    renderer.release()
    (_, top), (_, bottom) = View.from_projection(projection(None, SIZE[0] / SIZE[1]), *SIZE).world_to_pixel(
        np.array([[0.0, 12.0, 0.0], [0.0, -12.0, 0.0]]))
    for image in images.values():
        left, right = image[..., 0] < 128, image[..., 1] < 128
        assert left[:int(top) + 8].sum() > 100 and not left[int(bottom) - 8:].any()  # the selected one only
        assert np.sum(left != right) <= 2, np.sum(left != right)
    assert np.sum((images[True][..., 0] < 128) != (images[False][..., 0] < 128)) > 30  # simplified


@pytest.mark.gl
def test_illustrative_anaglyph_tiles_match_the_whole_image(gl):
    """The cut, slices and stipples in tiles: each tile decides from its crop of the centre view."""
    from renderers.illustrative import IllustrativeRenderer

    renderer = IllustrativeRenderer()
    renderer.prepare(gl, sphere_volume_scene())
    images = []
    for max_tile in (None, 120):
        frame = OffscreenFrame(gl)
        images.append(frame.render(renderer, projection(Camera(zoom=2.0), 4 / 3), (160, 120), 1,
                                   max_tile=max_tile, state=CUT_STATE, anaglyph=EYES))
        assert (frame.last_plan.tile_w < 160) == (max_tile is not None)
        frame.release()
    renderer.release()
    whole, tiled = images
    assert np.mean(np.any(whole != tiled, axis=2)) < 0.01
    assert (whole[..., 0] < 128).sum() > 500


def quadrant_ink(image: np.ndarray) -> np.ndarray:
    """Ink (%) of the upper left and upper right quadrants of the brain per eye (rows: left eye =
    red, right eye = green): the ink's bounding box split at the image centre."""
    inked = (image[..., 0] < 128) | (image[..., 1] < 128)
    ys, xs = np.nonzero(inked)
    y0, x0, x1 = ys.min(), xs.min(), xs.max() + 1
    cy, cx = image.shape[0] // 2, image.shape[1] // 2
    return np.array([[100.0 * (image[y0:cy, a:b, ch] < 128).mean() for a, b in ((x0, cx), (cx, x1))]
                     for ch in (0, 1)])


@pytest.mark.gl
def test_cli_anaglyph_of_the_sample_opens_one_quadrant_for_both_eyes_tiled_or_not(tmp_path):
    """``touchframe render --anaglyph`` on the sample seen from above (``--view top``): each eye
    once opened its own quadrant (upper left for the left eye, upper right for the right); both
    eyes must open the same one, and ``--tile`` render the same."""
    paths = [tmp_path / "whole.png", tmp_path / "tiled.png"]
    for path, tile in zip(paths, ((), ("--tile", "100")), strict=True):
        assert run("--out", str(path), "--size", "160x120", "--ssaa", "1", "--renderer", "illustrative",
                   "--anaglyph", "--view", "top", *tile) == 0
    whole, tiled = (assert_anaglyph(p) for p in paths)
    assert np.mean(np.any(whole != tiled, axis=2)) < 0.01
    for image in (whole, tiled):
        ink = quadrant_ink(image)
        opened = np.argmin(ink, axis=1)
        assert opened[0] == opened[1], ink                          # the same quadrant is cut open
        assert np.abs(ink[0] - ink[1]).max() < 5.0, ink             # ... and inked alike
        assert ink.max() - ink.min() > 10.0, ink                    # the open quadrant is the emptier
