"""Files in the formats researchers bring, written with nibabel for the data-file tests
(tests/test_data_surfaces.py, tests/test_scene_files.py, tests/test_scene_render.py).

Small on purpose (a 48^3 grid of 4 mm voxels, spheres of ~2000 triangles), so a test writes
and renders them in well under a second. The subject imitates FreeSurfer's layout and
conventions: ``mri/T1.mgz`` (uint8, the conformed LIA orientation), ``mri/aseg.mgz`` (int32,
FreeSurferColorLUT numbers), ``surf/lh.pial`` / ``surf/rh.pial`` (FreeSurfer geometry in
tkregister space, with the volume-info footer whose ``cras`` moves them to scanner RAS).
"""

from __future__ import annotations

from pathlib import Path

import nibabel as nib
import numpy as np
from nibabel.streamlines import TckFile, TrkFile
from nibabel.streamlines import Tractogram as NibTractogram
from nibabel.testing import data_path as NIBABEL_DATA
from skimage.measure import marching_cubes

N = 48
VOXEL = 4.0
CRAS = np.array([2.0, -18.0, 12.0])
"""The subject's centre in scanner RAS (FreeSurfer's c_ras): surfaces are stored relative to it."""
NIBABEL_DATA = Path(NIBABEL_DATA)
NIBABEL_GIFTI = Path(nib.__file__).parent / "gifti" / "tests" / "data"


def conformed_affine() -> np.ndarray:
    """FreeSurfer's conformed vox2ras (LIA: i -> left, j -> inferior, k -> anterior), centred on CRAS."""
    rot = np.array([[-VOXEL, 0, 0], [0, 0, VOXEL], [0, -VOXEL, 0]], np.float64)
    affine = np.eye(4)
    affine[:3, :3] = rot
    affine[:3, 3] = CRAS - rot @ np.full(3, N / 2.0)
    return affine


def world_grid(affine: np.ndarray) -> np.ndarray:
    ijk = np.stack(np.meshgrid(*(np.arange(N),) * 3, indexing="ij"), axis=-1).reshape(-1, 3)
    return nib.affines.apply_affine(affine, ijk).reshape(N, N, N, 3)


def hemisphere_distance(xyz: np.ndarray, side: float) -> np.ndarray:
    """Distance from the centre of one "hemisphere" ball (side -1 left, +1 right), scaled."""
    centre = CRAS + np.array([side * 28.0, 0.0, 0.0])
    d = (xyz - centre) / np.array([32.0, 60.0, 48.0])
    return np.linalg.norm(d, axis=-1)


def write_subject(root: Path) -> Path:
    """A FreeSurfer-like subject folder (mri/T1.mgz, mri/aseg.mgz, surf/lh.pial, surf/rh.pial)."""
    (root / "mri").mkdir(parents=True)
    (root / "surf").mkdir()
    affine = conformed_affine()
    xyz = world_grid(affine)
    left, right = hemisphere_distance(xyz, -1.0), hemisphere_distance(xyz, 1.0)
    inside = np.minimum(left, right)
    head = np.linalg.norm((xyz - CRAS) / np.array([78.0, 88.0, 80.0]), axis=-1)
    t1 = np.where(inside < 1.0, 110.0, np.where(head < 1.0, 30.0, 0.0))
    t1 += np.random.default_rng(0).normal(0, 3, t1.shape) * (head < 1.0)
    nib.save(nib.MGHImage(np.clip(t1, 0, 255).astype(np.uint8), affine), root / "mri" / "T1.mgz")
    is_left = left < right
    aseg = np.zeros((N, N, N), np.int32)
    aseg[(inside < 1.0) & is_left] = 3  # cortex shell
    aseg[(inside < 1.0) & ~is_left] = 42
    aseg[(inside < 0.8) & is_left] = 2  # white matter
    aseg[(inside < 0.8) & ~is_left] = 41
    aseg[(inside < 0.3) & is_left] = 4  # lateral ventricles
    aseg[(inside < 0.3) & ~is_left] = 43
    nib.save(nib.MGHImage(aseg, affine), root / "mri" / "aseg.mgz")
    for name, side in (("lh.pial", -1.0), ("rh.pial", 1.0)):
        vertices, faces = ball_mesh(side)
        write_freesurfer_surface(root / "surf" / name, vertices - CRAS, faces, CRAS)
    return root


def ball_mesh(side: float, step: float = 4.0) -> tuple[np.ndarray, np.ndarray]:
    """An indexed triangle mesh (scanner RAS) of one hemisphere ball's surface."""
    grid = np.arange(-140.0, 140.0 + step, step)
    xyz = np.stack(np.meshgrid(grid, grid, grid, indexing="ij"), axis=-1) + CRAS
    verts, faces, _, _ = marching_cubes(hemisphere_distance(xyz, side), 1.0, spacing=(step,) * 3)
    return verts + grid[0] + CRAS, faces.astype(np.int32)


def write_freesurfer_surface(path: Path, tkr_vertices: np.ndarray, faces: np.ndarray,
                             cras: np.ndarray | None) -> None:
    """FreeSurfer geometry as mris_convert writes it (the footer only when ``cras`` is given)."""
    info = None
    if cras is not None:
        info = {"head": np.array([2, 0, 20], np.int32), "valid": "1  # volume info valid",
                "filename": "../mri/filled-pretess255.mgz", "volume": np.array([N, N, N]),
                "voxelsize": np.full(3, VOXEL), "xras": np.array([-1.0, 0, 0]),
                "yras": np.array([0, 0, -1.0]), "zras": np.array([0, 1.0, 0]),
                "cras": np.asarray(cras, np.float64)}
    nib.freesurfer.write_geometry(str(path), np.asarray(tkr_vertices, np.float64), faces,
                                  volume_info=info or {})


def write_gifti_surface(path: Path, vertices: np.ndarray, faces: np.ndarray,
                        meta: dict[str, str] | None = None) -> None:
    points = nib.gifti.GiftiDataArray(np.asarray(vertices, np.float32), intent="NIFTI_INTENT_POINTSET",
                                      meta=nib.gifti.GiftiMetaData(meta or {}))
    triangles = nib.gifti.GiftiDataArray(np.asarray(faces, np.int32), intent="NIFTI_INTENT_TRIANGLE")
    nib.save(nib.GiftiImage(darrays=[points, triangles]), path)


def write_fibers(path: Path, lines: list[np.ndarray], reference: Path | None = None) -> Path:
    """A .tck or .trk of ``lines`` (RAS+ mm); a .trk takes its header from ``reference``."""
    tractogram = NibTractogram([np.asarray(line, np.float32) for line in lines], affine_to_rasmm=np.eye(4))
    if path.suffix == ".trk":
        header = nib.streamlines.trk.TrkFile.create_empty_header()
        if reference is not None:
            image = nib.load(reference)
            header[nib.streamlines.Field.VOXEL_TO_RASMM] = image.affine
            header[nib.streamlines.Field.DIMENSIONS] = image.shape[:3]
            header[nib.streamlines.Field.VOXEL_SIZES] = image.header.get_zooms()[:3]
            header[nib.streamlines.Field.VOXEL_ORDER] = "".join(nib.aff2axcodes(image.affine))
        TrkFile(tractogram, header).save(path)
    else:
        TckFile(tractogram).save(path)
    return path


def bundle(n: int = 12, side: float = -1.0) -> list[np.ndarray]:
    """A fan of curved streamlines inside one hemisphere ball (RAS+ mm)."""
    t = np.linspace(-1.0, 1.0, 20)[:, None]
    centre = CRAS + np.array([side * 28.0, 0.0, 0.0])
    return [centre + np.hstack([np.full_like(t, 4.0 * (i - n / 2) / n), 40.0 * t, 20.0 * (1 - t ** 2) - 10])
            for i in range(n)]
