"""Tractogram files (.trk, .tck, .trx) as ``Tractogram``.

Coordinates: every format ends in RAS+ millimetres, the world of the NIfTI volumes.
- ``.trk`` (TrackVis, DSI Studio, DIPY) stores points in "voxmm" (voxel indices times voxel
  size, origin at a voxel corner). nibabel parses the header; ``touchframe.data.tractogram_formats.trk`` reads
  the points in chunks and applies nibabel's own ``get_affine_trackvis_to_rasmm`` (vox_to_ras
  and the half-voxel shift) exactly as nibabel's load does, so the points equal nibabel's.
- ``.tck`` (MRtrix) stores RAS+ mm ("scanner" space) already; read in chunks by
  ``touchframe.data.tractogram_formats.tck`` from nibabel's parsed header.
- ``.trx`` stores RAS+ mm; read with trx-python (a runtime dependency since issue 13; an
  install without it still gets a one-line ``DataError`` naming the package). The float32
  positions stay memory-mapped (``_trx_points``): our own read-only map of the same bytes,
  then trx-python's ``TrxFile`` is closed at once, so a compressed .trx's temporary folder is
  removed at the end of the read (the unlinked file lives on in the map until the points
  are dropped; Linux semantics) and the user's file is never mapped writable by us.

Why lazy: ``TractogramFile.from_path`` reads the header (format, streamline count, and for
.tck/.trk/.trx the point count from the header and the file size); the points are read once,
on first use of ``tractogram``. ``scene check`` on a big file uses the header and a sample
(``facts``, ``check_points``), never the full read.

Checks, one line each: a file that cannot be read is a ``DataError``; an empty tractogram,
single-point streamlines and points outside every volume of the scene (the classic
voxel-vs-mm mix-up) are warnings.
"""

from __future__ import annotations

import importlib.util
import json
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
from nibabel.streamlines.tractogram_file import DataError as NibabelDataError
from nibabel.streamlines.tractogram_file import HeaderError
from nibabel.streamlines.trk import TrkFile

from touchframe.data.errors import DataError, library_warnings, warning
from touchframe.data.tractogram_formats.tck import (
    TckError,
    data_rows,
    read_tck_points,
    sample_rows,
    sample_tck_points,
)
from touchframe.data.tractogram_formats.trk import TrkError, TrkLayout, read_trk_points, sample_trk_points
from touchframe.fibers.tractogram import Tractogram, count_not_finite
from touchframe.progress import Progress, TerminalBar

FORMATS = {".trk": "TRK", ".tck": "TCK", ".trx": "TRX"}

READ_ERRORS: tuple[type[BaseException], ...] = (
    HeaderError, NibabelDataError, ValueError, TypeError, OSError, EOFError, struct.error, zlib.error,
    KeyError, IndexError, MemoryError,
)
"""What nibabel, numpy and the OS raise on a bad file, turned into one ``DataError`` line."""

CHECK_SAMPLE_POINTS = 100_000
"""Points a check reads from a file bigger than this (else all): the inside-the-volumes share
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
            try:
                return _trx_header(self.path)
            except (*READ_ERRORS, zipfile.BadZipFile, json.JSONDecodeError) as exc:
                raise DataError(self.path, f"cannot read as TRX: {_describe(exc)}") from None
        if self.format == "TRK":
            return self._read_trk_header()
        try:
            with library_warnings(self.source, self.warnings):
                lazy = nib.streamlines.load(self.path, lazy_load=True)
        except READ_ERRORS as exc:
            raise DataError(self.path, f"cannot read as {self.format}: {_describe(exc)}") from None
        return dict(lazy.header)

    def _read_trk_header(self) -> dict[str, Any]:
        """nibabel's parse of the 1000-byte header (``TrkFile._read_header``: endianness, counts,
        vox_to_ras, voxel order, with its warnings) and nothing else: its lazy ``load`` would
        also read the first streamline."""
        if self.path.stat().st_size < TrkFile.HEADER_SIZE:
            raise DataError(self.path, f"cannot read as TRK: the file ends too early (truncated?): "
                                       f"{self.path.stat().st_size} bytes, the header alone is "
                                       f"{TrkFile.HEADER_SIZE}")
        try:
            with open(self.path, "rb") as f:
                if not TrkFile.is_correct_format(f):
                    raise DataError(self.path, "cannot read as TRK: no 'TRACK' magic number (not a "
                                               "TrackVis file?)")
            with library_warnings(self.source, self.warnings):
                header = TrkFile._read_header(str(self.path))
            TrkLayout.from_header(header)
        except TrkError as exc:
            raise DataError(self.path, f"cannot read as TRK: {exc}") from None
        except READ_ERRORS as exc:
            raise DataError(self.path, f"cannot read as TRK: {_describe(exc)}") from None
        return header

    @property
    def header_count(self) -> int | None:
        """Streamline count the header promises (None when it does not say)."""
        key = nib.streamlines.Field.NB_STREAMLINES
        value = self.header.get(key, self.header.get("count", self.header.get("NB_STREAMLINES")))
        try:
            count = int(value)
        except (TypeError, ValueError):
            return None
        return count if count > 0 else None

    @cached_property
    def tractogram(self) -> Tractogram:
        """All streamlines in RAS+ mm, packed; read once. Warnings go to ``self.warnings``.

        ``self.progress`` (when set) is called with the done fraction while the points are read
        (.tck and .trk per chunk read, .trx per chunk of the finiteness scan that pages the
        memory-mapped points in). Without one, a read that
        takes over a second draws a bar on stderr when it is a terminal (``TerminalBar``)."""
        bar = TerminalBar(f"reading {self.path.name}") if self.progress is None else None
        progress = self.progress or bar
        try:
            if progress is not None:
                progress(0.0)
            data, starts, lengths = self._read_packed(progress)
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
        try:
            # every reader refused non-finite points while reading: not scanned again
            tractogram = Tractogram.from_packed(data.reshape(-1, 3), starts, lengths, finite=True)
        except ValueError as exc:
            raise DataError(self.path, f"inconsistent streamline data: {exc}") from None
        self._check(tractogram)
        return tractogram

    @property
    def loaded(self) -> bool:
        """The points have been read (``tractogram`` was used)."""
        return "tractogram" in self.__dict__

    def _read_packed(self, progress: Progress | None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(points float32, starts, lengths) in RAS+ mm; every reader refuses non-finite points."""
        if self.format == "TCK":
            try:
                points, lengths = read_tck_points(self.path, int(self.header["_offset_data"]),
                                                  self.header["_dtype"], progress)
            except TckError as exc:
                raise DataError(self.path, f"cannot read as TCK: {exc}") from None
            except READ_ERRORS as exc:
                raise DataError(self.path, f"cannot read as TCK: {_describe(exc)}") from None
        elif self.format == "TRK":
            try:
                points, lengths, ignored = read_trk_points(self.path, self.header, progress)
            except TrkError as exc:
                raise DataError(self.path, f"cannot read as TRK: {exc}") from None
            except READ_ERRORS as exc:
                raise DataError(self.path, f"cannot read as TRK: {_describe(exc)}") from None
            if ignored:
                self.warnings.append(warning(self.source, f"{ignored} bytes after the header's "
                                                          f"{len(lengths)} streamlines are ignored"))
        else:
            return self._read_trx(progress)
        starts = np.concatenate(([0], np.cumsum(lengths)[:-1])) if lengths.size else lengths
        return points, starts, lengths

    def _read_trx(self, progress: Progress | None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """trx-python parses and validates the file; the points stay memory-mapped (float32) or
        are converted once (float16/float64); the finiteness scan, chunk by chunk, is what
        pages them in, so it reports the progress."""
        from trx.trx_file_memmap import load as load_trx

        try:
            with library_warnings(self.source, self.warnings):
                trx = load_trx(str(self.path))
        except (*READ_ERRORS, RuntimeError, zipfile.BadZipFile) as exc:
            raise DataError(self.path, f"cannot read as TRX: {_describe(exc)}") from None
        try:
            sequence = trx.streamlines
            points = _trx_points(sequence._data)
            starts = np.array(sequence._offsets, dtype=np.int64).reshape(-1)
            lengths = np.array(sequence._lengths, dtype=np.int64).reshape(-1)
        except READ_ERRORS as exc:
            raise DataError(self.path, f"cannot read as TRX: {_describe(exc)}") from None
        finally:
            trx.close()  # our map (if any) stays valid; a compressed file's temporary folder goes
        if len(points) == 0:
            starts = lengths = np.zeros(0, np.int64)
        bad = count_not_finite(points, progress)
        if bad:
            raise DataError(self.path, f"{bad} points are not finite (NaN/inf)")
        return points, starts, lengths

    # -- what a check needs, from the header where the file is big -------------------------

    @property
    def header_points(self) -> int | None:
        """Point count from the header (and the file size), or None when it cannot tell.

        .tck: data rows - delimiters - end marker; .trk: (data bytes - S * 4 * (1 +
        n_properties)) / (4 * (3 + n_scalars)), when that is whole (``TrkLayout``); .trx: the
        header's ``NB_VERTICES``."""
        count = self.header_count
        if count is None:
            return None
        if self.format == "TCK":
            rows = data_rows(self.path, int(self.header["_offset_data"]))
            points = rows - count - 1
            return points if points >= count else None
        if self.format == "TRK":
            return TrkLayout.from_header(self.header).points_from_size(self.path.stat().st_size)
        points = self.header.get("NB_VERTICES")
        return int(points) if isinstance(points, int) and points >= 0 else None

    @property
    def reads_sample(self) -> bool:
        """A check samples the points instead of reading them: a .tck, .trk or stored (not
        deflated) .trx with more than ``CHECK_SAMPLE_POINTS`` points by its header. Smaller
        files, a .trk without a streamline count and a compressed .trx (its points are reached
        only by inflating the zip from the start) are read whole, as before. The same sample
        whether or not the points were read since, so the checks and the framing do not depend
        on what ran first."""
        if self.format == "TRX" and self.header.get("_positions") is None:
            return False
        points = self.header_points
        return points is not None and points > CHECK_SAMPLE_POINTS

    def facts(self) -> TractogramFacts:
        """Streamline and point counts and bounds for ``scene check``, header first: exact for a
        file read whole, header counts and the bounds of ``check_points`` for a big file."""
        if not self.reads_sample:
            tractogram = self.tractogram
            return TractogramFacts(tractogram.n_streamlines, tractogram.n_points, tractogram.bounds, True)
        sample = self.check_points()
        bounds = (tuple((float(a), float(b)) for a, b in zip(sample.min(axis=0), sample.max(axis=0),
                                                              strict=True)) if len(sample) else None)
        return TractogramFacts(int(self.header_count or 0), int(self.header_points or 0), bounds, False)

    def check_points(self) -> np.ndarray:
        """Points for the checks (inside the volumes, bounds, framing): every point, or for a big
        file about ``CHECK_SAMPLE_POINTS`` of them in ``CHECK_BLOCKS`` evenly spaced runs (a few
        ms; the points stay unread until something draws or selects them). .trk: see
        ``sample_trk_points`` for how the runs find their streamlines."""
        if not self.reads_sample:
            return self.tractogram.points
        if "_sample" not in self.__dict__:
            try:
                self.__dict__["_sample"] = self._sample()
            except (TrkError, *READ_ERRORS) as exc:
                raise DataError(self.path, f"cannot read as {self.format}: {_describe(exc)}") from None
        return self.__dict__["_sample"]

    def _sample(self) -> np.ndarray:
        if self.format == "TCK":
            return sample_tck_points(self.path, int(self.header["_offset_data"]), self.header["_dtype"],
                                     CHECK_SAMPLE_POINTS, CHECK_BLOCKS)
        if self.format == "TRK":
            return sample_trk_points(self.path, self.header, CHECK_SAMPLE_POINTS, CHECK_BLOCKS)
        offset, dtype = self.header["_positions"]  # a stored zip: the array's bytes, in place
        return sample_rows(self.path, offset, dtype, int(self.header["NB_VERTICES"]), CHECK_SAMPLE_POINTS,
                           CHECK_BLOCKS)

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


def _trx_header(path: Path) -> dict[str, Any]:
    """A .trx's ``header.json`` (counts, affine) read from the zip, without extracting anything.

    ``_positions`` is (byte offset, dtype) of the positions array when the zip stores it
    uncompressed (what trx-python memory-maps in place, and what a check samples), else None.
    """
    with zipfile.ZipFile(path) as zf:
        header = json.loads(zf.read("header.json"))
        if not isinstance(header, dict):
            raise ValueError("header.json is not an object")
        for key in ("NB_STREAMLINES", "NB_VERTICES"):
            if not isinstance(header.get(key), int) or header[key] < 0:
                raise ValueError(f"header.json has no valid {key}")
        header["_positions"] = None
        for info in zf.infolist():
            name = info.filename
            parts = name.split(".")
            if "/" in name or len(parts) != 3 or parts[0] != "positions" or parts[1] != "3":
                continue
            if info.compress_type != zipfile.ZIP_STORED or parts[2] not in ("float16", "float32", "float64"):
                break
            zf.fp.seek(info.header_offset)
            local = zf.fp.read(30)
            if len(local) < 30 or local[:4] != b"PK\x03\x04":
                break
            name_len, extra_len = struct.unpack("<HH", local[26:30])
            dtype = np.dtype(parts[2]).newbyteorder("<")
            if info.file_size == header["NB_VERTICES"] * 3 * dtype.itemsize:
                header["_positions"] = (info.header_offset + 30 + name_len + extra_len, dtype.str)
            break
    return header


def _trx_points(positions: np.ndarray) -> np.ndarray:
    """(P, 3) float32 points from trx-python's positions, without a copy where they are float32.

    trx-python maps its arrays writable (``r+``) and removes a compressed file's temporary
    folder on ``close()``. We map the same bytes read-only (``np.memmap`` keeps its ``mmap``
    alive through the array's ``base``, as long as any view of the points is used), so the
    ``TrxFile`` can be closed at once. float16/float64 become float32: a conversion, read once.
    """
    filename = getattr(positions, "filename", None)
    if isinstance(positions, np.memmap) and filename and len(positions):
        positions = np.memmap(filename, mode="r", dtype=positions.dtype, offset=positions.offset,
                              shape=positions.shape)
    if positions.dtype == np.float32 and positions.dtype.isnative:
        return np.asarray(positions).reshape(-1, 3)
    return np.asarray(positions, dtype=np.float32).reshape(-1, 3)


def _describe(exc: BaseException) -> str:
    text = str(exc)
    if isinstance(exc, EOFError | struct.error) or any(
            hint in text for hint in ("buffer is too small", "multiple of element")):
        return f"the file ends too early (truncated?): {exc}"
    if isinstance(exc, MemoryError):
        return "the header asks for more memory than there is (corrupt counts?)"
    return str(exc) or type(exc).__name__
