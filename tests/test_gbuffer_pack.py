"""The packed G-buffer normal + id (gbuffer_pack.glsl and its numpy twin renderers.illustrative.gbuffer)."""

from __future__ import annotations

import numpy as np
import pytest
from render_rig import gl_context

from renderers.illustrative.gbuffer import pack_normals, unpack_normals
from renderers.illustrative.renderer import SHADERS
from renderers.shaders import ShaderSource

gl = pytest.fixture(scope="module", name="gl")(gl_context)

PROGRAM = """
#if defined VERTEX_SHADER
#include "fullscreen.glsl"
void main() { fullscreen_triangle(); }
#elif defined FRAGMENT_SHADER
#include "gbuffer_pack.glsl"
#if PACK
uniform sampler2D u_in;        // xyz: normal, w: id; the depth is the id + 0.3 (any float)
out uvec2 f_out;
void main() {
    vec4 v = texelFetch(u_in, ivec2(gl_FragCoord.xy), 0);
    f_out = gb_pack(v.w + 0.3, normalize(v.xyz), v.w);
}
#else
uniform usampler2D u_in;
out vec4 f_out;
void main() {
    uvec2 t = texelFetch(u_in, ivec2(gl_FragCoord.xy), 0).xy;
    f_out = vec4(gb_unpack_normal(t.y).xyz, gb_unpack_normal(t.y).w + 100.0 * gb_depth(t));
}
#endif
#endif
"""


def normals(count: int, seed: int = 5) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    n = rng.normal(size=(count, 3))
    n[:6] = np.vstack([np.eye(3), -np.eye(3)])          # the octahedron's corners and folds
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    return n, rng.integers(-3, 17, size=count)


def angle_deg(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return np.degrees(np.arccos(np.clip(np.sum(a * b, axis=-1), -1.0, 1.0)))


def test_numpy_round_trip_keeps_normals_within_0_06_degrees_and_ids_exact():
    n, ids = normals(20000)
    back, back_ids = unpack_normals(pack_normals(n, ids))
    assert angle_deg(n, back).max() < 0.06
    assert np.array_equal(back_ids, ids)
    _, zero_id = unpack_normals(np.zeros(1, np.uint32))       # the clear value is the background
    assert zero_id[0] == 0


@pytest.mark.gl
def test_shader_packs_and_unpacks_like_numpy(gl, tmp_path):
    (tmp_path / "pack_probe.glsl").write_text(PROGRAM)
    source = ShaderSource((tmp_path, *SHADERS.dirs))
    ctx = gl.ctx
    side = 64
    n, ids = normals(side * side)
    data = np.hstack([n, ids[:, None]]).astype(np.float32)
    texture = ctx.texture((side, side), 4, data.tobytes(), dtype="f4")
    packed = ctx.texture((side, side), 2, dtype="u4")
    unpacked = ctx.texture((side, side), 4, dtype="f4")
    vao = {}
    try:
        for flag, src, dst in ((1, texture, packed), (0, packed, unpacked)):
            program = source.program(ctx, "pack_probe.glsl", {"PACK": flag})
            fbo = ctx.framebuffer(color_attachments=[dst])
            fbo.use()
            src.use(location=0)
            program["u_in"].value = 0
            vao[flag] = (ctx.vertex_array(program, []), program, fbo)
            vao[flag][0].render(vertices=3)
        texels = np.frombuffer(packed.read(), np.uint32).reshape(-1, 2)
        assert np.array_equal(texels[:, 0].view(np.float32), (ids + 0.3).astype(np.float32))  # depth bits
        ours = pack_normals(n, ids)
        # float32 in the shader vs float64 here: a code may round the other way, never more
        for shift, mask, most in ((0, 4095, 1), (12, 4095, 1), (24, 255, 0)):  # x, y (12 bits), id (8)
            diff = ((texels[:, 1] >> shift) & mask).astype(int) - ((ours >> shift) & mask).astype(int)
            assert np.abs(diff).max() <= most, shift
        back, back_ids = unpack_normals(texels[:, 1])
        assert angle_deg(n, back).max() < 0.07 and np.array_equal(back_ids, ids)
        shader_back = np.frombuffer(unpacked.read(), np.float32).reshape(-1, 4)
        assert np.allclose(shader_back[:, :3], back, atol=1e-5)
        assert np.allclose(shader_back[:, 3], back_ids + 100.0 * (ids + 0.3), atol=1e-3)
    finally:
        for v, program, fbo in vao.values():
            v.release()
            program.release()
            fbo.release()
        for t in (texture, packed, unpacked):
            t.release()


WORLD_PROBE = """
#if defined VERTEX_SHADER
#include "fullscreen.glsl"
void main() { fullscreen_triangle(); }
#elif defined FRAGMENT_SHADER
#include "gbuffer_world.glsl"
uniform sampler2D u_depth;
out vec4 f_out;
void main() { ivec2 p = ivec2(gl_FragCoord.xy); f_out = gb_world(texelFetch(u_depth, p, 0).r, p); }
#endif
"""


@pytest.mark.gl
def test_shader_rebuilds_positions_from_depth_like_numpy_in_a_cropped_far_view(gl, tmp_path):
    """A tile (cropped projection) of a view of a scene 1e5 mm from the world origin: the shader's
    position from (pixel, depth) is numpy's (float64) minus the G-buffer origin, to float32's
    error at the eye distance; and numpy's lies on the ray of the pixel centre at that depth."""
    from renderers.illustrative.gbuffer import world_positions, world_uniforms
    from renderers.illustrative.styles import gbuffer_origin
    from renderers.view import View
    from touchframe import quaternion as qt
    from touchframe.camera import Camera, Projection

    centre = np.array([1.0e5, -0.7e5, 0.4e5])
    camera = Camera(rotation=qt.from_axis_angle((1.0, 0.3, 0.0), 0.7), zoom=3.0, pan=(4.0, -2.0))
    whole = View.from_projection(Projection(camera, tuple(centre), 50.0, 1.5, 30.0), 96, 64)
    view = whole.crop(40, 10, 32, 24)
    origin = gbuffer_origin(centre)
    rng = np.random.default_rng(3)
    depth = rng.uniform(whole.near, whole.far, size=(view.height, view.width))
    depth[0, :5] = 0.0                                   # background stays depth 0
    (tmp_path / "world_probe.glsl").write_text(WORLD_PROBE)
    program = ShaderSource((tmp_path, *SHADERS.dirs)).program(gl.ctx, "world_probe.glsl")
    src = gl.ctx.texture((view.width, view.height), 1, depth.astype(np.float32).tobytes(), dtype="f4")
    dst = gl.ctx.texture((view.width, view.height), 4, dtype="f4")
    fbo = gl.ctx.framebuffer(color_attachments=[dst])
    vao = gl.ctx.vertex_array(program, [])
    try:
        fbo.use()
        src.use(location=0)
        program["u_depth"].value = 0
        for key, value in world_uniforms(view, origin).items():
            program[key].value = value
        program["u_view_to_world"].write(np.ascontiguousarray(view.view_matrix[:3, :3], np.float32).tobytes())
        vao.render(vertices=3)
        shader = np.frombuffer(dst.read(), np.float32).reshape(view.height, view.width, 4).astype(np.float64)
    finally:
        for obj in (vao, fbo, dst, src, program):
            obj.release()
    ours = world_positions(depth.astype(np.float32).astype(np.float64), view)
    surface = depth > 0
    # a few float32 ulps of the eye distance (measured 3e-5 mm at 293 mm), not of the 1e5 mm coordinates
    assert np.abs(shader[..., :3] - (ours - origin))[surface].max() < 5e-7 * whole.far
    assert np.array_equal(shader[..., 3], depth.astype(np.float32))
    # numpy's point projects back to the pixel centre it came from, at its depth
    jj, ii = np.nonzero(surface)
    px = view.world_to_pixel(ours[surface])
    assert np.allclose(px[:, 0], ii + 0.5, atol=1e-6)
    assert np.allclose(px[:, 1], view.height - (jj + 0.5), atol=1e-6)
    eye = np.linalg.inv(view.view_matrix)[:3, 3]
    forward = -view.view_matrix[2, :3]
    assert np.allclose((ours[surface] - eye) @ forward, depth[surface], rtol=1e-7)
