"""GPU iso-surfaces (renderers.isosurface): the case table, the CPU reference, and the shaders
held to both the reference (vertex for vertex) and scikit-image (counts, areas, distances)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from render_rig import gl_context

from renderers.base import MeshBuffer, RendererError, as_mesh_buffer
from renderers.isosurface import IsoVolume, cache_memory, cached_volumes, extract, release_cache, trim_cache
from renderers.isosurface.reference import block_order, cell_grid, reference_mesh, triangle_areas
from renderers.isosurface.tables import FACES, edge_corners, max_triangles, triangle_table
from renderers.isosurface.texture import choose_format
from renderers.mesh_normal import MESH_LAYOUT, VERTEX_BYTES, decode_normals, encode_normals
from touchframe.data.from_toml import sample_path
from touchframe.data.volumes import Volume

gl = pytest.fixture(scope="module", name="gl")(gl_context)

CENTRE = np.array([23.31, 22.83, 23.07])  # off the grid's symmetry: no ties
RADIUS = 17.0


def sphere_field(n: int = 48, radius: float = RADIUS, centre: np.ndarray = CENTRE) -> np.ndarray:
    """Signed distance to a sphere, positive inside (float32)."""
    g = np.indices((n, n, n), dtype=np.float64)
    return (radius - np.sqrt(sum((g[i] - centre[i]) ** 2 for i in range(3)))).astype(np.float32)


def sphere_distance(p: np.ndarray, radius: float = RADIUS, centre: np.ndarray = CENTRE) -> np.ndarray:
    return np.abs(np.linalg.norm(p - centre, axis=1) - radius)


TORUS_C = np.array([23.2, 22.9, 15.1])
TORUS_R, TORUS_r = 14.0, 5.5


def torus_signed(p: np.ndarray) -> np.ndarray:
    """Signed distance to the torus (axis z), positive inside; ``p`` (..., 3)."""
    q = p - TORUS_C
    ring = np.sqrt(q[..., 0] ** 2 + q[..., 1] ** 2) - TORUS_R
    return TORUS_r - np.sqrt(ring ** 2 + q[..., 2] ** 2)


def torus_field() -> np.ndarray:
    g = np.moveaxis(np.indices((48, 48, 32), dtype=np.float64), 0, -1)
    return torus_signed(g).astype(np.float32)


def rotation(axis, degrees: float) -> np.ndarray:
    axis = np.asarray(axis, dtype=np.float64) / np.linalg.norm(axis)
    x, y, z = axis
    c, s = math.cos(math.radians(degrees)), math.sin(math.radians(degrees))
    k = np.array([[0, -z, y], [z, 0, -x], [-y, x, 0]])
    return np.eye(3) * c + s * k + (1 - c) * np.outer(axis, axis)


def affine(linear: np.ndarray, translation=(0.0, 0.0, 0.0)) -> np.ndarray:
    a = np.eye(4)
    a[:3, :3] = linear
    a[:3, 3] = translation
    return a


OBLIQUE = affine(rotation((1, 2, 3), 30) @ np.diag([0.9, 1.3, 2.0]), (-20.0, 7.5, 31.0))
MIRRORED = affine(np.diag([-1.0, 1.0, 1.0]) @ rotation((0, 1, 1), 12), (90.0, -126.0, -72.0))


def brain(sub: int = 3) -> tuple[np.ndarray, np.ndarray]:
    """The sample's brain mask, every ``sub``-th voxel (tests stay fast on llvmpipe)."""
    vol = Volume.from_path(sample_path().parent / "brain_mask.nii.gz")
    a = vol.affine.copy()
    a[:3, :3] *= sub
    return np.ascontiguousarray(vol.data[::sub, ::sub, ::sub]), a


def assert_matches_reference(mesh, volume, iso, stride, a=None):
    vertices, normals = mesh.read_back()
    ref_v, ref_n = reference_mesh(volume, iso, stride, a)
    assert vertices.shape == ref_v.shape
    scale = 1.0 if a is None else float(np.abs(a[:3, :3]).sum(axis=1).max())
    np.testing.assert_allclose(vertices, ref_v, rtol=0, atol=2e-4 * scale * max(1, np.abs(ref_v).max() / 50))
    # the GPU stores the normal as a 16-bit octahedral code: compare with the reference's own
    # code decoded (a zero normal, no gradient and a degenerate face, decodes to +z on both)
    np.testing.assert_allclose(normals, decode_normals(encode_normals(ref_n)), rtol=0, atol=2e-4)


def closed_and_oriented(vertices: np.ndarray) -> bool:
    """Every directed edge once and its reverse once: closed, consistently wound (vertices welded
    by exact coordinates: two cells compute a shared edge's vertex bit for bit)."""
    keys = {}
    ids = np.array([keys.setdefault(tuple(v), len(keys)) for v in vertices.tolist()]).reshape(-1, 3)
    directed = {}
    for a, b, c in ids.tolist():
        for e in ((a, b), (b, c), (c, a)):
            directed[e] = directed.get(e, 0) + 1
    return all(n == 1 and directed.get((e[1], e[0])) == 1 for e, n in directed.items())


# -- no GL: table, reference, texel formats ------------------------------------------------------------


def test_table_shape_and_counts():
    table = triangle_table()
    assert table.shape == (256, 16) and max_triangles() == 5
    assert table[0, 0] == 0 and table[255, 0] == 0
    for case in range(1, 255):
        n = int(table[case, 0])
        assert 1 <= n <= 5
        for code in table[case, 1:1 + 3 * n]:
            a, b = edge_corners(int(code))
            assert bin(a ^ b).count("1") == 1  # a cube edge
            assert ((case >> a) & 1) != ((case >> b) & 1)  # that the surface cuts


def test_faces_are_counter_clockwise_from_outside():
    for ring in FACES:
        p = [np.array([c & 1, c >> 1 & 1, c >> 2 & 1], float) for c in ring]
        normal = np.cross(p[1] - p[0], p[2] - p[1])
        assert np.dot(normal, np.mean(p, axis=0) - 0.5) > 0


@pytest.mark.parametrize("case", range(1, 255))
def test_every_case_is_closed_and_oriented(case):
    """Each case's cell inside a background: the welded surface is closed, wound one way."""
    v = np.full((4, 4, 4), -1.0, np.float32)
    for c in range(8):
        v[1 + (c & 1), 1 + (c >> 1 & 1), 1 + (c >> 2 & 1)] = 1.0 if (case >> c) & 1 else -1.0
    vertices, _ = reference_mesh(v, 0.0)
    assert len(vertices) and closed_and_oriented(vertices)


def test_noise_surface_is_watertight():
    """White noise: every case and every ambiguous face next to every other; still no crack."""
    rng = np.random.default_rng(7)
    v = rng.uniform(-1, 1, (14, 13, 12)).astype(np.float32)
    v[[0, -1], :, :] = v[:, [0, -1], :] = v[:, :, [0, -1]] = -1
    vertices, _ = reference_mesh(v, 0.0)
    assert len(vertices) > 3000 and closed_and_oriented(vertices)


def test_block_order_is_a_permutation():
    for cells in [(1, 1, 1), (3, 2, 5), (4, 4, 4)]:
        order = block_order(cells)
        assert sorted(order.tolist()) == list(range(math.prod(cells)))
    assert block_order((3, 2, 1)).tolist() == [0, 1, 3, 4, 2, 5]
    assert cell_grid((9, 9, 9), 4) == (2, 2, 2) and cell_grid((8, 9, 10), 4) == (1, 2, 2)


def test_reference_against_skimage_on_a_sphere():
    skimage = pytest.importorskip("skimage.measure")
    v = sphere_field(40, 15.0, np.array([19.3, 19.6, 19.1]))
    vertices, normals = reference_mesh(v, 0.0)
    sk_v, sk_f, _, _ = skimage.marching_cubes(v, 0.0, method="lorensen")
    assert len(vertices) // 3 == len(sk_f)
    assert triangle_areas(vertices).sum() == pytest.approx(skimage.mesh_surface_area(sk_v, sk_f), rel=1e-3)
    radial = vertices - [19.3, 19.6, 19.1]
    radial /= np.linalg.norm(radial, axis=1, keepdims=True)
    assert np.einsum("ij,ij->i", normals, radial).min() > 0.999  # outward, down the gradient


@pytest.mark.parametrize(("values", "name"), [
    (np.array([0, 1], np.float32), "R8UI"),
    (np.array([0, 255], np.float32), "R8UI"),
    (np.array([0, 256, 1000], np.float32), "R16UI"),
    (np.array([-3, 2.5, 0.125], np.float32), "R16F"),
    (np.array([0.1, 0.7], np.float32), "R32F"),
    (np.array([0, 70000], np.float32), "R32F"),
    (np.array([np.nan, 1], np.float32), "R32F"),
])
def test_texel_format_is_the_smallest_exact_one(values, name):
    assert choose_format(values.reshape(1, 1, -1)).name == name


# -- GL: the shaders ----------------------------------------------------------------------------------


@pytest.mark.gl
def test_sphere_gpu_equals_reference_and_lies_on_the_sphere(gl):
    skimage = pytest.importorskip("skimage.measure")
    v = sphere_field()
    mesh = IsoVolume(gl.ctx, v, np.eye(4)).mesh(0.0)
    assert_matches_reference(mesh, v, 0.0, 1)
    vertices, normals = mesh.read_back()
    d = sphere_distance(vertices)
    sk_v, sk_f, _, _ = skimage.marching_cubes(v, 0.0)
    sk_d = sphere_distance(sk_v.astype(np.float64))
    assert d.mean() < 0.005 and d.max() < 0.02
    assert d.mean() <= sk_d.mean() * 1.05 + 1e-4 and d.max() <= sk_d.max() + 1e-3
    assert mesh.triangle_count == pytest.approx(len(sk_f), rel=0.01)
    radial = (vertices - CENTRE) / np.linalg.norm(vertices - CENTRE, axis=1, keepdims=True)
    assert np.einsum("ij,ij->i", normals, radial).min() > 0.999


@pytest.mark.gl
def test_torus_vertices_lie_on_the_torus(gl):
    skimage = pytest.importorskip("skimage.measure")
    v = torus_field()
    mesh = IsoVolume(gl.ctx, v, np.eye(4)).mesh(0.0)
    assert_matches_reference(mesh, v, 0.0, 1)
    vertices, _ = mesh.read_back()
    d = np.abs(torus_signed(vertices))
    sk_v, sk_f, _, _ = skimage.marching_cubes(v, 0.0)
    sk_d = np.abs(torus_signed(sk_v.astype(np.float64)))
    assert d.mean() < 0.01 and d.max() < 0.05
    assert d.mean() <= sk_d.mean() * 1.05 + 1e-4 and d.max() <= sk_d.max() + 1e-3
    assert mesh.triangle_count == pytest.approx(len(sk_f), rel=0.01)
    true_area = 4 * math.pi ** 2 * TORUS_R * TORUS_r
    assert triangle_areas(vertices).sum() == pytest.approx(true_area, rel=0.01)


@pytest.mark.gl
@pytest.mark.parametrize("stride", [2, 3, 4])
def test_strides_match_reference_and_trade_accuracy(gl, stride):
    v = sphere_field()
    volume = IsoVolume(gl.ctx, v, np.eye(4), keep=3)
    fine = volume.mesh(0.0, 1)
    coarse = volume.mesh(0.0, stride)
    assert_matches_reference(coarse, v, 0.0, stride)
    err_fine = sphere_distance(fine.read_back()[0])
    err = sphere_distance(coarse.read_back()[0])
    assert err.mean() > err_fine.mean() and err.max() < 0.05 * stride ** 2
    assert coarse.triangle_count == pytest.approx(fine.triangle_count / stride ** 2, rel=0.15)


@pytest.mark.gl
def test_brain_mask_against_skimage(gl):
    skimage = pytest.importorskip("skimage.measure")
    v, a = brain(3)
    mesh = IsoVolume(gl.ctx, v, a).mesh(0.5)
    vertices, _ = mesh.read_back()
    for method in ("lewiner", "lorensen"):
        sk_v, sk_f, _, _ = skimage.marching_cubes(v, 0.5, method=method)
        sk_area = skimage.mesh_surface_area(sk_v @ a[:3, :3].T + a[:3, 3], sk_f)
        assert mesh.triangle_count == pytest.approx(len(sk_f), rel=0.02)
        assert triangle_areas(vertices).sum() == pytest.approx(sk_area, rel=0.02)


@pytest.mark.gl
def test_full_size_brain_mask_against_skimage(gl):
    skimage = pytest.importorskip("skimage.measure")
    v, a = brain(1)
    mesh = IsoVolume(gl.ctx, v, a).mesh(0.5)
    vertices, normals = mesh.read_back()
    sk_v, sk_f, _, _ = skimage.marching_cubes(v, 0.5)
    sk_area = skimage.mesh_surface_area(sk_v @ a[:3, :3].T + a[:3, 3], sk_f)
    assert mesh.triangle_count == pytest.approx(len(sk_f), rel=0.01)
    assert triangle_areas(vertices).sum() == pytest.approx(sk_area, rel=0.01)
    assert mesh.counted_triangles == mesh.written_triangles == mesh.triangle_count
    np.testing.assert_allclose(np.linalg.norm(normals, axis=1), 1.0, atol=1e-5)


@pytest.mark.gl
def test_count_pass_equals_output(gl):
    v, a = brain(3)
    mesh = IsoVolume(gl.ctx, v, a).mesh(0.5)
    assert mesh.counted_triangles == mesh.written_triangles == mesh.triangle_count > 10000
    assert VERTEX_BYTES == 16  # position float32 x3 + octahedral normal code uint32
    assert mesh.nbytes == mesh.vbo.size == 48 * mesh.triangle_count  # exactly: no worst case, no slack
    _, normals = mesh.read_back()
    np.testing.assert_allclose(np.linalg.norm(normals, axis=1), 1.0, atol=1e-5)  # no unwritten tail
    assert_matches_reference(mesh, v, 0.5, 1, a)
    assert mesh.active_cells < mesh.triangle_count <= 5 * mesh.active_cells
    assert set(mesh.timings) == {"count", "compact", "bounds", "extract"}


@pytest.mark.gl
def test_bounds_enclose_the_surface_within_a_cell(gl):
    v = sphere_field(32, 9.0, np.array([15.2, 14.1, 16.3]))
    for a, stride in [(np.eye(4), 1), (OBLIQUE, 2)]:
        mesh = IsoVolume(gl.ctx, v, a).mesh(0.0, stride)
        vertices, _ = mesh.read_back()
        lo, hi = mesh.bounds
        cell = stride * np.abs(a[:3, :3]).sum(axis=1)  # a cell's world extent per axis
        assert np.all(lo <= vertices.min(axis=0) + 1e-4) and np.all(hi >= vertices.max(axis=0) - 1e-4)
        assert np.all(vertices.min(axis=0) - lo <= cell) and np.all(hi - vertices.max(axis=0) <= cell)


@pytest.mark.gl
@pytest.mark.parametrize("a", [OBLIQUE, MIRRORED], ids=["oblique", "mirrored"])
def test_oblique_and_mirrored_affines(gl, a):
    v = sphere_field(32, 11.0, np.array([15.2, 14.1, 16.3]))
    mesh = IsoVolume(gl.ctx, v, a).mesh(0.0, 1)
    assert_matches_reference(mesh, v, 0.0, 1, a)
    vertices, normals = mesh.read_back()
    voxel_v, voxel_n = reference_mesh(v, 0.0, 1)
    # the same surface as in voxel space, carried by the affine (order: the mirror swaps two)
    if np.linalg.det(a[:3, :3]) < 0:
        voxel_v = voxel_v.reshape(-1, 3, 3)[:, [0, 2, 1]].reshape(-1, 3)
    np.testing.assert_allclose(vertices, voxel_v @ a[:3, :3].T + a[:3, 3], atol=1e-3)
    world_centre = a[:3, :3] @ [15.2, 14.1, 16.3] + a[:3, 3]
    tri = vertices.reshape(-1, 3, 3)
    face = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    assert np.all(np.einsum("ij,ij->i", face, tri.mean(axis=1) - world_centre) > 0)  # ccw from outside
    radial_dots = np.einsum("ij,ij->i", normals, vertices - world_centre)
    assert np.all(radial_dots > 0)  # normals outward in world space too
    assert voxel_n.shape == normals.shape


@pytest.mark.gl
@pytest.mark.parametrize(("scale", "offset", "iso", "name"), [
    (1.0, 0.0, 0.5, "R8UI"), (40.0, 0.0, 400.0, "R16UI"), (0.5, -4.0, -1.0, "R16F"),
    (0.37, 0.1, 0.5, "R32F")])
def test_each_texel_format_extracts_like_the_reference(gl, scale, offset, iso, name):
    rng = np.random.default_rng(3)
    raw = rng.integers(0, 20, (12, 11, 10)).astype(np.float32)
    v = (raw * scale + offset).astype(np.float32)
    volume = IsoVolume(gl.ctx, v, np.eye(4))
    assert volume.fmt.name == name
    mesh = volume.mesh(iso)
    assert mesh.triangle_count > 100
    assert_matches_reference(mesh, v, iso, 1)
    assert volume.texture_bytes == v.size * volume.fmt.bytes_per_voxel


@pytest.mark.gl
def test_integer_iso_on_integer_data_is_exact(gl):
    """A voxel equal to the iso-value is below it, on the GPU as on the CPU (R8UI, not R8)."""
    v = np.zeros((6, 6, 6), np.float32)
    v[2:4, 2:4, 2:4] = 3
    v[3, 3, 3] = 2
    for iso in (2.0, 3.0):
        mesh = IsoVolume(gl.ctx, v, np.eye(4)).mesh(iso)
        assert mesh.triangle_count == len(reference_mesh(v, iso)[0]) // 3
    assert IsoVolume(gl.ctx, v, np.eye(4)).mesh(3.0).triangle_count == 0


@pytest.mark.gl
def test_cache_hits_when_nothing_changed(gl):
    release_cache(gl.ctx)
    v = sphere_field(24, 8.0, np.array([11.3, 11.6, 11.1]))
    first = extract(gl.ctx, v, np.eye(4), 0.0, 1)
    (volume,) = cached_volumes(gl.ctx)
    assert extract(gl.ctx, v.copy(), np.eye(4), 0.0, 1) is first  # same content: same mesh
    assert volume.extractions == 1
    other_iso = extract(gl.ctx, v, np.eye(4), 1.0, 1)
    other_stride = extract(gl.ctx, v, np.eye(4), 0.0, 2)
    assert volume.extractions == 3 and len({id(first), id(other_iso), id(other_stride)}) == 3
    assert extract(gl.ctx, v, np.eye(4), 0.0, 1) is first and volume.extractions == 3
    v[v > 3] = 5.0  # changed in place: a new volume, a new mesh
    assert extract(gl.ctx, v, np.eye(4), 0.0, 1) is not first and len(cached_volumes(gl.ctx)) == 2
    assert extract(gl.ctx, v, OBLIQUE, 0.0, 1) is not first and len(cached_volumes(gl.ctx)) == 3

    entries = cache_memory(gl.ctx)
    meshes = [e for e in entries if ":mesh(" in e.name]
    assert len(meshes) == 5 and sum(e.bytes for e in meshes) == sum(
        m.nbytes for vol in cached_volumes(gl.ctx) for m in vol.meshes())
    assert not [e for e in entries if e.name.endswith(":volume")]  # textures only during extraction
    assert [vol.texture_bytes for vol in cached_volumes(gl.ctx)] == [v.size * 4] * 3  # float: R32F

    keep = extract(gl.ctx, v, np.eye(4), 0.0, 1)
    trim_cache(gl.ctx, [keep])
    assert [vol.meshes() for vol in cached_volumes(gl.ctx)] == [[keep]]
    assert first.released and not keep.released
    with pytest.raises(RendererError, match="released"):
        first.read_back()
    release_cache(gl.ctx)
    assert keep.released and cached_volumes(gl.ctx) == [] and cache_memory(gl.ctx) == []


@pytest.mark.gl
def test_volume_texture_lives_only_during_an_extraction(gl):
    """The meshes stay cached; the volume texture is uploaded for an extraction and dropped after
    it, so the memory report holds no volume; a hit uploads nothing; a new iso uploads again."""
    release_cache(gl.ctx)
    v = sphere_field(24, 8.0, np.array([11.3, 11.6, 11.1]))
    first = extract(gl.ctx, v, np.eye(4), 0.0, 1)
    (volume,) = cached_volumes(gl.ctx)
    assert volume.uploads == 1 and not volume.holds_texture and first.upload_ms > 0
    names = [e.name for e in cache_memory(gl.ctx)]
    assert not [n for n in names if n.endswith(":volume")] and "isosurface[0]:mesh(iso=0,stride=1)" in names
    again = extract(gl.ctx, v.copy(), np.eye(4), 0.0, 1)
    assert again is first and again.vbo is first.vbo and volume.uploads == 1 and volume.extractions == 1
    other = extract(gl.ctx, v, np.eye(4), 2.0, 1)
    assert volume.uploads == 2 and volume.extractions == 2 and not volume.holds_texture
    assert other.upload_ms > 0 and not first.released
    assert_matches_reference(other, v, 2.0, 1)
    assert other.triangle_count < first.triangle_count  # a smaller sphere
    assert sum(e.bytes for e in cache_memory(gl.ctx) if ":mesh(" in e.name) == first.nbytes + other.nbytes
    # an IsoVolume that keeps its texture (benchmarks) lists it, and uploads once
    kept = IsoVolume(gl.ctx, v, np.eye(4), keep_texture=True)
    kept.mesh(0.0)
    kept.mesh(1.0)
    textures = [e.bytes for e in kept.memory() if e.name.endswith(":volume")]
    assert kept.uploads == 1 and textures == [v.size * 4]
    kept.release()
    assert not kept.holds_texture and kept.memory() == []
    with pytest.raises(RendererError, match="released"):
        kept.mesh(3.0)
    release_cache(gl.ctx)


@pytest.mark.gl
def test_iso_volume_keeps_at_most_keep_meshes(gl):
    volume = IsoVolume(gl.ctx, sphere_field(16, 5.0, np.array([7.3, 7.6, 7.1])), np.eye(4), keep=2)
    a, b = volume.mesh(0.0), volume.mesh(0.5)
    assert volume.mesh(0.0) is a  # touched: b is now the oldest
    c = volume.mesh(1.0)
    assert b.released and not a.released and not c.released and volume.extractions == 3
    volume.release()
    assert a.released and c.released


@pytest.mark.gl
def test_empty_surface_and_bad_arguments(gl):
    v = sphere_field(16, 5.0, np.array([7.3, 7.6, 7.1]))
    volume = IsoVolume(gl.ctx, v, np.eye(4))
    empty = volume.mesh(100.0)
    assert empty.triangle_count == 0 and empty.read_back()[0].shape == (0, 3)
    assert [b.tolist() for b in empty.bounds] == [[0, 0, 0], [0, 0, 0]]
    with pytest.raises(RendererError, match="stride"):
        volume.mesh(0.0, 5)
    with pytest.raises(RendererError, match="finite"):
        volume.mesh(float("nan"))
    with pytest.raises(RendererError, match="3-D"):
        IsoVolume(gl.ctx, v[0], np.eye(4))
    with pytest.raises(RendererError, match="affine"):
        IsoVolume(gl.ctx, v, np.zeros((4, 4)))
    tiny = IsoVolume(gl.ctx, np.ones((1, 5, 5), np.float32), np.eye(4)).mesh(0.5)
    assert tiny.triangle_count == 0


@pytest.mark.gl
def test_gpu_mesh_is_a_mesh_buffer_for_the_renderers(gl):
    mesh = IsoVolume(gl.ctx, sphere_field(16, 5.0, np.array([7.3, 7.6, 7.1])), np.eye(4)).mesh(0.0)
    assert isinstance(mesh, MeshBuffer) and mesh.layout == MESH_LAYOUT == "3f 1u"
    adapted = as_mesh_buffer(mesh)
    assert (adapted.vbo, adapted.vertex_count, adapted.nbytes, adapted.owned) == (
        mesh.vbo, mesh.vertex_count, mesh.nbytes, False)


def test_point_triangle_distance():
    from touchframe.commands.bench.distances import point_triangle_distance

    a, b, c = np.zeros(3), np.array([1.0, 0, 0]), np.array([0, 1.0, 0])
    points = np.array([[0.2, 0.2, 0.5], [2, 0, 0], [-1, -1, 0], [0.5, 0.5, 0], [1, 1, 0]], float)
    np.testing.assert_allclose(point_triangle_distance(points, a, b, c),
                               [0.5, 1.0, math.sqrt(2), 0.0, math.sqrt(0.5)], atol=1e-12)


@pytest.mark.gl
def test_bench_rows(gl):
    from touchframe.commands.bench.isosurface_trade import bench_isosurface, format_table
    from touchframe.commands.bench.phantoms import sphere_case

    rows = bench_isosurface(gl.ctx, [sphere_case(32, 12.0)], strides=(1, 2, 4), repeats=1)
    assert [r["stride"] for r in rows] == [1, 2, 4]
    assert rows[0]["triangles"] > rows[1]["triangles"] > rows[2]["triangles"] > 0
    assert rows[0]["error_mean_mm"] < rows[1]["error_mean_mm"] < rows[2]["error_mean_mm"] < 0.1
    assert all(r["ms_median"] > 0 and set(r["passes"]) == {"count", "compact", "bounds", "extract"}
               for r in rows)
    assert len(format_table(rows).splitlines()) == 4


@pytest.mark.gl
def test_extraction_after_the_bound_framebuffer_was_released(gl):
    """A frame's targets dropped (a resize) while their framebuffer was bound: the extraction
    must not try to re-bind the released one (moderngl keeps a Framebuffer whose ``mglo`` is an
    InvalidObject without ``use``)."""
    fbo = gl.ctx.simple_framebuffer((8, 8))
    fbo.use()
    fbo.release()
    mesh = IsoVolume(gl.ctx, sphere_field(), np.eye(4)).mesh(0.0)
    assert mesh.triangle_count > 100
    mesh.release()
