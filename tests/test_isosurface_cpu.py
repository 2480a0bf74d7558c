"""CPU marching cubes for software rasterizers (renderers.isosurface.cpu) and the mesh cache on
disk (mesh_cache): the GPU's vertices, normals and winding; a second launch reads the file."""

from __future__ import annotations

import numpy as np
import pytest
from render_rig import gl_context

from renderers.base import RendererError
from renderers.isosurface import cpu, mesh_cache, release_cache, surface_mesh
from renderers.isosurface.reference import reference_mesh, triangle_areas

gl = pytest.fixture(scope="module", name="gl")(gl_context)


def _ball(n: int = 24) -> np.ndarray:
    g = np.mgrid[:n, :n, :n].astype(np.float32) - (n - 1) / 2
    r = np.sqrt((g ** 2).sum(axis=0))
    return np.clip(8.0 - r, 0.0, None) + 0.2 * np.sin(g[0])  # a bumpy ball, values 0..8


AFFINES = {"plain": np.diag([2.0, 2.0, 2.0, 1.0]),
           "mirrored": np.array([[-1.5, 0, 0, 10], [0, 1.0, 0.2, -3], [0, 0, 2.0, 4], [0, 0, 0, 1.0]])}


def test_software_rasterizers_are_named_and_the_mode_is_checked(monkeypatch):
    assert cpu.software_rasterizer("llvmpipe (LLVM 15.0.7, 256 bits)")
    assert cpu.software_rasterizer("Mesa softpipe") and not cpu.software_rasterizer("NVIDIA H100/PCIe")
    monkeypatch.setenv(cpu.MODE_ENV, "cpu")
    assert cpu.use_cpu("NVIDIA H100/PCIe")
    monkeypatch.setenv(cpu.MODE_ENV, "gpu")
    assert not cpu.use_cpu("llvmpipe")
    monkeypatch.setenv(cpu.MODE_ENV, "auto")
    assert cpu.use_cpu("llvmpipe") and not cpu.use_cpu("AMD Radeon")
    monkeypatch.setenv(cpu.MODE_ENV, "fast")
    with pytest.raises(RendererError, match="TOUCHFRAME_MC must be one of"):
        cpu.use_cpu("llvmpipe")


@pytest.mark.parametrize("affine", AFFINES.values(), ids=AFFINES.keys())
@pytest.mark.parametrize("stride", [1, 2])
def test_cpu_mesh_has_the_gpu_reference_vertices_normals_and_winding(affine, stride):
    volume = _ball()
    v, n = cpu.cpu_mesh(volume, affine, 3.0, stride)
    rv, rn = reference_mesh(volume, 3.0, stride, affine)
    assert len(v) == len(rv) > 0  # the classic case table: same triangle count
    from scipy.spatial import cKDTree

    # the same vertices (edge crossings; scikit-image interpolates in float32)
    far, nearest = cKDTree(rv).query(v)
    back, _ = cKDTree(v).query(rv)
    assert far.max() < 1e-4 and back.max() < 1e-4
    assert abs(triangle_areas(v).sum() / triangle_areas(rv).sum() - 1) < 0.01
    assert np.einsum("ij,ij->i", n, rn[nearest]).min() > 0.999  # the GPU's gradient normals
    face = np.cross(v[1::3] - v[0::3], v[2::3] - v[0::3])
    assert (np.einsum("ij,ij->i", face, n[0::3] + n[1::3] + n[2::3]) > 0).all()  # CCW seen from outside


def test_nothing_at_the_iso_value_is_an_empty_mesh():
    data, count, _, _ = cpu.cpu_mesh_bytes(np.zeros((5, 5, 5), np.float32), np.eye(4), 0.5)
    assert (data, count) == (b"", 0)


@pytest.mark.gl
def test_surface_mesh_extracts_on_the_cpu_then_reads_the_disk_cache(gl, monkeypatch, tmp_path):
    monkeypatch.setenv(cpu.MODE_ENV, "cpu")
    monkeypatch.setenv(mesh_cache.ENV, str(tmp_path.parent / f"{tmp_path.name}-root"))
    tmp_path = mesh_cache.cache_dir()  # meshes/ under the root
    volume, affine = _ball(), AFFINES["mirrored"]
    release_cache(gl.ctx)
    first = surface_mesh(gl.ctx, volume, affine, 3.0, 1)
    assert "cpu_extract" in first.timings and "scikit-image" in first.memory_entry("m").why
    files = list(tmp_path.glob("*.mesh"))
    assert len(files) == 1
    assert surface_mesh(gl.ctx, volume, affine, 3.0, 1) is first  # in memory on the context
    v, n = first.read_back()
    cv, cn = cpu.cpu_mesh(volume, affine, 3.0, 1)
    assert np.allclose(v, cv, atol=1e-4) and np.einsum("ij,ij->i", n, cn).min() > 0.999
    release_cache(gl.ctx)  # a second launch: nothing in memory, the file on disk
    second = surface_mesh(gl.ctx, volume.copy(), affine, 3.0, 1)
    assert "disk_cache" in second.timings and second.vertex_count == first.vertex_count
    assert np.array_equal(second.read_back()[0], v)
    other = surface_mesh(gl.ctx, volume, affine, 4.0, 1)  # another iso: another key
    assert "cpu_extract" in other.timings and len(list(tmp_path.glob("*.mesh"))) == 2
    files[0].write_bytes(b"TFMESH01 truncated")  # a broken file is ignored and rewritten
    release_cache(gl.ctx)
    again = surface_mesh(gl.ctx, volume, affine, 3.0, 1)
    assert "cpu_extract" in again.timings and mesh_cache.read(files[0].stem) is not None
    assert not list(tmp_path.glob("*.tmp")) and not list(tmp_path.glob(".*"))
    release_cache(gl.ctx)


@pytest.mark.gl
def test_surface_mesh_on_the_gpu_when_asked(gl, monkeypatch, tmp_path):
    monkeypatch.setenv(cpu.MODE_ENV, "gpu")
    monkeypatch.setenv(mesh_cache.ENV, str(tmp_path))
    mesh = surface_mesh(gl.ctx, _ball(), AFFINES["plain"], 3.0, 2)
    assert "count" in mesh.timings and "transform feedback" in mesh.memory_entry("m").why
    assert not mesh_cache.cache_dir().exists() or not list(mesh_cache.cache_dir().iterdir())
    release_cache(gl.ctx)


def test_cache_dir_follows_xdg(monkeypatch, tmp_path):
    monkeypatch.delenv(mesh_cache.ENV, raising=False)
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    assert mesh_cache.cache_dir() == tmp_path / "touchframe" / "meshes"
    monkeypatch.setenv(mesh_cache.ENV, str(tmp_path / "x"))  # the one root: meshes/ under it
    assert mesh_cache.cache_dir() == tmp_path / "x" / "meshes"
