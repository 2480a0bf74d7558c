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
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path
from typing import Any

import nibabel as nib
import numpy as np
from nibabel.streamlines import ArraySequence
from nibabel.streamlines.tractogram_file import DataError as NibabelDataError
from nibabel.streamlines.tractogram_file import HeaderError

from touchframe.data.errors import DataError, library_warnings, warning
from touchframe.data.tck import TckError, data_rows, read_tck_points, sample_tck_points
from touchframe.fibers.tractogram import Tractogram, count_not_finite
from touchframe.progress import Progress, TerminalBar

FORMATS = {".trk": "TRK", ".tck": "TCK", ".trx": "TRX"}

READ_ERRORS: tuple[type[BaseException], ...] = (
    HeaderError, NibabelDataError, ValueError, TypeError, OSError, EOFError, struct.error, zlib.error,
    KeyError, IndexError, MemoryError,
)
"""What nibabel, numpy and the OS raise on a bad file, turned into one ``DataError`` line."""

CHECK_SAMPLE_POINTS = 100_000
"""Points a check reads from a .tck bigger than this (else all): the inside-the-volumes share
and the bounds of 10^5 points are good to a percent and a few mm, read in milliseconds."""
CHECK_BLOCKS = 1024
"""Evenly spaced runs the sample is read in (each ~100 points: a streamline or two)."""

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
        self.progress: Progress | None = None
        """Called with the read fraction while the points are read (a terminal bar, the app's line)."""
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
        """All streamlines in RAS+ mm, packed; read once. Warnings go to ``self.warnings``.

        ``self.progress`` (when set) is called with the done fraction while the points are read
        (.tck in chunks; .trk and .trx in one go, so only 0 and 1). Without one, a read that
        takes over a second draws a bar on stderr when it is a terminal (``TerminalBar``)."""
        bar = TerminalBar(f"reading {self.path.name}") if self.progress is None else None
        progress = self.progress or bar
        try:
            if progress is not None:
                progress(0.0)
            data, starts, lengths, checked = self._read_packed(progress)
            if progress is not None:
                progress(1.0)
        finally:
            if bar is not None:
                bar.close()
        empty = lengths < 1
        if empty.any():  # a streamline with no point cannot be drawn or selected
            self.warnings.append(warning(self.source, f"{int(empty.sum())} streamlines have no "
                                                      "points; dropped"))
            starts, lengths = starts[~empty], lengths[~empty]
        if not checked and len(data) and lengths.size:
            bad = count_not_finite(data)
            if bad:
                raise DataError(self.path, f"{bad} points are not finite (NaN/inf)")
        try:
            tractogram = Tractogram.from_packed(data.reshape(-1, 3), starts, lengths)
        except ValueError as exc:
            raise DataError(self.path, f"inconsistent streamline data: {exc}") from None
        self._check(tractogram)
        return tractogram

    @property
    def loaded(self) -> bool:
        """The points have been read (``tractogram`` was used)."""
        return "tractogram" in self.__dict__

    def _read_packed(self, progress: Progress | None) -> tuple[np.ndarray, np.ndarray, np.ndarray, bool]:
        """(points float32, starts, lengths, finite already checked) in RAS+ mm."""
        if self.format == "TCK":
            try:
                points, lengths = read_tck_points(self.path, int(self.header["_offset_data"]),
                                                  self.header["_dtype"], progress)
            except TckError as exc:
                raise DataError(self.path, f"cannot read as TCK: {exc}") from None
            except READ_ERRORS as exc:
                raise DataError(self.path, f"cannot read as TCK: {_describe(exc)}") from None
            starts = np.concatenate(([0], np.cumsum(lengths)[:-1])) if lengths.size else lengths
            return points, starts, lengths, True
        sequence = self._read_streamlines()
        return (np.asarray(sequence._data, dtype=np.float32), np.asarray(sequence._offsets, dtype=np.int64),
                np.asarray(sequence._lengths, dtype=np.int64), False)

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

    # -- what a check needs, from the header where the file is big -------------------------

    @property
    def header_points(self) -> int | None:
        """Point count from the header and the file size (.tck: rows - delimiters - end), or None."""
        count = self.header_count
        if self.format != "TCK" or count is None:
            return None
        rows = data_rows(self.path, int(self.header["_offset_data"]))
        points = rows - count - 1
        return points if points >= count else None

    @property
    def reads_sample(self) -> bool:
        """A check samples the points instead of reading them: a .tck with more than
        ``CHECK_SAMPLE_POINTS`` points (smaller files, and the formats without point counts in
        the header, are read whole, as before). The same sample whether or not the points were
        read since, so the checks and the framing do not depend on what ran first."""
        points = self.header_points
        return points is not None and points > CHECK_SAMPLE_POINTS

    def facts(self) -> TractogramFacts:
        """Streamline and point counts and bounds for ``scene check``, header first: exact for a
        file read whole, header counts and the bounds of ``check_points`` for a big .tck."""
        if not self.reads_sample:
            tractogram = self.tractogram
            return TractogramFacts(tractogram.n_streamlines, tractogram.n_points, tractogram.bounds, True)
        sample = self.check_points()
        bounds = (tuple((float(a), float(b)) for a, b in zip(sample.min(axis=0), sample.max(axis=0),
                                                              strict=True)) if len(sample) else None)
        return TractogramFacts(int(self.header_count or 0), int(self.header_points or 0), bounds, False)

    def check_points(self) -> np.ndarray:
        """Points for the checks (inside the volumes, bounds, framing): every point, or for a big
        .tck ``CHECK_SAMPLE_POINTS`` of them in ``CHECK_BLOCKS`` evenly spaced runs of the
        file (a few ms; the points stay unread until something draws or selects them)."""
        if not self.reads_sample:
            return self.tractogram.points
        if "_sample" not in self.__dict__:
            self.__dict__["_sample"] = sample_tck_points(
                self.path, int(self.header["_offset_data"]), self.header["_dtype"], CHECK_SAMPLE_POINTS,
                CHECK_BLOCKS)
        return self.__dict__["_sample"]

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


@dataclass(frozen=True)
class TractogramFacts:
    """What ``scene check`` prints about a tractogram; ``exact`` False: header counts and the
    bounds of a sample of the points (a big .tck whose points were not read)."""

    n_streamlines: int
    n_points: int
    bounds: tuple[tuple[float, float], ...] | None
    exact: bool


def check_inside_volumes(source: str, tractogram: Tractogram | np.ndarray,
                         volumes: Sequence[Any]) -> str | None:
    """One warning line when many points lie outside every volume, else None.

    ``volumes`` are ``touchframe.data.volumes.Volume`` (anything with ``contains(xyz)`` and
    ``world_bounds()``); only headers are used. ``tractogram`` may be (P, 3) points (a
    sample: ``TractogramFile.check_points``). The warning gives the offset between the
    centres of the streamlines' bounds and the volumes' bounds: a tractogram saved in voxel
    coordinates (or in another subject's space) sits tens of mm away from the anatomy.
    """
    points = tractogram.points if isinstance(tractogram, Tractogram) else np.asarray(tractogram)
    if not volumes or len(points) == 0:
        return None
    inside = np.zeros(len(points), dtype=bool)
    for volume in volumes:
        inside |= volume.contains(points)
    outside = int(np.count_nonzero(~inside))
    if outside <= OUTSIDE_WARN_FRACTION * len(points):
        return None
    lo = np.min([[r[0] for r in v.world_bounds()] for v in volumes], axis=0)
    hi = np.max([[r[1] for r in v.world_bounds()] for v in volumes], axis=0)
    fibers = np.stack([points.min(axis=0), points.max(axis=0)], axis=1).astype(np.float64)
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
