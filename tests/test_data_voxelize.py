"""Closed surfaces as a voxel mask (``touchframe.data.voxelize``): the slice volume of a scene
of surfaces and no volume. Checked against an exact sphere and nilearn's fsaverage5 pials."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from data_files import ball_mesh
from skimage.measure import marching_cubes

from touchframe.data.mesh_files import SurfaceFile
from touchframe.data.voxelize import surfaces_mask


def _sphere(radius: float, step: float = 2.0) -> tuple[np.ndarray, np.ndarray]:
    grid = np.arange(-radius - 3 * step, radius + 3 * step + step, step)
    x, y, z = np.meshgrid(grid, grid, grid, indexing="ij")
    verts, faces, _, _ = marching_cubes(np.sqrt(x**2 + y**2 + z**2), radius, spacing=(step,) * 3)
    return verts + grid[0] + np.array([40.0, -20.0, 10.0]), faces


def _world_voxels(mask: np.ndarray, affine: np.ndarray) -> np.ndarray:
    return np.argwhere(mask) @ affine[:3, :3].T + affine[:3, 3]


def test_a_sphere_fills_to_its_volume():
    mask, affine = surfaces_mask([_sphere(30.0)])
    h = affine[0, 0]
    volume = mask.sum() * h**3  # the shell's voxels count as inside: up to a voxel too big
    assert 4 / 3 * np.pi * (30.0 - 0.5 * h) ** 3 < volume < 4 / 3 * np.pi * (30.0 + h) ** 3
    distance = np.linalg.norm(_world_voxels(mask, affine) - [40.0, -20.0, 10.0], axis=1)
    assert distance.max() < 30.0 + 1.5 * h  # nothing outside the shell (but the voxel it cuts)


def test_two_touching_balls_and_fsaverage5_pials():
    """Both hemispheres at once; every voxel is within two voxels of inside the meshes' box, and
    the mask holds the mesh vertices' neighbourhoods (the inked outline meets the meshes)."""
    meshes = [ball_mesh(-1.0), ball_mesh(1.0)]
    mask, affine = surfaces_mask(meshes)
    assert mask[tuple(np.array(mask.shape) // 2)]  # the midline between them is inside
    nilearn = pytest.importorskip("nilearn")
    folder = Path(nilearn.__file__).parent / "datasets" / "data" / "fsaverage5"
    pials = [SurfaceFile.from_path(folder / f"pial_{side}.gii.gz") for side in ("left", "right")]
    mask, affine = surfaces_mask([(s.vertices, s.faces) for s in pials])
    h = affine[0, 0]
    assert 1.0 <= h < 1.2  # the grid's at most 160 voxels a side
    ijk = np.rint((np.concatenate([s.vertices for s in pials]) - affine[:3, 3]) / h).astype(int)
    near = np.zeros(len(ijk), bool)
    for offset in np.argwhere(np.ones((3, 3, 3))) - 1:  # a vertex has an inside voxel next to it
        k = np.clip(ijk + offset, 0, np.array(mask.shape) - 1)
        near |= mask[k[:, 0], k[:, 1], k[:, 2]]
    assert near.mean() > 0.97
