"""Marching cubes on the CPU (scikit-image) for machines whose GL is a software rasterizer.

Why: on llvmpipe the GPU passes are shaders run by the CPU, several times slower than
scikit-image's marching cubes on the same grid. Where
``GL_RENDERER`` names a software rasterizer (llvmpipe, softpipe, swrast), ``surface_mesh``
extracts with scikit-image and caches the result on disk (``mesh_cache``), so a second launch
reads the mesh instead of extracting it; on a real GPU it stays with the GPU passes
(``extract``). ``TOUCHFRAME_MC`` = ``gpu`` or ``cpu`` overrides the choice (``auto``, the
default, decides by the renderer string).

Same mesh as the GPU's, as near as the library allows: scikit-image's ``lorensen`` method is
the classic case table the shaders use (the same triangle count; the default ``lewiner``
method resolves ambiguous cells its own way), vertices by the same linear
interpolation along the same cell edges, on the same ``volume[::s, ::s, ::s]`` grid; normals
are the GPU's: central differences over one stride at both ends of the vertex's edge,
interpolated, down the gradient, through the inverse-transpose of the affine; triangles wound
counter-clockwise seen from where the normals point, as the GPU's. Only the order of the
triangles and the split of a few ambiguous polygons differ, so pictures agree within the
golden images' tolerance, not bit for bit (``reference.py`` stays the exact twin of the GPU).
"""

from __future__ import annotations

import os
import time

import numpy as np

from renderers.base import RendererError
from renderers.mesh_normal import VERTEX_DTYPE, encode_normals, pack_vertices

SOFTWARE_RENDERERS = ("llvmpipe", "softpipe", "swrast")
MODE_ENV = "TOUCHFRAME_MC"
MODES = ("auto", "gpu", "cpu")
VERSION = 1
"""Part of the disk cache key: bump when the CPU mesh changes."""


def software_rasterizer(renderer: str) -> bool:
    """Whether a ``GL_RENDERER`` string names a software rasterizer."""
    text = renderer.lower()
    return any(name in text for name in SOFTWARE_RENDERERS)


def mode() -> str:
    """``TOUCHFRAME_MC`` (``auto`` when unset); anything else is a one-line error."""
    value = os.environ.get(MODE_ENV, "auto").strip().lower() or "auto"
    if value not in MODES:
        raise RendererError(f"{MODE_ENV} must be one of {', '.join(MODES)}, got {value!r}")
    return value


def use_cpu(renderer: str) -> bool:
    """Extract on the CPU: forced by ``TOUCHFRAME_MC=cpu``, or ``auto`` on a software rasterizer."""
    chosen = mode()
    return chosen == "cpu" or (chosen == "auto" and software_rasterizer(renderer))


def _gradient(data: np.ndarray, p: np.ndarray, s: int) -> np.ndarray:
    """Central differences over one stride, clamped at the grid's edge (as the shader)."""
    hi = np.asarray(data.shape) - 1
    out = np.empty(p.shape, dtype=np.float64)
    for axis in range(3):
        up, down = p.copy(), p.copy()
        up[:, axis] = np.minimum(p[:, axis] + s, hi[axis])
        down[:, axis] = np.maximum(p[:, axis] - s, 0)
        out[:, axis] = (data[up[:, 0], up[:, 1], up[:, 2]].astype(np.float64)
                        - data[down[:, 0], down[:, 1], down[:, 2]])
    return out


def _indexed(volume: np.ndarray, affine: np.ndarray, iso: float, stride: int
             ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(world vertices (V, 3), unnormalised normals (V, 3), wound triangles (T, 3) int64)."""
    from skimage.measure import marching_cubes

    data = np.asarray(volume, dtype=np.float32)
    s = int(stride)
    level = float(np.float32(iso))
    sub = np.ascontiguousarray(data[::s, ::s, ::s])
    if min(sub.shape) < 2 or not (sub.min() <= level < sub.max()):
        return np.zeros((0, 3)), np.zeros((0, 3)), np.zeros((0, 3), np.int64)
    # scikit-image puts a vertex where the value crosses ``level``; the GPU's ``> iso`` and its
    # ``level``-crossing are the same cut for values that are not exactly ``level``
    verts, faces, _, _ = marching_cubes(sub, level, method="lorensen", allow_degenerate=True)
    p = verts.astype(np.float64)
    base = np.floor(p).astype(np.int64)
    frac = p - base
    axis = np.argmax(frac, axis=1)
    w = frac[np.arange(len(p)), axis]
    pa = base * s
    pb = pa.copy()
    pb[np.arange(len(p)), axis] += s
    pb = np.minimum(pb, np.asarray(data.shape) - 1)
    grads = _gradient(data, pa, s) * (1 - w)[:, None] + _gradient(data, pb, s) * w[:, None]
    a = np.asarray(affine, dtype=np.float64)
    world = (p * s) @ a[:3, :3].T + a[:3, 3]
    normals = -(grads @ np.linalg.inv(a[:3, :3]))  # (A^-T g) as rows
    tri = _wound(world, normals, faces.astype(np.int64))
    return world, normals, tri


def _wound(world: np.ndarray, normals: np.ndarray, tri: np.ndarray) -> np.ndarray:
    """``tri`` with each triangle counter-clockwise seen from where its vertex normals point."""
    wt = world[tri]
    face = np.cross(wt[:, 1] - wt[:, 0], wt[:, 2] - wt[:, 0])
    flip = np.einsum("ij,ij->i", face, normals[tri].sum(axis=1)) < 0
    tri[flip] = tri[flip][:, [0, 2, 1]]
    return tri


def _unit(normals: np.ndarray) -> np.ndarray:
    length = np.linalg.norm(normals, axis=1, keepdims=True)
    return np.divide(normals, length, out=np.zeros_like(normals), where=length > 0)


def cpu_mesh(volume: np.ndarray, affine: np.ndarray, iso: float, stride: int = 1
             ) -> tuple[np.ndarray, np.ndarray]:
    """Triangle soup ``(vertices, normals)`` (3T, 3) float64 in world mm, as ``reference_mesh``."""
    world, normals, tri = _indexed(volume, affine, iso, stride)
    soup_v, soup_n = world[tri.ravel()], normals[tri.ravel()]
    face = np.repeat(np.cross(soup_v[1::3] - soup_v[0::3], soup_v[2::3] - soup_v[0::3]), 3, axis=0)
    flat = np.einsum("ij,ij->i", soup_n, soup_n) < 1e-20
    soup_n[flat] = face[flat]
    return soup_v, _unit(soup_n)


def cpu_mesh_bytes(volume: np.ndarray, affine: np.ndarray, iso: float, stride: int = 1
                   ) -> tuple[bytes, int, tuple[np.ndarray, np.ndarray], float]:
    """(vbo bytes in ``MESH_LAYOUT``, vertex count, (lo, hi) world bounds, ms) of ``cpu_mesh``.

    Packed per vertex and then gathered per triangle corner (6x fewer normals to encode than
    packing the soup); a vertex with no gradient takes its triangle's face normal, as the GPU."""
    start = time.perf_counter()
    world, normals, tri = _indexed(volume, affine, iso, stride)
    if not len(tri):
        return b"", 0, (np.zeros(3), np.zeros(3)), 1e3 * (time.perf_counter() - start)
    records = np.frombuffer(pack_vertices(world, normals), VERTEX_DTYPE)
    soup = records[tri.ravel()]
    flat = np.flatnonzero(np.einsum("ij,ij->i", normals, normals)[tri.ravel()] < 1e-20)
    if flat.size:
        t = flat // 3
        wt = world[tri[t]]
        soup["normal"][flat] = encode_normals(np.cross(wt[:, 1] - wt[:, 0], wt[:, 2] - wt[:, 0]))
    bounds = (world.min(axis=0), world.max(axis=0))
    return soup.tobytes(), len(soup), bounds, 1e3 * (time.perf_counter() - start)
