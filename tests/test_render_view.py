"""The GL matrices reproduce touchframe.camera.Projection (the model every stage shares)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from render_rig import BOUNDS, gl_context, projection

from renderers.view import View, rotation_matrix
from touchframe import quaternion as qt
from touchframe.camera import Camera

gl = pytest.fixture(scope="module", name="gl")(gl_context)

RNG = np.random.default_rng(5)


def cameras(n: int = 20) -> list[Camera]:
    out = [Camera()]
    for _ in range(n):
        q = qt.normalize(tuple(RNG.normal(size=4)))
        out.append(Camera(q, tuple(RNG.uniform(-40, 40, size=2)), float(np.exp(RNG.uniform(-1.5, 2.5)))))
    return out


def world_points(n: int = 50) -> np.ndarray:
    return RNG.uniform(-50, 50, size=(n, 3)) + np.asarray(BOUNDS.center)


def expected(proj, points) -> np.ndarray:
    return np.array([proj.world_to_view(tuple(p)) for p in points])


def test_rotation_matrix_is_quaternion_rotate():
    for _ in range(20):
        q = qt.normalize(tuple(RNG.normal(size=4)))
        v = tuple(RNG.normal(size=3))
        assert np.allclose(rotation_matrix(q) @ v, qt.rotate(q, v), atol=1e-14)


@pytest.mark.parametrize("aspect", [1.0, 16 / 9, 0.5])
def test_matrices_match_projection(aspect):
    height = 90
    width = round(height * aspect)
    for camera in cameras():
        proj = projection(camera, width / height)
        view = View.from_projection(proj, width, height)
        points = world_points()
        want = expected(proj, points)
        visible = want[:, 2] > view.near
        got = view.world_to_view_units(points[visible])
        assert np.abs(got - want[visible, :2]).max() < 1e-9
        eye = (np.hstack([points, np.ones((len(points), 1))]) @ view.view_matrix.T)[:, 2]
        assert np.allclose(-eye, want[:, 2], atol=1e-9)  # depth = distance in front of the eye


def test_near_far_enclose_the_bounds():
    for camera in cameras():
        view = View.from_projection(projection(camera), 64, 64)
        corners = np.array([[x, y, z] for x in BOUNDS.ranges[0] for y in BOUNDS.ranges[1]
                            for z in BOUNDS.ranges[2]])
        ndc_z = view.world_to_ndc(corners)[:, 2]
        assert np.all(np.abs(ndc_z) < 1.0) and view.near > 0


def test_crop_is_the_same_pixels_shifted():
    view = View.from_projection(projection(Camera(zoom=1.7), 1.5), 300, 200)
    points = world_points()
    full = view.world_to_pixel(points)
    tile = view.crop(120, 50, 64, 80)
    assert np.abs(tile.world_to_pixel(points) - (full - [120, 50])).max() < 1e-9


def test_aspect_mismatch_is_refused():
    with pytest.raises(ValueError, match="aspect"):
        View.from_projection(projection(aspect=1.0), 200, 100)


@pytest.mark.gl
def test_gl_vertex_shader_lands_where_projection_says(gl):
    """The float32 matrices through the real vertex shader (transform feedback of gl_Position)."""
    from renderers.shaders import ShaderSource

    source = ShaderSource()
    program = source.program(gl.ctx, "shaded_lines.glsl", varyings=("gl_Position",))
    worst = 0.0
    for camera in [*cameras(8), Camera(zoom=50.0), Camera(zoom=0.05)]:
        proj = projection(camera, 4 / 3)
        view = View.from_projection(proj, 400, 300)
        points = world_points(400)
        want = expected(proj, points)
        # On-screen points only: float32 error grows with |u| (10^2 off-screen at zoom 10).
        keep = (want[:, 2] > view.near) & (np.abs(want[:, 0]) <= 4 / 3) & (np.abs(want[:, 1]) <= 1)
        points, want = points[keep], want[keep]
        for key, data in view.uniform_bytes().items():
            if key in program:
                program[key].write(data)
        vbo = gl.ctx.buffer(points.astype(np.float32).tobytes())
        out = gl.ctx.buffer(reserve=len(points) * 16)
        vao = gl.ctx.vertex_array(program, [(vbo, "3f", "in_position")])
        vao.transform(out, mode=0, vertices=len(points))  # GL_POINTS
        clip = np.frombuffer(out.read(), dtype=np.float32).reshape(-1, 4).astype(np.float64)
        for obj in (vao, vbo, out):
            obj.release()
        u = clip[:, 0] / clip[:, 3] * (4 / 3)
        v = clip[:, 1] / clip[:, 3]
        err = max(np.abs(u - want[:, 0]).max(), np.abs(v - want[:, 1]).max())
        assert err < 1e-6, (camera, err)
        worst = max(worst, err)
        assert np.allclose(clip[:, 3], want[:, 2], rtol=1e-6)  # w = depth in front of the eye
    assert math.isfinite(worst)
