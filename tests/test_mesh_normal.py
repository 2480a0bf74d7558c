"""The mesh vertex's octahedral normal code (renderers/mesh_normal.py and its GLSL twin
renderers/glsl/mesh_normal.glsl): precision, the folds, and the shader decoding like numpy."""

from __future__ import annotations

import numpy as np
import pytest
from render_rig import gl_context

from renderers.base import upload_mesh
from renderers.mesh_normal import (
    MESH_LAYOUT,
    VERTEX_BYTES,
    decode_normals,
    encode_normals,
    pack_vertices,
    unpack_vertices,
)
from renderers.shaders import GLSL_DIR, ShaderSource

gl = pytest.fixture(scope="module", name="gl")(gl_context)

PROBE = """
// Transform feedback probe: decode a code, encode a vector, both as the mesh shaders do.
#include "mesh_normal.glsl"
#if defined VERTEX_SHADER
in uint in_code;
in vec3 in_vector;
out vec3 out_decoded;
flat out uint out_code;
void main() {
    out_decoded = mesh_normal_decode(in_code);
    out_code = mesh_normal_encode(in_vector);
}
#endif
"""


def unit_normals(count: int, seed: int = 11) -> np.ndarray:
    """Random unit normals, plus the axes and points exactly on the octahedron's folds."""
    rng = np.random.default_rng(seed)
    n = rng.normal(size=(count, 3))
    special = [*np.eye(3), *-np.eye(3), [1, 1, 0], [-1, 1, 0], [1, -1, 0], [-1, -1, 0],  # z = 0
               [0, 1, 1], [0, -1, 1], [0, 1, -1], [0, -1, -1],                          # x = 0
               [1, 0, -1], [-1, 0, -1], [0.3, 0.0, -0.9], [0.0, -0.2, -0.7]]             # y = 0, z < 0
    n[:len(special)] = special
    n[len(special):len(special) + 2000, 2] = 0.0            # on the equator (the fold), exactly
    n[len(special) + 2000:len(special) + 4000, 0] = 0.0     # x = 0 on both halves
    return n / np.linalg.norm(n, axis=1, keepdims=True)


def angle_deg(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Angle between unit vectors, accurate near 0 (atan2 of |a x b| and a . b)."""
    return np.degrees(np.arctan2(np.linalg.norm(np.cross(a, b), axis=1), np.sum(a * b, axis=1)))


def test_round_trip_within_a_hundredth_of_a_degree():
    n = unit_normals(100_000)
    back = decode_normals(encode_normals(n))
    err = angle_deg(n, back)
    assert err.max() < 0.01 and err.mean() < 0.003
    np.testing.assert_allclose(np.linalg.norm(back, axis=1), 1.0, atol=1e-12)
    assert np.array_equal(back[:6], np.vstack([np.eye(3), -np.eye(3)]))  # the axes: exact (snorm has 0)
    assert np.abs(back[n[:, 2] == 0, 2]).max() < 2 / 32767  # the fold z = 0: within two code steps
    assert encode_normals(np.zeros((1, 3)))[0] == 0 and np.array_equal(decode_normals([0]), [[0, 0, 1]])
    assert encode_normals(2.5 * n[:100]).tolist() == encode_normals(n[:100]).tolist()  # length ignored


def test_vertex_bytes_round_trip():
    rng = np.random.default_rng(2)
    v = rng.uniform(-100, 100, (30, 3))
    n = unit_normals(30)
    data = pack_vertices(v, n)
    assert len(data) == 30 * VERTEX_BYTES == 30 * 16 and MESH_LAYOUT == "3f 1u"
    pv, pn = unpack_vertices(data)
    np.testing.assert_allclose(pv, v.astype(np.float32), rtol=0, atol=0)
    assert angle_deg(pn, n).max() < 0.01


@pytest.mark.gl
def test_shader_decodes_and_encodes_like_numpy(gl, tmp_path):
    (tmp_path / "mesh_normal_probe.glsl").write_text(PROBE)
    ctx = gl.ctx
    program = ShaderSource((tmp_path, GLSL_DIR)).program(ctx, "mesh_normal_probe.glsl",
                                                         varyings=("out_decoded", "out_code"))
    n = unit_normals(4096)
    codes = encode_normals(n)
    codes[:3] = [0xFFFF8001, 0x80018001, 0x7FFF7FFF]  # -32767 halves, the corners of the square
    records = np.empty(len(n), [("code", "<u4"), ("vector", "<f4", (3,))])
    records["code"], records["vector"] = codes, n
    src, dst = ctx.buffer(records.tobytes()), ctx.buffer(reserve=16 * len(n))
    vao = ctx.vertex_array(program, [(src, "1u 3f", "in_code", "in_vector")])
    try:
        vao.transform(dst, vertices=len(n))
        out = np.frombuffer(dst.read(), [("decoded", "<f4", (3,)), ("code", "<u4")])
        np.testing.assert_allclose(out["decoded"], decode_normals(codes), rtol=0, atol=2e-6)
        # float32 in the shader vs float64 here: a coordinate may round the other way, never more
        ours, theirs = encode_normals(n).astype(np.int64), out["code"].astype(np.int64)
        for shift in (0, 16):
            a, b = (ours >> shift) & 0xFFFF, (theirs >> shift) & 0xFFFF
            a, b = a - ((a & 0x8000) << 1), b - ((b & 0x8000) << 1)
            assert np.abs(a - b).max() <= 1, shift
        assert angle_deg(decode_normals(out["code"]), n).max() < 0.01
    finally:
        for obj in (vao, program, src, dst):
            obj.release()


@pytest.mark.gl
def test_upload_mesh_writes_the_packed_layout(gl):
    v = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0]], float)
    n = np.array([[0, 0, 1], [0, 0, -1], [0.6, 0, -0.8]], float)
    buffer = upload_mesh(gl.ctx, v, n)
    try:
        assert buffer.layout == MESH_LAYOUT and buffer.nbytes == 3 * 16
        back_v, back_n = unpack_vertices(buffer.vbo.read())
        np.testing.assert_array_equal(back_v, v)
        assert angle_deg(back_n, n).max() < 0.01
    finally:
        buffer.vbo.release()
