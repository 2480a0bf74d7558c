"""NIfTI-1/2 (``.nii``, ``.nii.gz``) and MGH/MGZ volumes with their place in world space.

MGH/MGZ (FreeSurfer's ``T1.mgz``, ``aseg.mgz``…): nibabel's ``MGHImage``, whose ``affine`` is the
header's vox2ras (scanner RAS, the space of the subject's NIfTIs and tractograms), not the
"tkregister" vox2ras of FreeSurfer's surfaces (``touchframe.data.mesh_files`` adds the offset).

Why nibabel decides the affine: FSL, SPM, MRtrix and ANTs write the sform and the qform with
different codes and sometimes disagree; nibabel's ``img.affine`` (the sform when its code is
set, else the qform, else the pixdim scaling) is what the whole field reads, so a volume lands
where every other tool puts it. The full 4×4 affine is kept: an oblique acquisition (a tilted
slab) is not snapped to the axes, its obliquity is only *reported*.

Why lazy: a scene names several volumes of tens of MB; opening one reads only its header
(shape, voxel sizes, affine, data type: enough for ``touchframe scene check`` and for the
scene's bounds). The voxels are read, once, the first time ``data`` is asked for, through
nibabel's array proxy.

Every problem is one line: a ``DataError`` (missing, truncated or corrupt file, sizes that do
not match the data, 4-D where 3-D is needed, an unusable affine) or a warning string in
``Volume.warnings`` (NaN/inf voxels, which are treated as background = 0).
"""

from __future__ import annotations

import gzip
import io
import math
import os
import struct
import zlib
from functools import cached_property
from pathlib import Path
from typing import IO

import nibabel as nib
import numpy as np
from nibabel.filebasedimages import ImageFileError
from nibabel.spatialimages import HeaderDataError

from touchframe.data.errors import DataError, library_warnings, warning

# What nibabel, gzip and zlib raise on a bad file, caught where a file is read and turned into
# one DataError line. (ImageFileError and HeaderDataError are ValueErrors; named for the reader.)
READ_ERRORS: tuple[type[BaseException], ...] = (
    ImageFileError, HeaderDataError, ValueError, OSError, EOFError, zlib.error, struct.error,
    MemoryError,
)

OBLIQUE_DEG = 0.01
"""Axes tilted by more than this (degrees) from the world axes are reported as oblique."""

_GZIP_MAGIC = b"\x1f\x8b"


VOLUME_IMAGES = (nib.Nifti1Pair, nib.MGHImage)
"""nibabel image classes we read as volumes (NIfTI-1/2 single files and pairs, MGH/MGZ)."""


def _format_name(image: nib.Nifti1Pair | nib.MGHImage, source: str = "") -> str:
    if isinstance(image, nib.MGHImage):
        return "MGZ" if source.lower().endswith(".mgz") else "MGH"
    return "NIfTI-2" if isinstance(image.header, nib.Nifti2Header) else "NIfTI-1"


def _kind(path: Path) -> str:
    """What to call the file in a read error: its format by extension."""
    return "MGH/MGZ" if path.name.lower().endswith((".mgz", ".mgh")) else "NIfTI"


class Volume:
    """One 3-D volume (NIfTI or MGH/MGZ): header facts at once, voxels on first use.

    ``Volume.from_path`` for files, ``Volume.from_stream`` for bytes (tests, archives). The
    constructor takes an already opened nibabel image and checks it.
    """

    def __init__(self, image: nib.Nifti1Pair | nib.MGHImage, source: str, file_size: int | None = None,
                 warnings: list[str] | None = None) -> None:
        self.source = source
        self.image = image
        self.warnings: list[str] = list(warnings or [])
        with library_warnings(source, self.warnings):
            self._check_header(file_size)

    # -- opening ---------------------------------------------------------------------------

    @classmethod
    def from_path(cls, path: str | os.PathLike[str]) -> Volume:
        """Open a ``.nii`` / ``.nii.gz`` / ``.mgh`` / ``.mgz`` file; reads the header only."""
        path = Path(path)
        if not path.exists():
            raise DataError(path, "no such file")
        if path.is_dir():
            raise DataError(path, "is a directory, not a volume file (NIfTI, MGH/MGZ)")
        said: list[str] = []
        try:
            with library_warnings(path, said):
                image = nib.load(path)
        except READ_ERRORS as exc:
            raise DataError(path, f"cannot read as {_kind(path)}: {_describe(exc)}") from None
        if not isinstance(image, VOLUME_IMAGES):
            raise DataError(path, f"not a NIfTI-1/2 or MGH/MGZ volume (nibabel reads it as "
                                  f"{type(image).__name__})")
        size = None if _is_gzip(path) else path.stat().st_size
        return cls(image, str(path), size, said)

    @classmethod
    def from_stream(cls, stream: IO[bytes], source: str = "<stream>") -> Volume:
        """Open NIfTI bytes (plain or gzipped) from a binary stream, e.g. a ``BytesIO``."""
        try:
            raw = stream.read()
            if raw[:2] == _GZIP_MAGIC:
                raw = gzip.decompress(raw)
        except READ_ERRORS as exc:
            raise DataError(source, f"cannot read as NIfTI: {_describe(exc)}") from None
        if len(raw) < 4:
            raise DataError(source, "too short to be a NIfTI file")
        sizes = (struct.unpack("<i", raw[:4])[0], struct.unpack(">i", raw[:4])[0])  # either byte order
        klass = nib.Nifti2Image if 540 in sizes else nib.Nifti1Image
        said: list[str] = []
        try:
            with library_warnings(source, said):
                image = klass.from_stream(io.BytesIO(raw))
        except READ_ERRORS as exc:
            raise DataError(source, f"cannot read as NIfTI: {_describe(exc)}") from None
        return cls(image, source, len(raw), said)

    def _check_header(self, file_size: int | None) -> None:
        header = self.image.header
        shape = tuple(int(n) for n in self.image.shape)
        if len(shape) < 3:
            shape = shape + (1,) * (3 - len(shape))
        extra = shape[3:]
        if any(n != 1 for n in extra):
            raise DataError(self.source, f"{len(shape)}-D volume ({'x'.join(map(str, shape))}) where a 3-D "
                                         "one is needed: extract one volume first (e.g. fslroi, mrconvert)")
        if min(shape[:3]) < 1:
            raise DataError(self.source, f"header gives an empty grid {'x'.join(map(str, shape))}")
        self.shape: tuple[int, int, int] = (shape[0], shape[1], shape[2])
        affine = np.asarray(self.image.affine, dtype=np.float64)
        if not np.all(np.isfinite(affine)) or abs(np.linalg.det(affine[:3, :3])) < 1e-12:
            raise DataError(self.source, "the affine (sform/qform) is not finite or is singular: "
                                         "no place in world space")
        self.affine: np.ndarray = affine
        self.affine.setflags(write=False)
        self.dtype = np.dtype(header.get_data_dtype())
        if file_size is not None:  # an uncompressed file: check the data fits, header only
            needed = int(header.get_data_offset()) + math.prod(shape) * self.dtype.itemsize
            if file_size < needed:
                raise DataError(self.source, f"header sizes do not match the data: "
                                             f"{'x'.join(map(str, shape))} {self.dtype} needs {needed} "
                                             f"bytes, the file has {file_size} (truncated?)")

    # -- header facts ------------------------------------------------------------------------

    @property
    def format(self) -> str:
        return _format_name(self.image, self.source)

    @property
    def voxel_sizes(self) -> tuple[float, float, float]:
        """Voxel edge lengths in mm, from the affine (what world space uses), not pixdim."""
        sizes = nib.affines.voxel_sizes(self.affine)
        return (float(sizes[0]), float(sizes[1]), float(sizes[2]))

    @property
    def axcodes(self) -> str:
        """Where the voxel axes point, e.g. ``RAS`` or ``LPS`` (nibabel's ``aff2axcodes``)."""
        return "".join(nib.aff2axcodes(self.affine))

    @property
    def obliquity_deg(self) -> float:
        """Largest tilt of a voxel axis from its nearest world axis, in degrees."""
        return float(np.degrees(np.max(np.abs(nib.affines.obliquity(self.affine)))))

    @property
    def is_oblique(self) -> bool:
        return self.obliquity_deg > OBLIQUE_DEG

    def voxel_to_world(self, ijk: np.ndarray) -> np.ndarray:
        """Voxel indices (N, 3) → RAS+ mm (N, 3), with the full (possibly oblique) affine."""
        return nib.affines.apply_affine(self.affine, np.asarray(ijk, dtype=np.float64))

    def world_to_voxel(self, xyz: np.ndarray) -> np.ndarray:
        """RAS+ mm (N, 3) → fractional voxel indices (N, 3)."""
        return nib.affines.apply_affine(np.linalg.inv(self.affine), np.asarray(xyz, dtype=np.float64))

    def contains(self, xyz: np.ndarray) -> np.ndarray:
        """Which world points (N, 3) fall inside the voxel grid (voxel edges included)."""
        ijk = self.world_to_voxel(xyz)
        upper = np.asarray(self.shape, dtype=np.float64) - 0.5
        return np.all((ijk >= -0.5) & (ijk <= upper), axis=-1)

    def world_bounds(self) -> tuple[tuple[float, float], tuple[float, float], tuple[float, float]]:
        """Axis-aligned world box (mm) around the grid's outer voxel edges; header only."""
        corners = np.array([[i, j, k] for i in (-0.5, self.shape[0] - 0.5)
                            for j in (-0.5, self.shape[1] - 0.5) for k in (-0.5, self.shape[2] - 0.5)])
        world = self.voxel_to_world(corners)
        lo, hi = world.min(axis=0), world.max(axis=0)
        return ((float(lo[0]), float(hi[0])), (float(lo[1]), float(hi[1])), (float(lo[2]), float(hi[2])))

    # -- voxels (read on first use) --------------------------------------------------------------

    @cached_property
    def data(self) -> np.ndarray:
        """The voxels as float32 (scaling applied), shape ``self.shape``; read once, read-only.

        NaN/inf voxels become 0 (background) with one warning: a renderer's marching cubes and
        a stipple density cannot use them, and dropping the volume would lose the rest.
        """
        try:
            with library_warnings(self.source, self.warnings):
                array = np.asarray(self.image.dataobj, dtype=np.float32)
        except READ_ERRORS as exc:
            text = _describe(exc)
            if text.startswith("Expected"):  # nibabel: fewer bytes than the header's sizes need
                raise DataError(self.source, f"header sizes do not match the data: {text}") from None
            raise DataError(self.source, f"cannot read the voxels: {text}") from None
        array = array.reshape(self.shape)
        bad = ~np.isfinite(array)
        count = int(np.count_nonzero(bad))
        if count:
            array = np.where(bad, np.float32(0), array)
            self.warnings.append(warning(self.source,
                                         f"{count} voxels are NaN/inf; treated as background (0)"))
        array.setflags(write=False)
        return array

    def value_range(self) -> tuple[float, float]:
        """Smallest and largest voxel value (reads the voxels)."""
        return float(self.data.min()), float(self.data.max())

    def __repr__(self) -> str:
        return f"Volume({self.source!r}, {self.format}, {'x'.join(map(str, self.shape))})"


def _is_gzip(path: Path) -> bool:
    try:
        with open(path, "rb") as handle:
            return handle.read(2) == _GZIP_MAGIC
    except OSError:
        return False


def _describe(exc: BaseException) -> str:
    """A library error as a short phrase: the type says what kind, the text says where."""
    if isinstance(exc, EOFError):
        return f"the file ends too early (truncated gzip?): {exc}"
    if isinstance(exc, zlib.error | gzip.BadGzipFile):
        return f"corrupt gzip data: {exc}"
    if isinstance(exc, MemoryError):
        return "the header asks for more memory than there is (corrupt sizes?)"
    text = str(exc) or type(exc).__name__
    if "Cannot work out file type" in text:
        return "no valid NIfTI-1/2 header (not a NIfTI file, or a truncated one)"
    return text
