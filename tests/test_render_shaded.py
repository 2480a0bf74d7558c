"""The plain shaded renderer on llvmpipe: lit sphere, fibers, memory, supersampling, tiles."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
from render_rig import BOUNDS, SPHERE_R, fiber, gl_context, projection, scene, sphere_mesh

from renderers.fiber_draws import INDIRECT_WORDS
from renderers.frame import OffscreenFrame
from renderers.gl import memory_report
from renderers.mesh_normal import LAYOUT_DESCRIPTION, VERTEX_BYTES
from renderers.shaded import ShadedRenderer
from renderers.view import View
from touchframe import quaternion as qt
from touchframe.camera import Camera

pytestmark = pytest.mark.gl
gl = pytest.fixture(scope="module", name="gl")(gl_context)

WHITE = np.array([255, 255, 255], np.uint8)
TOP_FIBER = [[[-45.0, 40.0, 0.0], [0.0, 40.0, 0.0], [45.0, 40.0, 0.0]]]


def draw(gl, s, size=(128, 128), ssaa=1, camera=None, max_tile=None, renderer=None):
    renderer = renderer or ShadedRenderer()
    renderer.prepare(gl, s)
    frame = OffscreenFrame(gl)
    image = frame.render(renderer, projection(camera, size[0] / size[1]), size, ssaa, max_tile=max_tile)
    return image, renderer, frame


def luminance(pixel) -> float:
    return float(np.asarray(pixel, np.float64) @ [0.2126, 0.7152, 0.0722])


def test_lit_sphere(gl):
    size = 128
    image, renderer, _ = draw(gl, scene([sphere_mesh()]), (size, size))
    covered = np.any(image != WHITE, axis=2)
    # Background exact: the corners and everything outside the silhouette are pure white.
    assert np.all(image[~covered] == WHITE) and covered.sum() > 0
    proj = projection()
    f = 1.0 / proj.tan_half
    rho = f * math.tan(math.asin(SPHERE_R / proj.distance))  # silhouette radius, view units
    expected_px = rho * size / 2
    measured_px = math.sqrt(covered.sum() / math.pi)
    assert abs(measured_px - expected_px) < 1.0, (measured_px, expected_px)
    ys, xs = np.nonzero(covered)
    assert abs(xs.mean() + 0.5 - size / 2) < 0.5 and abs(ys.mean() + 0.5 - size / 2) < 0.5
    centre = luminance(image[size // 2, size // 2])
    limb = luminance(image[size // 2, size // 2 + int(0.92 * expected_px)])
    assert centre > limb + 60, (centre, limb)
    # Headlight: brightness falls monotonically from the centre to the limb along a radius.
    row = [luminance(image[size // 2, size // 2 + i]) for i in range(0, int(0.9 * expected_px), 4)]
    assert all(a >= b - 1 for a, b in itertools.pairwise(row))
    assert renderer.warnings == []


def test_fibers_are_lines_of_their_colour(gl):
    size = (160, 120)
    image, _, _ = draw(gl, scene(fibers=[fiber(TOP_FIBER)]), size)
    view = View.from_projection(projection(aspect=size[0] / size[1]), *size)
    (x0, y0), (x1, _) = view.world_to_pixel(np.array([TOP_FIBER[0][0], TOP_FIBER[0][-1]]))
    red = np.all(image == [255, 0, 0], axis=2)
    assert np.all(red | np.all(image == WHITE, axis=2))  # only red and background
    rows, cols = np.nonzero(red)
    assert np.all(np.abs(rows + 0.5 - y0) <= 1.0)
    assert abs(cols.min() - x0) <= 1 and abs(cols.max() + 1 - x1) <= 1
    assert abs(red.sum() - (x1 - x0)) <= 2  # one pixel per column: a 1-px line


def test_fiber_in_front_of_and_behind_a_sphere(gl):
    front = fiber([[[-45.0, 0.0, 40.0], [45.0, 0.0, 40.0]]], name="front")
    behind = fiber([[[0.0, -45.0, -40.0], [0.0, 45.0, -40.0]]], (0.0, 0.0, 1.0, 1.0), name="behind")
    image, _, _ = draw(gl, scene([sphere_mesh()], [front, behind]))
    assert np.all(image[64, 64] == [255, 0, 0])  # the front fiber crosses the sphere's centre
    blue = np.all(image[:, 63:65] == [0, 0, 255], axis=2).any(axis=1)  # x = 0 is on a pixel edge
    assert blue.any() and not blue[44:84].any()  # the one behind shows only outside the sphere


def test_translucent_surface_shows_what_is_inside(gl):
    inside = fiber([[[-20.0, 0.0, 0.0], [20.0, 0.0, 0.0]]])
    image, _, _ = draw(gl, scene([sphere_mesh((0.8, 0.8, 0.8, 0.3))], [inside]))
    pixel = image[64, 64].astype(int)
    assert pixel[0] > pixel[1] + 100 and pixel[0] > pixel[2] + 100  # red shows through


def test_memory_report_is_what_was_allocated(gl):
    mesh = sphere_mesh()
    fibers = fiber([[[0, 0, 0], [1, 2, 3], [4, 5, 6]], [[1, 1, 1], [2, 2, 2]]])
    for ssaa in (1, 2):
        _, renderer, _ = draw(gl, scene([mesh], [fibers]), (96, 64), ssaa)
        entries = memory_report(gl, renderer)
        w, h = 96 * ssaa, 64 * ssaa
        targets = 2 * w * h * 4 + (96 * 64 * 4 if ssaa > 1 else 0)
        buffers = len(mesh.vertices) * VERTEX_BYTES + 5 * 12 + 2 * INDIRECT_WORDS * 4  # 16 B a vertex
        assert VERTEX_BYTES == 16 and sum(e.bytes for e in entries) == targets + buffers
        assert LAYOUT_DESCRIPTION in next(e.why for e in entries if e.name.startswith("mesh:"))
        # ... and each entry is the size of the real GL object it names.
        made = gl.targets._made
        for e in entries:
            if e.name.startswith("target:"):
                obj = made[e.name.split(":")[1]]
                assert e.bytes == obj.width * obj.height * 4
        assert [e.bytes for e in entries if e.kind == "buffer"] == [
            renderer._meshes[0].buffer.vbo.size, renderer._fibers[0].lines.vbo.size,
            renderer._fibers[0].lines.draws.buffer.size]
        renderer.release()
        assert renderer.memory() == []


def test_nothing_allocated_for_fibers_without_fibers(gl):
    _, renderer, _ = draw(gl, scene([sphere_mesh()]))
    names = [e.name for e in memory_report(gl, renderer)]
    assert not any(n.startswith("fibers") for n in names)
    assert "shaded_lines.glsl" not in renderer._programs
    assert [p.name for p in renderer.passes] == ["surfaces"]
    assert "target:resolve" not in names  # no supersampling, no resolve target
    _, renderer, _ = draw(gl, scene(fibers=[fiber(TOP_FIBER)]))
    assert not any(e.name.startswith("mesh") for e in renderer.memory())
    assert "shaded_mesh.glsl" not in renderer._programs


def test_prepare_again_reuses_uploads(gl):
    mesh, fibers = sphere_mesh(), fiber(TOP_FIBER)
    s = scene([mesh], [fibers])
    _, renderer, _ = draw(gl, s)
    vbo = renderer._meshes[0].buffer.vbo
    renderer.prepare(gl, s)
    assert renderer._meshes[0].buffer.vbo is vbo
    renderer.prepare(gl, scene([mesh]))  # fibers gone: their buffers released
    assert len(renderer._fibers) == 0 and renderer._meshes[0].buffer.vbo is vbo


def test_supersampling_is_a_box_filter(gl):
    s = scene([sphere_mesh()], [fiber(TOP_FIBER)])
    camera = Camera(qt.from_axis_angle((1.0, 1.0, 0.0), 0.7), (5.0, -3.0), 1.3)
    # 1-px lines at 2x supersampling are 2 render px wide: the same as 2-px lines at 1x.
    big, _, _ = draw(gl, s, (256, 192), 1, camera, renderer=ShadedRenderer(line_width_px=2.0))
    small, _, _ = draw(gl, s, (128, 96), 2, camera)
    box = big.reshape(96, 2, 128, 2, 3).astype(np.float64).mean(axis=(1, 3))
    assert np.abs(small - box).max() <= 1.0  # rounding of the RGBA8 store only
    for ssaa in (3, 4):
        image, _, _ = draw(gl, s, (40, 30), ssaa, camera)
        assert image.shape == (30, 40, 3)


@pytest.mark.parametrize(("ssaa", "max_tile"), [(1, 32), (2, 48), (3, 100)])
def test_tiled_equals_untiled(gl, ssaa, max_tile):
    s = scene([sphere_mesh(), sphere_mesh((0.6, 0.7, 0.9, 0.4), 45.0, name="shell")],
              [fiber(TOP_FIBER),
               fiber([[[-40.0, -40.0, 40.0], [35.0, 30.0, -20.0]]], (0, 0.5, 0, 1), "diag")])
    camera = Camera(qt.from_axis_angle((0.3, 1.0, 0.2), 0.9), (4.0, 2.0), 1.6)
    whole, _, frame = draw(gl, s, (120, 90), ssaa, camera)
    assert len(frame.last_plan.origins()) == 1
    tiled, _, frame = draw(gl, s, (120, 90), ssaa, camera, max_tile=max_tile)
    assert len(frame.last_plan.origins()) > 4
    diff = np.abs(tiled.astype(int) - whole.astype(int)).max(axis=2)
    # Measured: 1 pixel of 10 800 differs, a silhouette pixel whose centre sits on an edge and
    # moves across it by float32 rounding of the tile's projection (renderers/view.py).
    assert (diff > 0).sum() <= 5, ((diff > 0).sum(), diff.max())


def test_bounds_fixture_frames_the_sphere():
    assert BOUNDS.radius == pytest.approx(50 * math.sqrt(3))
