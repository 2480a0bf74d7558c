""".trx: ``TrxFormat``, read with trx-python, its points kept memory-mapped where the zip allows.

A .trx is a zip (``header.json`` with the counts and the affine, ``positions.3.<dtype>``,
``offsets``…) whose positions are RAS+ mm already. One class serves both kinds of zip, because
the suffix and the magic are the same and trx-python reads both: a *stored* zip (no
compression) keeps its arrays' bytes in place, so the points are memory-mapped and a check
samples them where they lie; a *deflated* zip is inflated into trx-python's temporary folder
and a check reads it whole (its points are reached only by inflating from the start).

trx-python is a runtime dependency; an install without it still gets a one-line ``DataError``
naming the package. The float32 positions stay memory-mapped (``_trx_points``): our own
read-only map of the same bytes, then trx-python's ``TrxFile`` is closed at once, so a
compressed .trx's temporary folder is removed at the end of the read (the unlinked file lives
on in the map until the points are dropped; Linux semantics) and the user's file is never
mapped writable by us.
"""

from __future__ import annotations

import importlib.util
import json
import struct
import zipfile
from pathlib import Path
from typing import Any

import numpy as np

from touchframe.data.errors import DataError, library_warnings
from touchframe.data.tractogram_formats.base import Allocate, Packed, TractogramFormat, allocate_in_memory
from touchframe.data.tractogram_formats.tck import sample_rows
from touchframe.fibers.tractogram import count_not_finite
from touchframe.progress import Progress

COPY_ROWS = 1 << 20
"""Points per copy into a cache file: bounded scratch."""


def trx_available() -> bool:
    """trx-python is installed (a dependency; a broken install refuses .trx in one line)."""
    return importlib.util.find_spec("trx") is not None


class TrxFormat(TractogramFormat):
    """.trx, stored or deflated: ``header.json`` from the zip, the points through trx-python."""

    name = "TRX"
    suffixes = (".trx",)
    magic = b"PK\x03\x04"

    @classmethod
    def sniff(cls, path: Path, head: bytes) -> bool:
        """A zip with a ``header.json``: any zip starts with the same magic."""
        if not super().sniff(path, head):
            return False
        try:
            with zipfile.ZipFile(path) as zf:
                return "header.json" in zf.namelist()
        except (OSError, zipfile.BadZipFile):
            return False

    def read_header(self) -> dict[str, Any]:
        if not trx_available():
            raise DataError(self.path, ".trx needs the trx-python package, a dependency of touchframe "
                                       "that is not installed (pip install trx-python)")
        with self.reading(zipfile.BadZipFile):
            return _trx_header(self.path)

    def header_points(self, count: int) -> int | None:
        """The header's ``NB_VERTICES``."""
        points = self.header.get("NB_VERTICES")
        return int(points) if isinstance(points, int) and points >= 0 else None

    @property
    def samples_in_place(self) -> bool:
        """A stored zip only: a deflated one's points are reached by inflating it from the start."""
        return self.header.get("_positions") is not None

    def sample(self, n_points: int, blocks: int) -> np.ndarray:
        with self.reading():
            offset, dtype = self.header["_positions"]  # a stored zip: the array's bytes, in place
            return sample_rows(self.path, offset, dtype, int(self.header["NB_VERTICES"]), n_points, blocks)

    @property
    def cacheable(self) -> bool:
        """A deflated zip only: a stored one's points are mapped where they lie already."""
        return not self.samples_in_place

    def read(self, progress: Progress | None, allocate: Allocate = allocate_in_memory) -> Packed:
        """trx-python parses and validates the file; the points stay memory-mapped (float32) or
        are converted once (float16/float64); the finiteness scan, chunk by chunk, is what
        pages them in, so it reports the progress. Given an ``allocate`` (a deflated zip being
        converted into the cache) the points are copied into it, chunk by chunk, and
        trx-python's inflated copy goes with its temporary folder."""
        from trx.trx_file_memmap import load as load_trx

        with self.reading(RuntimeError, zipfile.BadZipFile), library_warnings(self.source, self.warnings):
            trx = load_trx(str(self.path))
        try:
            with self.reading():
                sequence = trx.streamlines
                points = _trx_points(sequence._data)
                starts = np.array(sequence._offsets, dtype=np.int64).reshape(-1)
                lengths = np.array(sequence._lengths, dtype=np.int64).reshape(-1)
        finally:
            trx.close()  # our map (if any) stays valid; a compressed file's temporary folder goes
        if len(points) == 0:
            starts = lengths = np.zeros(0, np.int64)
        bad = count_not_finite(points, progress)
        if bad:
            raise DataError(self.path, f"{bad} points are not finite (NaN/inf)")
        if allocate is not allocate_in_memory:
            out = allocate(len(points))
            for first in range(0, len(points), COPY_ROWS):
                out[first: first + COPY_ROWS] = points[first: first + COPY_ROWS]
            points = out
        return points, starts, lengths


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
