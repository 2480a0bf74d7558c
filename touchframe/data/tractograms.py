"""Tractogram files (.trk, .tck, .trx) as ``Tractogram``.

Coordinates: every format ends in RAS+ millimetres, the world of the NIfTI volumes.
- ``.trk`` (TrackVis, DSI Studio, DIPY) stores points in "voxmm" (voxel indices times voxel
  size, origin at a voxel corner); nibabel's ``streamlines.load`` applies the header's
  ``vox_to_ras`` (and the half-voxel shift) and returns RAS+ mm. We rely on that and never
  re-apply an affine here.
- ``.tck`` (MRtrix) stores RAS+ mm ("scanner" space) already; nibabel passes it through.
- ``.trx`` stores RAS+ mm; read with trx-python (a runtime dependency since issue 13; an
  install without it still gets a one-line ``DataError`` naming the package). trx-python
  unzips into a temporary folder and memory-maps it: we copy the points out and close it,
  so no temporary folder outlives the read.

Why lazy: ``TractogramFile.from_path`` reads the header (format, streamline count where the
header has one); the points are read once, on first use of ``tractogram``. nibabel's eager
load gives packed ``ArraySequence`` arrays that become a ``Tractogram`` without copying;
its lazy generators would cost a Python loop per streamline (minutes at 10^6 streamlines).

Checks, one line each: a file that cannot be read is a ``DataError``; an empty tractogram,
single-point streamlines and points outside every volume of the scene (the classic
voxel-vs-mm mix-up) are warnings.
"""

from __future__ import annotations

import importlib.util
import os
import struct
import zipfile
import zlib
from collections.abc import Sequence
from functools import cached_property
from pathlib import Path
from typing import Any

import nibabel as nib
import numpy as np
from nibabel.streamlines import ArraySequence
from nibabel.streamlines.tractogram_file import DataError as NibabelDataError
from nibabel.streamlines.tractogram_file import HeaderError

from touchframe.data.errors import DataError, library_warnings, warning
from touchframe.fibers.tractogram import Tractogram

FORMATS = {".trk": "TRK", ".tck": "TCK", ".trx": "TRX"}

READ_ERRORS: tuple[type[BaseException], ...] = (
    HeaderError, NibabelDataError, ValueError, TypeError, OSError, EOFError, struct.error, zlib.error,
    KeyError, IndexError, MemoryError,
)
"""What nibabel, numpy and the OS raise on a bad file, turned into one ``DataError`` line."""

OUTSIDE_WARN_FRACTION = 0.05
"""Warn when more than this share of the points lies outside every volume of the scene."""


def trx_available() -> bool:
    """trx-python is installed (a dependency; a broken install refuses .trx in one line)."""
    return importlib.util.find_spec("trx") is not None


class TractogramFile:
    """A tractogram file: header facts at once, points on first use of ``tractogram``."""

    def __init__(self, path: str | os.PathLike[str]) -> None:
        self.path = Path(path)
        self.source = str(path)
        self.warnings: list[str] = []
        suffix = self.path.suffix.lower()
        if suffix not in FORMATS:
            raise DataError(path, f"not a tractogram file (.trk, .tck or .trx expected, got "
                                  f"{suffix or 'no extension'!r})")
        self.format = FORMATS[suffix]
        if not self.path.exists():
            raise DataError(path, "no such file")
        if self.path.is_dir():
            raise DataError(path, "is a directory, not a tractogram file")
        self.header: dict[str, Any] = self._read_header()

    @classmethod
    def from_path(cls, path: str | os.PathLike[str]) -> TractogramFile:
        return cls(path)

    def _read_header(self) -> dict[str, Any]:
        if self.format == "TRX":
            if not trx_available():
                raise DataError(self.path, ".trx needs the trx-python package, a dependency of touchframe "
                                           "that is not installed (pip install trx-python)")
            return {}
        try:
            with library_warnings(self.source, self.warnings):
                lazy = nib.streamlines.load(self.path, lazy_load=True)
        except READ_ERRORS as exc:
            raise DataError(self.path, f"cannot read as {self.format}: {_describe(exc)}") from None
        return dict(lazy.header)

    @property
    def header_count(self) -> int | None:
        """Streamline count the header promises (None when it does not say)."""
        key = nib.streamlines.Field.NB_STREAMLINES
        value = self.header.get(key, self.header.get("count"))
        try:
            count = int(value)
        except (TypeError, ValueError):
            return None
        return count if count > 0 else None

    @cached_property
    def tractogram(self) -> Tractogram:
        """All streamlines in RAS+ mm, packed; read once. Warnings go to ``self.warnings``."""
        sequence = self._read_streamlines()
        data = np.asarray(sequence._data, dtype=np.float32)
        starts = np.asarray(sequence._offsets, dtype=np.int64)
        lengths = np.asarray(sequence._lengths, dtype=np.int64)
        empty = lengths < 1
        if empty.any():  # a streamline with no point cannot be drawn or selected
            self.warnings.append(warning(self.source, f"{int(empty.sum())} streamlines have no "
                                                      "points; dropped"))
            starts, lengths = starts[~empty], lengths[~empty]
        if len(data) and lengths.size:
            finite = np.isfinite(data).all(axis=1)
            if not finite.all():
                raise DataError(self.path, f"{int((~finite).sum())} points are not finite (NaN/inf)")
        try:
            tractogram = Tractogram.from_packed(data.reshape(-1, 3), starts, lengths)
        except ValueError as exc:
            raise DataError(self.path, f"inconsistent streamline data: {exc}") from None
        self._check(tractogram)
        return tractogram

    def _read_streamlines(self) -> ArraySequence:
        if self.format == "TRX":
            from trx.trx_file_memmap import load as load_trx

            try:
                with library_warnings(self.source, self.warnings):
                    trx = load_trx(str(self.path))
            except (*READ_ERRORS, RuntimeError, zipfile.BadZipFile) as exc:
                raise DataError(self.path, f"cannot read as TRX: {_describe(exc)}") from None
            try:
                return ArraySequence(trx.streamlines).copy()  # out of the memory map
            finally:
                trx.close()
        try:
            with library_warnings(self.source, self.warnings):
                loaded = nib.streamlines.load(self.path, lazy_load=False)
        except READ_ERRORS as exc:
            raise DataError(self.path, f"cannot read as {self.format}: {_describe(exc)}") from None
        return loaded.streamlines

    def _check(self, tractogram: Tractogram) -> None:
        if tractogram.n_streamlines == 0:
            self.warnings.append(warning(self.source, "the tractogram is empty (no streamlines)"))
            return
        single = int(np.count_nonzero(tractogram.lengths == 1))
        if single:
            self.warnings.append(warning(self.source, f"{single} of {tractogram.n_streamlines} "
                                                      "streamlines have a single point"))
        promised = self.header_count
        if promised is not None and promised != tractogram.n_streamlines:
            self.warnings.append(warning(self.source, f"the header promises {promised} streamlines, "
                                                      f"the file holds {tractogram.n_streamlines}"))

    def __repr__(self) -> str:
        return f"TractogramFile({self.source!r}, {self.format})"


def check_inside_volumes(source: str, tractogram: Tractogram, volumes: Sequence[Any]) -> str | None:
    """One warning line when many points lie outside every volume, else None.

    ``volumes`` are ``touchframe.data.volumes.Volume`` (anything with ``contains(xyz)`` and
    ``world_bounds()``); only headers are used. The warning gives the offset between the
    centres of the streamlines' bounds and the volumes' bounds: a tractogram saved in voxel
    coordinates (or in another subject's space) sits tens of mm away from the anatomy.
    """
    if not volumes or tractogram.n_points == 0:
        return None
    points = tractogram.points
    inside = np.zeros(len(points), dtype=bool)
    for volume in volumes:
        inside |= volume.contains(points)
    outside = int(np.count_nonzero(~inside))
    if outside <= OUTSIDE_WARN_FRACTION * len(points):
        return None
    lo = np.min([[r[0] for r in v.world_bounds()] for v in volumes], axis=0)
    hi = np.max([[r[1] for r in v.world_bounds()] for v in volumes], axis=0)
    fibers = np.asarray(tractogram.bounds, dtype=np.float64)
    offset = 0.5 * (fibers[:, 0] + fibers[:, 1]) - 0.5 * (lo + hi)
    distance = float(np.linalg.norm(offset))
    share = 100.0 * outside / len(points)
    hint = ("voxel coordinates instead of mm, or another space?" if outside == len(points)
            else "another space, or the wrong volumes?")
    return warning(source, f"{share:.0f} % of the points lie outside every volume; the streamlines lie "
                           f"{distance:.0f} mm off the volumes (centre offset "
                           f"{offset[0]:+.0f}, {offset[1]:+.0f}, {offset[2]:+.0f} mm): {hint}")


def _describe(exc: BaseException) -> str:
    if isinstance(exc, EOFError) or "buffer is too small" in str(exc) or "multiple of element" in str(exc):
        return f"the file ends too early (truncated?): {exc}"
    if isinstance(exc, MemoryError):
        return "the header asks for more memory than there is (corrupt counts?)"
    return str(exc) or type(exc).__name__
