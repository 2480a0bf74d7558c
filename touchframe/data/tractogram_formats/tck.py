"""MRtrix .tck: ``TckFormat``; its points read in chunks with numpy, where the header says they are.

A .tck (a text header that begins ``mrtrix tracks``, then float32 triplets) stores RAS+ mm
("scanner" space) already. ``scene check`` gets the point count from the header's streamline
count and the file size (rows - delimiters - end marker), and the bounds from a sample.

Why not nibabel's reader: ``nibabel.streamlines.load`` yields one array per streamline from
a generator and packs them again (a Python step per streamline, and the points held twice
while it packs), slow and twice the memory for a whole-brain tractogram. The file is already
packed: float32 triplets, a NaN row after each streamline, an ``inf`` row at the end. So we
read fixed-size chunks into one output array, drop the delimiter rows and count the points
between them: one pass, the points held once (plus one chunk), a progress callback per chunk.

nibabel still parses the header (``TckFile._read_header``: ``_offset_data``, ``_dtype``,
``count``) and its rules are kept: a delimiter is a row that is NaN in all three columns;
empty streamlines (two delimiters in a row) are skipped; the data must end with one
``inf inf inf`` row right after a delimiter; a byte count that is not whole rows is a
truncated file. A row with a NaN or inf that is not a delimiter (or the end marker) is a
point nibabel would return as such, and our ``Tractogram`` refuses it: it is reported as
non-finite points here. The equality with nibabel's reading is tested on nibabel's packaged
files and on files written by nibabel (tests/test_data_tck.py).
"""

from __future__ import annotations

import os
from collections.abc import Iterable, Iterator
from pathlib import Path
from typing import Any

import nibabel as nib
import numpy as np
from nibabel.streamlines.tck import TckFile

from touchframe.data.errors import library_warnings
from touchframe.data.tractogram_formats.base import (
    Allocate,
    Packed,
    TractogramFormat,
    allocate_in_memory,
    packed_starts,
)
from touchframe.fibers.tractogram import finite_rows
from touchframe.progress import Progress

CHUNK_ROWS = 1 << 20
"""Rows (12 bytes each) per read: 12 MB, a few ms of numpy work; the scratch stays small."""


class TckError(ValueError):
    """The .tck data section is malformed; the message says how (one line)."""


def data_rows(path: str | os.PathLike[str], offset: int, itemsize: int = 4) -> int:
    """Whole rows (x, y, z) after the header: the upper bound of points + delimiters + end."""
    return max(0, (Path(path).stat().st_size - offset) // (3 * itemsize))


COMPILED_FROM_BYTES = 32 << 20
"""Data sections this big are parsed by the compiled loop (``tck_parse``); smaller ones by
``parse_rows_numpy``. Why two: loading numba and its cached loop costs ~1 s of a process's
start (its registries, BLAS lookup), ten times the numpy parse of the sample's bundles, and it
would sit in front of the explorer's first frame; from tens of MB on, the one compiled pass wins
(the numpy form makes ~10 passes over each chunk: 9.4 s against 1.8 s at 10^6 streamlines)."""


def parse_rows_numpy(rows: np.ndarray, out: np.ndarray, at: int, run: int,
                     lengths: np.ndarray) -> tuple[int, int, int, int]:
    """``tck_parse.parse_rows`` in numpy, the same rules row for row and the same returns:
    finite rows (``finite_rows``) are points, copied to ``out[at:]``; a row NaN in all three
    columns ends a streamline (empty ones skipped, as nibabel); any other row is a point that is
    not finite (counted). ``run``: points since the last delimiter, carried across chunks."""
    finite = finite_rows(rows)
    k = int(np.count_nonzero(finite))
    if k == len(rows):
        out[at: at + k] = rows
        return at + k, run + k, 0, 0
    np.compress(finite, rows, axis=0, out=out[at: at + k])
    other = np.flatnonzero(~finite)
    marks = other[np.isnan(rows[other]).all(axis=1)]
    bad = len(other) - len(marks)
    n_lengths = 0
    if marks.size:
        before = np.cumsum(finite)[marks]  # finite rows up to each delimiter
        counts = np.diff(np.concatenate(([0], before)))
        counts[0] += run
        counts = counts[counts > 0]
        n_lengths = len(counts)
        lengths[:n_lengths] = counts
        run = k - int(before[-1])
    else:
        run += k
    return at + k, run, n_lengths, bad


def read_tck_points(path: str | os.PathLike[str], offset: int, dtype: np.dtype,
                    progress: Progress | None = None,
                    allocate: Allocate = allocate_in_memory) -> tuple[np.ndarray, np.ndarray]:
    """(points (P, 3) float32 native, lengths (S,) int64) of a .tck's data section.

    ``offset`` and ``dtype`` are the header's (``_offset_data``, ``_dtype``: '<f4' or '>f4').
    Raises ``TckError`` for a truncated file, a missing end marker, data after it, or points
    that are not finite.
    """
    dtype = np.dtype(dtype)
    size = Path(path).stat().st_size - offset
    if size >= COMPILED_FROM_BYTES:
        from touchframe.data.tractogram_formats.tck_parse import parse_rows  # numba: big reads only
    else:
        parse_rows = parse_rows_numpy
    row_bytes = 3 * dtype.itemsize
    if size < 0:
        raise TckError("the file ends before its header's data offset (truncated?)")
    if size % row_bytes:
        raise TckError(f"the file ends too early (truncated?): {size} data bytes are not whole "
                       f"points of {row_bytes} bytes")
    rows = size // row_bytes - 1  # the last row must be the end marker
    with open(path, "rb") as f:
        if rows < 0:
            raise TckError("the file ends too early (truncated?): no end-of-file marker 'inf inf inf'")
        f.seek(offset + rows * row_bytes)
        if not np.isinf(np.frombuffer(f.read(row_bytes), dtype=dtype)).all():
            raise TckError("the file ends too early (truncated?): no end-of-file marker 'inf inf inf'")
        f.seek(offset)
        out = allocate(rows)  # points ≤ rows; the tail stays unused
        chunk = np.empty((max(1, min(CHUNK_ROWS, rows)), 3), dtype=dtype)
        lengths: list[np.ndarray] = []
        n_points = run = done = bad = 0  # run: points since the last delimiter, across chunks
        scratch = np.empty(len(chunk), np.int64)  # a chunk's streamline lengths
        while done < rows:
            n = min(len(chunk), rows - done)
            view = chunk[:n]
            if f.readinto(memoryview(view).cast("B")) != n * row_bytes:
                raise TckError("the file ends too early (truncated?) while reading points")
            if view.dtype != out.dtype:  # big-endian: to native once, then as below
                view = view.astype(np.float32)
            n_points, run, k, not_finite = parse_rows(view, out, n_points, run, scratch)
            bad += not_finite
            if k:
                lengths.append(scratch[:k].copy())
            done += n
            if progress is not None:
                progress(done / max(rows, 1))
    if bad:
        raise TckError(f"{bad} points are not finite (NaN/inf)")
    if run:
        raise TckError("expecting a streamline delimiter (NaN row) before the end-of-file marker "
                       "'inf inf inf' (truncated?)")
    lens = np.concatenate(lengths) if lengths else np.zeros(0, np.int64)
    return out[:n_points], lens.astype(np.int64)


WRITE_CHUNK = 1 << 16
"""Streamlines per write: bounded scratch (points + one delimiter row each)."""


def write_tck(path: str | os.PathLike[str], points: np.ndarray, offsets: np.ndarray) -> None:
    """Write a Float32LE .tck (MRtrix's layout, as nibabel writes it) of packed streamlines.

    ``points`` (P, 3), ``offsets`` (S + 1,) as in ``touchframe.fibers.Tractogram``. Why our
    own writer: nibabel's ``TckFile.save`` goes one streamline at a time (minutes at 10^6);
    benchmarks and tests need big real files fast. Written to a temporary name and renamed,
    so a reader never sees half a file.
    """
    offsets = np.asarray(offsets, dtype=np.int64)
    n = len(offsets) - 1

    def blocks() -> Iterator[tuple[np.ndarray, np.ndarray]]:
        for first in range(0, n, WRITE_CHUNK):
            o = offsets[first: min(first + WRITE_CHUNK, n) + 1]
            yield points[o[0]: o[-1]], np.diff(o)

    write_tck_blocks(path, n, blocks())


def write_tck_blocks(path: str | os.PathLike[str], n_streamlines: int,
                     blocks: Iterable[tuple[np.ndarray, np.ndarray]]) -> None:
    """``write_tck`` from (points, lengths) blocks, so a file bigger than memory can be written
    (``touchframe bench scale`` at 10^7 streamlines: 12 GB); the count, in the header, must be
    known first. Raises ValueError (and leaves no file) if the blocks hold another count."""
    path = Path(path)
    lines = ["mrtrix tracks", f"count: {n_streamlines:010d}", "datatype: Float32LE"]
    body = "\n".join(lines) + "\nfile: . {offset}\nEND\n"
    offset = len(body.format(offset=0))
    while len(body.format(offset=offset)) != offset:
        offset = len(body.format(offset=offset))
    tmp = path.with_name(path.name + ".part")
    written = 0
    try:
        with open(tmp, "wb") as f:
            f.write(body.format(offset=offset).encode("ascii"))
            for points, lengths in blocks:
                lengths = np.asarray(lengths, dtype=np.int64)
                block = np.full((len(points) + len(lengths), 3), np.nan, dtype="<f4")
                rows = np.arange(len(points)) + np.repeat(np.arange(len(lengths)), lengths)
                block[rows] = points
                f.write(block.tobytes())
                written += len(lengths)
            f.write(np.full(3, np.inf, dtype="<f4").tobytes())
        if written != n_streamlines:
            raise ValueError(f"{written} streamlines written, the header says {n_streamlines}")
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)


def sample_tck_points(path: str | os.PathLike[str], offset: int, dtype: np.dtype, n_points: int,
                      blocks: int) -> np.ndarray:
    """About ``n_points`` finite points (float32) of a .tck in ``blocks`` evenly spaced runs
    (``sample_rows``); delimiters and the end marker are dropped with the other non-finite rows,
    and malformed data is not diagnosed here (the full read does that)."""
    dtype = np.dtype(dtype)
    return sample_rows(path, offset, dtype, data_rows(path, offset, dtype.itemsize), n_points, blocks)


def sample_rows(path: str | os.PathLike[str], offset: int, dtype: np.dtype, rows: int, n_points: int,
                blocks: int) -> np.ndarray:
    """About ``n_points`` finite (x, y, z) rows (float32) of the ``rows`` packed ``dtype`` triplets
    at byte ``offset`` of a file, in ``blocks`` evenly spaced runs: a .tck's data section, or a
    stored .trx's positions array inside its zip.

    Why runs and not single rows: each run is one read of ~``n_points / blocks`` rows, so a
    sample of a 1.2 GB file costs ``blocks`` small reads. A run never reads past ``rows``.
    """
    dtype = np.dtype(dtype)
    row_bytes = 3 * dtype.itemsize
    per = max(1, n_points // max(blocks, 1))
    starts = np.unique(np.linspace(0, max(rows - per, 0), num=max(1, min(blocks, rows // per or 1)),
                                   dtype=np.int64))
    parts = []
    with open(path, "rb") as f:
        for start in starts.tolist():
            f.seek(offset + start * row_bytes)
            raw = f.read(max(0, min(per, rows - start)) * row_bytes)
            block = np.frombuffer(raw[: len(raw) // row_bytes * row_bytes], dtype=dtype).reshape(-1, 3)
            parts.append(block[finite_rows(block)].astype(np.float32))
    return np.concatenate(parts) if parts else np.zeros((0, 3), np.float32)


class TckFormat(TractogramFormat):
    """MRtrix .tck: nibabel's header parse, then ``read_tck_points`` and ``sample_tck_points``."""

    name = "TCK"
    suffixes = (".tck",)
    magic = TckFile.MAGIC_NUMBER

    def read_header(self) -> dict[str, Any]:
        """nibabel's header (``count``, ``_offset_data``, ``_dtype``, with its warnings)."""
        with self.reading(), library_warnings(self.source, self.warnings):
            lazy = nib.streamlines.load(self.path, lazy_load=True)
        return dict(lazy.header)

    @property
    def data(self) -> tuple[int, np.dtype]:
        """Where the data section begins and its datatype (nibabel's ``_offset_data``, ``_dtype``)."""
        return int(self.header["_offset_data"]), self.header["_dtype"]

    def header_points(self, count: int) -> int | None:
        """Data rows - delimiters - end marker."""
        points = data_rows(self.path, self.data[0]) - count - 1
        return points if points >= count else None

    def sample(self, n_points: int, blocks: int) -> np.ndarray:
        with self.reading():
            return sample_tck_points(self.path, *self.data, n_points, blocks)

    def read(self, progress: Progress | None, allocate: Allocate = allocate_in_memory) -> Packed:
        with self.reading():
            points, lengths = read_tck_points(self.path, *self.data, progress, allocate)
        return points, packed_starts(lengths), lengths
