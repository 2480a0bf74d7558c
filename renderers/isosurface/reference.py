"""Marching cubes on the CPU with the GPU's table and arithmetic: the reference the tests hold
the shaders to, vertex for vertex and in the same order.

Why a second implementation: scikit-image's marching cubes triangulates ambiguous cases its
own way and welds vertices, so it can only bound the GPU's result (counts and areas within a
few per cent, vertex distances); this one must match it exactly, which pins down the cell
order, the case bits, the winding, the stride and the normals. Vectorised numpy, fine for
test-sized volumes and for the sample.
"""

from __future__ import annotations

import numpy as np

from renderers.isosurface.tables import CORNER_OFFSETS, triangle_table


def cell_grid(shape: tuple[int, int, int], stride: int) -> tuple[int, int, int]:
    """Cells per axis at ``stride``: corners at 0, s, 2s, ... up to the last voxel (a remainder
    thinner than one stride is dropped, as with ``volume[::s, ::s, ::s]``)."""
    return tuple(max((n - 1) // stride, 0) for n in shape)  # type: ignore[return-value]


def block_order(cells: tuple[int, int, int]) -> np.ndarray:
    """Linear cell indices (x fastest) in the order the GPU's full-grid passes meet them:
    blocks of 2x2x2 cells, blocks x fastest, cells within a block x fastest."""
    nx, ny, nz = cells
    bx, by, bz = (nx + 1) // 2, (ny + 1) // 2, (nz + 1) // 2
    ids = np.full((2 * bx, 2 * by, 2 * bz), -1, dtype=np.int64)
    ids[:nx, :ny, :nz] = np.arange(nx * ny * nz, dtype=np.int64).reshape((nx, ny, nz), order="F")
    ordered = ids.reshape(bx, 2, by, 2, bz, 2).transpose(4, 2, 0, 5, 3, 1).ravel()
    return ordered[ordered >= 0]


def reference_mesh(volume: np.ndarray, iso: float, stride: int = 1,
                   affine: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Triangle soup ``(vertices, normals)``, each (3T, 3) float64: world mm through ``affine``
    (voxel indices when None), unit normals pointing down the gradient; the GPU's order."""
    data = np.asarray(volume, dtype=np.float32)
    level = np.float32(iso)
    s = int(stride)
    table = triangle_table()
    nx, ny, nz = cell_grid(data.shape, s)
    if min(nx, ny, nz) < 1:
        return np.zeros((0, 3)), np.zeros((0, 3))
    sub = data[::s, ::s, ::s][: nx + 1, : ny + 1, : nz + 1]
    case = np.zeros((nx, ny, nz), dtype=np.int64)
    for c, (dx, dy, dz) in enumerate(CORNER_OFFSETS):
        case |= (sub[dx:dx + nx, dy:dy + ny, dz:dz + nz] > level).astype(np.int64) << c
    order = block_order((nx, ny, nz))
    case = case.ravel(order="F")  # linear cell index, x fastest
    counts = table[case, 0].astype(np.int64)
    active = order[counts[order] > 0]  # the compaction pass's order
    per_cell = counts[active]
    cells = np.repeat(active, per_cell)
    first = np.repeat(np.cumsum(per_cell) - per_cell, per_cell)
    tri_in_cell = np.arange(len(cells)) - first
    cols = 1 + 3 * tri_in_cell[:, None] + np.arange(3)[None, :]
    codes = table[case[cells][:, None], cols].astype(np.int64)  # (T, 3)
    mirror = affine is not None and np.linalg.det(np.asarray(affine, dtype=np.float64)[:3, :3]) < 0
    if mirror:
        codes = codes[:, [0, 2, 1]]
    codes = codes.ravel()
    cells = np.repeat(cells, 3)
    ijk = np.stack([cells % nx, (cells // nx) % ny, cells // (nx * ny)], axis=1) * s
    pa = ijk + CORNER_OFFSETS[codes & 7] * s
    pb = ijk + CORNER_OFFSETS[codes >> 3] * s
    va = data[pa[:, 0], pa[:, 1], pa[:, 2]].astype(np.float64)
    vb = data[pb[:, 0], pb[:, 1], pb[:, 2]].astype(np.float64)
    w = ((float(level) - va) / (vb - va))[:, None]
    points = pa + w * (pb - pa)
    grads = _gradient(data, pa, s) * (1 - w) + _gradient(data, pb, s) * w
    if affine is None:
        world, normal_matrix = points, np.eye(3)
    else:
        a = np.asarray(affine, dtype=np.float64)
        world = points @ a[:3, :3].T + a[:3, 3]
        normal_matrix = np.linalg.inv(a[:3, :3]).T
    normals = -(grads @ normal_matrix.T)
    tri = world.reshape(-1, 3, 3)
    face = np.repeat(np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]), 3, axis=0)
    flat = np.einsum("ij,ij->i", normals, normals) < 1e-20
    normals[flat] = face[flat]
    length = np.linalg.norm(normals, axis=1, keepdims=True)
    normals = np.divide(normals, length, out=np.zeros_like(normals), where=length > 0)
    return world, normals


def _gradient(data: np.ndarray, p: np.ndarray, s: int) -> np.ndarray:
    """Central differences over one stride, clamped at the grid's edge (as the shader)."""
    hi = np.asarray(data.shape) - 1
    out = np.empty(p.shape, dtype=np.float64)
    for axis in range(3):
        step = np.zeros(3, dtype=np.int64)
        step[axis] = s
        up = np.clip(p + step, 0, hi)
        down = np.clip(p - step, 0, hi)
        out[:, axis] = (data[up[:, 0], up[:, 1], up[:, 2]].astype(np.float64)
                        - data[down[:, 0], down[:, 1], down[:, 2]])
    return out


def triangle_areas(vertices: np.ndarray) -> np.ndarray:
    """Area of each triangle of a soup (3T, 3) -> (T,)."""
    tri = np.asarray(vertices, dtype=np.float64).reshape(-1, 3, 3)
    return 0.5 * np.linalg.norm(np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]), axis=1)
