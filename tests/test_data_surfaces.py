"""Surface files (``touchframe.data.mesh_files``) against nibabel's own reading: nibabel's and
nilearn's packaged GIfTI surfaces, FreeSurfer geometry written from them (with and without the
c_ras footer), and one-line errors."""

from __future__ import annotations

from pathlib import Path

import nibabel as nib
import numpy as np
import pytest
from data_files import NIBABEL_GIFTI, write_freesurfer_surface, write_gifti_surface

from touchframe.data.errors import DataError
from touchframe.data.mesh_files import SurfaceFile

nilearn = pytest.importorskip("nilearn")
FSAVERAGE5 = Path(nilearn.__file__).parent / "datasets" / "data" / "fsaverage5"


def _nibabel_mesh(path: Path) -> tuple[np.ndarray, np.ndarray]:
    coords, faces = nib.load(path).agg_data(("pointset", "triangle"))
    return np.asarray(coords, np.float64), np.asarray(faces)


@pytest.mark.parametrize("name", ["pial_left.gii.gz", "white_right.gii.gz", "infl_left.gii.gz"])
def test_nilearn_fsaverage5_gifti_matches_nibabel(name):
    path = FSAVERAGE5 / name
    surface = SurfaceFile.from_path(path)
    coords, faces = _nibabel_mesh(path)
    assert surface.format == "GIfTI" and surface.warnings == []
    assert np.array_equal(surface.vertices, coords) and np.array_equal(surface.faces, faces)
    assert (len(surface.vertices), len(surface.faces)) == (10242, 20480)  # fsaverage5: ico5
    lo, hi = coords.min(axis=0), coords.max(axis=0)
    assert surface.world_bounds() == tuple((float(a), float(b)) for a, b in zip(lo, hi, strict=True))
    corners, normals = surface.corners
    assert corners.shape == normals.shape == (3 * 20480, 3)
    assert np.allclose(np.linalg.norm(normals, axis=1), 1.0)
    # every corner is a vertex of its triangle, in the file's order (or all reversed)
    first = corners[0::3]
    assert np.array_equal(first, coords[faces[:, 0]]) or np.array_equal(first, coords[faces[:, 2]])


def test_nibabel_gifti_cube_normals_point_out():
    """nibabel's external.gii (a cube, its data in external.dat) read with its triangles."""
    path = NIBABEL_GIFTI / "external.gii"
    surface = SurfaceFile.from_path(path)
    coords, faces = _nibabel_mesh(path)
    assert np.array_equal(surface.vertices, coords) and np.array_equal(surface.faces, faces)
    corners, normals = surface.corners
    outward = np.einsum("ij,ij->i", corners - coords.mean(axis=0), normals)
    assert np.all(outward > 0)


def test_inward_wound_mesh_is_turned_outward(tmp_path):
    """A closed mesh with its triangles wound inward gets the same outward normals."""
    coords, faces = _nibabel_mesh(NIBABEL_GIFTI / "external.gii")
    write_gifti_surface(tmp_path / "in.gii", coords, faces[:, ::-1])
    write_gifti_surface(tmp_path / "out.gii", coords, faces)
    a, b = (SurfaceFile.from_path(tmp_path / n).corners for n in ("in.gii", "out.gii"))
    centre = coords.mean(axis=0)
    for corners, normals in (a, b):
        assert np.all(np.einsum("ij,ij->i", corners - centre, normals) > 0)


def test_freesurfer_geometry_written_from_a_gifti_lands_in_scanner_ras(tmp_path):
    """lh.pial as FreeSurfer writes it: tkregister vertices + the volume-info footer's c_ras."""
    coords, faces = _nibabel_mesh(FSAVERAGE5 / "pial_left.gii.gz")
    cras = np.array([1.5, -20.25, 8.0])
    write_freesurfer_surface(tmp_path / "lh.pial", coords, faces, cras)
    surface = SurfaceFile.from_path(tmp_path / "lh.pial")
    read, read_faces = nib.freesurfer.read_geometry(str(tmp_path / "lh.pial"))[:2]
    assert surface.format == "FreeSurfer" and surface.warnings == []
    assert np.array_equal(surface.faces, read_faces)
    assert np.allclose(surface.vertices, read + cras) and np.allclose(surface.offset, cras)
    # recognized by its magic number, whatever the name; no footer: taken as it is, one warning
    write_freesurfer_surface(tmp_path / "surface.bin", coords, faces, None)
    plain = SurfaceFile.from_path(tmp_path / "surface.bin")
    assert np.allclose(plain.vertices, coords, atol=1e-4)
    assert len(plain.warnings) == 1 and "no volume info (c_ras)" in plain.warnings[0]


def test_gifti_volgeom_metadata_moves_to_scanner_ras(tmp_path):
    """mris_convert's GIfTI keeps c_ras as VolGeomC_R/A/S metadata; we add it like the footer."""
    coords, faces = _nibabel_mesh(NIBABEL_GIFTI / "external.gii")
    write_gifti_surface(tmp_path / "lh.pial.surf.gii", coords, faces,
                        {"VolGeomC_R": "10.0", "VolGeomC_A": "-5.5", "VolGeomC_S": "2.0"})
    surface = SurfaceFile.from_path(tmp_path / "lh.pial.surf.gii")
    assert np.allclose(surface.vertices, coords + np.array([10.0, -5.5, 2.0]))


def test_bad_surface_files_are_one_line(tmp_path):
    coords, faces = _nibabel_mesh(FSAVERAGE5 / "pial_left.gii.gz")
    write_freesurfer_surface(tmp_path / "lh.white", coords, faces, np.zeros(3))
    blob = (tmp_path / "lh.white").read_bytes()
    (tmp_path / "lh.trunc").write_bytes(blob[: len(blob) // 3])
    (tmp_path / "garbage.gii").write_text("<GIFTI>not xml")
    cases = {
        tmp_path / "missing.gii": "no such file",
        NIBABEL_GIFTI / "rh.shape.curv.gii": "no pointset and triangle arrays",
        tmp_path / "lh.trunc": "cannot read as a FreeSurfer surface",
        tmp_path / "garbage.gii": "cannot read as a GIfTI surface",
    }
    for path, expected in cases.items():
        with pytest.raises(DataError) as info:
            SurfaceFile.from_path(path).corners  # noqa: B018 - reading is the point
        message = str(info.value)
        assert message.startswith(f"{path}: ") and expected in message and "\n" not in message, message
