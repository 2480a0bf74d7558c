"""Surface meshes from files: FreeSurfer geometry (``lh.pial``, ``rh.white``…) and GIfTI.

A surface is drawn as it is: its triangles, no marching cubes, no volume texture. nibabel
reads both formats (``nibabel.freesurfer.read_geometry``, ``nibabel.load`` for GIfTI, gzipped
or not); we only place the vertices in world space and add normals.

World space: FreeSurfer writes vertices in its "tkregister" surface RAS, centred on the
conformed volume, not in the scanner RAS that ``T1.mgz``'s vox2ras (and every NIfTI, .trk,
.tck) uses; the two differ by the volume's centre ``c_ras``, which FreeSurfer (since 5.3)
stores in the geometry file's volume-info footer (``cras``) and ``mris_convert`` in a
GIfTI's ``VolGeomC_R/A/S`` metadata. We add it, so ``lh.pial`` lands on ``T1.mgz`` and on
the subject's tractograms; a FreeSurfer file without that footer is taken as it is, with a
warning. A GIfTI without the metadata (e.g. fsaverage, whose surface RAS is MNI305) is
taken as it is.

Normals: area-weighted vertex normals, turned outward (a closed mesh with a negative signed
volume has its triangles wound the other way, so both are flipped). Lazy like the volumes:
opening reads nothing but the first bytes; the triangles are read once, on first use.
"""

from __future__ import annotations

import os
import warnings
from functools import cached_property
from pathlib import Path
from xml.parsers.expat import ExpatError

import nibabel as nib
import numpy as np

from touchframe.data.errors import DataError, library_warnings, warning
from touchframe.data.volumes import READ_ERRORS as VOLUME_READ_ERRORS

READ_ERRORS: tuple[type[BaseException], ...] = (*VOLUME_READ_ERRORS, ExpatError, IndexError, KeyError)
"""What nibabel raises on a bad surface file (a GIfTI's XML, a short FreeSurfer file)."""

GIFTI_SUFFIXES = (".gii", ".gii.gz")
FREESURFER_TRIANGLE_MAGIC = b"\xff\xff\xfe"
"""First three bytes of a FreeSurfer triangle-surface file (``read_geometry``'s magic)."""
FREESURFER_SURFACES = ("pial", "white", "orig", "smoothwm", "inflated", "sphere", "sphere.reg",
                       "midthickness", "graymid", "pial.T1", "woT2.pial")
"""FreeSurfer surface names after ``lh.`` / ``rh.`` (what a subject's ``surf/`` holds)."""


def is_gifti_name(path: Path) -> bool:
    name = path.name.lower()
    return any(name.endswith(s) for s in GIFTI_SUFFIXES)


def is_freesurfer_geometry(path: Path) -> bool:
    """A FreeSurfer triangle file, by its magic number (the name may be anything)."""
    try:
        with open(path, "rb") as handle:
            return handle.read(3) == FREESURFER_TRIANGLE_MAGIC
    except OSError:
        return False


class SurfaceFile:
    """One triangle surface: ``vertices`` (V, 3) RAS+ mm float64, ``faces`` (F, 3) int."""

    def __init__(self, path: str | os.PathLike[str]) -> None:
        self.path = Path(path)
        self.source = str(path)
        self.warnings: list[str] = []
        if not self.path.exists():
            raise DataError(path, "no such file")
        if self.path.is_dir():
            raise DataError(path, "is a directory, not a surface file")
        if is_gifti_name(self.path):
            self.format = "GIfTI"
        elif is_freesurfer_geometry(self.path):
            self.format = "FreeSurfer"
        else:
            raise DataError(path, "not a surface file (FreeSurfer geometry such as lh.pial, or GIfTI "
                                  ".gii / .gii.gz expected)")
        self._offset = np.zeros(3)

    @classmethod
    def from_path(cls, path: str | os.PathLike[str]) -> SurfaceFile:
        return cls(path)

    @cached_property
    def _mesh(self) -> tuple[np.ndarray, np.ndarray]:
        try:
            with library_warnings(self.source, self.warnings):
                coords, faces = self._read()
        except READ_ERRORS as exc:
            raise DataError(self.path, f"cannot read as a {self.format} surface: "
                                       f"{' '.join(str(exc).split()) or type(exc).__name__}") from None
        coords = np.asarray(coords, dtype=np.float64).reshape(-1, 3) + self._offset
        faces = np.asarray(faces, dtype=np.int64).reshape(-1, 3)
        if len(faces) == 0 or len(coords) < 3:
            raise DataError(self.path, f"the surface has no triangles ({len(coords)} vertices, "
                                       f"{len(faces)} triangles)")
        if faces.min() < 0 or faces.max() >= len(coords):
            raise DataError(self.path, f"triangles name vertex {int(faces.max())} of {len(coords)}: "
                                       "corrupt file")
        if not np.all(np.isfinite(coords)):
            raise DataError(self.path, f"{int((~np.isfinite(coords)).any(axis=1).sum())} vertices are "
                                       "not finite (NaN/inf)")
        coords.setflags(write=False)
        faces.setflags(write=False)
        return coords, faces

    def _read(self) -> tuple[np.ndarray, np.ndarray]:
        if self.format == "FreeSurfer":
            with warnings.catch_warnings():  # nibabel's "no volume information": ours below, once
                warnings.simplefilter("ignore")
                coords, faces, info = nib.freesurfer.read_geometry(str(self.path), read_metadata=True)[:3]
            cras = info.get("cras") if info else None
            if cras is not None and np.all(np.isfinite(cras)):
                self._offset = np.asarray(cras, dtype=np.float64)
            else:
                self.warnings.append(warning(self.source, "no volume info (c_ras) in the file: "
                                                          "vertices taken as scanner RAS"))
            return coords, faces
        image = nib.load(self.path)
        if not isinstance(image, nib.GiftiImage):
            raise ValueError(f"nibabel reads it as {type(image).__name__}, not GIfTI")
        points = image.get_arrays_from_intent("NIFTI_INTENT_POINTSET")
        triangles = image.get_arrays_from_intent("NIFTI_INTENT_TRIANGLE")
        if not points or not triangles:
            raise ValueError("no pointset and triangle arrays (a GIfTI of values, e.g. curvature or "
                             "labels, not a surface)")
        meta = dict(points[0].meta)
        cras = [meta.get(f"VolGeomC_{axis}") for axis in "RAS"]
        if all(c is not None for c in cras):
            self._offset = np.array([float(c) for c in cras])
        return points[0].data, triangles[0].data

    # -- facts -------------------------------------------------------------------------------

    @property
    def offset(self) -> np.ndarray:
        """What was added to the file's vertices: FreeSurfer's c_ras (tkregister -> scanner RAS)."""
        self._mesh  # noqa: B018 - the file says it
        return self._offset

    @property
    def vertices(self) -> np.ndarray:
        return self._mesh[0]

    @property
    def faces(self) -> np.ndarray:
        return self._mesh[1]

    def world_bounds(self) -> tuple[tuple[float, float], tuple[float, float], tuple[float, float]]:
        lo, hi = self.vertices.min(axis=0), self.vertices.max(axis=0)
        return ((float(lo[0]), float(hi[0])), (float(lo[1]), float(hi[1])), (float(lo[2]), float(hi[2])))

    def contains(self, xyz: np.ndarray) -> np.ndarray:
        """Which world points (N, 3) fall inside the surface's bounding box (for the
        tractogram-outside-the-anatomy check, like ``Volume.contains``)."""
        b = np.asarray(self.world_bounds())
        points = np.asarray(xyz, dtype=np.float64)
        return np.all((points >= b[:, 0]) & (points <= b[:, 1]), axis=-1)

    @cached_property
    def corners(self) -> tuple[np.ndarray, np.ndarray]:
        """(3F, 3) positions and unit normals, three per triangle: what ``TriangleMesh`` takes."""
        v, f = self.vertices, self.faces
        a, b, c = v[f[:, 0]], v[f[:, 1]], v[f[:, 2]]
        cross = np.cross(b - a, c - a)  # length = 2 * area: area-weighted sums
        signed_volume = float(np.einsum("ij,ij->", a, np.cross(b, c))) / 6.0
        if signed_volume < 0:  # wound inward: flip so the normals point out
            cross = -cross
        normals = np.zeros_like(v)
        for k in range(3):
            np.add.at(normals, f[:, k], cross)
        length = np.linalg.norm(normals, axis=1, keepdims=True)
        normals = np.divide(normals, length, out=np.tile([0.0, 0.0, 1.0], (len(v), 1)), where=length > 0)
        order = f if signed_volume >= 0 else f[:, ::-1]
        return v[order].reshape(-1, 3), normals[order].reshape(-1, 3)

    def __repr__(self) -> str:
        return f"SurfaceFile({self.source!r}, {self.format})"
