"""TrackVis .trk (TrackVis, DSI Studio, DIPY): ``TrkFormat``, its points read in chunks with numpy.

A .trk stores its points in "voxmm" (voxel indices times voxel size, origin at a voxel corner)
after a 1000-byte header that begins with ``TRACK``. ``TrkFormat`` has nibabel parse the header
(counts, byte order, vox_to_ras) and reads the points here, in RAS+ mm as nibabel's load gives
them; ``scene check`` gets the point count from the header and the file size, and a sample.

Why not nibabel's reader: ``nibabel.streamlines.load(lazy_load=False)`` reads a .trk one
streamline at a time (a Python step and three small arrays per streamline) and packs the
arrays again, so the points are held twice while it packs. The layout is simple: after the
1000-byte header, per streamline an int32 point count ``n``, ``n`` rows of ``3 + n_scalars``
float32 and ``n_properties`` float32 (all in the header's byte order). We read fixed-size
chunks into one output array, keep only x, y, z and apply nibabel's own voxmm -> RAS+ mm
affine (``get_affine_trackvis_to_rasmm``, float32, applied as nibabel's ``apply_affine``
does: ``pts @ rzs.T`` in place, then ``+= trans``), so the points equal nibabel's reading.

Finding the streamlines in a chunk without a Python step each (``record_starts``): each
record's start follows from the one before (``next = start + 1 + n * row + n_properties``
words), a chain. Only a word whose int32 value is a count that fits in the chunk can start a
record: true starts, plus +0.0 and denormal floats (a coordinate in mm read as int32 is
about +-10^9). For those few candidates we compute their ``next`` and keep the chain that
begins at word 0 by pointer doubling (``log2`` rounds over the candidates, not over words).
A Python loop over the prefixes of a memory map is as fast but touches every page (the whole
file resident) and still yields no points; this walk holds the points and one chunk.

nibabel's rules are kept: ``n_streamlines`` 0 in the header means "read to the end"; a
header count stops the read there (bytes after it are ignored, as nibabel does; we report
how many); a file that ends inside a record is truncated; a file that ends at a record
boundary before the header's count is read as it is (the caller warns). A negative point
count is a corrupt file (nibabel fails on it with "negative dimensions").
"""

from __future__ import annotations

import os
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np
from nibabel.streamlines import Field
from nibabel.streamlines.trk import TrkFile, get_affine_trackvis_to_rasmm

from touchframe.data.errors import library_warnings, warning
from touchframe.data.tractogram_formats.base import (
    Allocate,
    Packed,
    TractogramFormat,
    allocate_in_memory,
    packed_starts,
)
from touchframe.fibers.tractogram import finite_rows
from touchframe.progress import Progress

CHUNK_WORDS = 1 << 22
"""Words (4 bytes) per read: 16 MB, ~13 000 streamlines of 100 points; the scratch stays small."""

AFFINE_ROWS = 1 << 14
"""Rows per in-place affine product (``dot(out=...)``, as nibabel's ``apply_affine``). Why so
few: OpenBLAS runs an sgemm this small (M * 3 * 3 below its multithreading threshold) on one
thread; a bigger one starts threads, which on a loaded 2-core machine wait for each other:
measured 1.3 M rows in 5 ms as 16 k-row calls against 200-290 ms as one call or 64 k-row
calls, bit for bit the same result (each row's product does not depend on the call)."""

NATIVE = "<" if sys.byteorder == "little" else ">"


class TrkError(ValueError):
    """The .trk data section is malformed; the message says how (one line)."""


@dataclass(frozen=True)
class TrkLayout:
    """What the data section's layout needs from nibabel's parsed header."""

    offset: int
    """Byte where the data begin (``_offset_data``: 1000)."""
    endian: str
    """'<' or '>' (nibabel's ``endianness`` field)."""
    n_scalars: int
    n_properties: int
    count: int
    """Streamlines the header promises; 0 = not recorded, read to the end of the file."""

    @classmethod
    def from_header(cls, header: dict[str, Any]) -> TrkLayout:
        endian = str(header[Field.ENDIANNESS])
        endian = {"=": NATIVE, "|": NATIVE}.get(endian, endian)
        layout = cls(int(header["_offset_data"]), endian, int(header[Field.NB_SCALARS_PER_POINT]),
                     int(header[Field.NB_PROPERTIES_PER_STREAMLINE]), int(header[Field.NB_STREAMLINES]))
        if layout.n_scalars < 0 or layout.n_properties < 0:
            raise TrkError(f"negative scalar/property counts in the header ({layout.n_scalars}, "
                           f"{layout.n_properties}): corrupt header")
        if layout.count < 0:
            raise TrkError(f"negative streamline count in the header ({layout.count}): corrupt header")
        return layout

    @property
    def row(self) -> int:
        """Words per point row (x, y, z and the scalars)."""
        return 3 + self.n_scalars

    def points_from_size(self, size: int) -> int | None:
        """Point count implied by the file size when the header has a count: data bytes =
        S * 4 * (1 + n_properties) + P * 4 * row. None when that is not a whole P >= 0 (no
        count, bytes after the records, a truncated file): then only a full read can tell."""
        if self.count <= 0:
            return None
        rest = size - self.offset - self.count * 4 * (1 + self.n_properties)
        if rest < 0 or rest % (4 * self.row):
            return None
        return rest // (4 * self.row)


def trk_affine(header: dict[str, Any]) -> np.ndarray:
    """nibabel's voxmm -> RAS+ mm affine for this header (float32 (4, 4)), exactly the one
    ``nib.streamlines.load`` applies (voxel sizes, half-voxel shift, voxel order, vox_to_ras)."""
    return get_affine_trackvis_to_rasmm(header)


class TrkPoints(NamedTuple):
    points: np.ndarray
    """(P, 3) float32 native, RAS+ mm."""
    lengths: np.ndarray
    """(S,) int64; a streamline may have 0 points (nibabel returns it; the caller drops it)."""
    ignored_bytes: int
    """Bytes after the header's count of streamlines (nibabel ignores them too)."""


def record_starts(words: np.ndarray, row: int, n_properties: int) -> np.ndarray:
    """Word indices of the records that chain from word 0 and lie whole in ``words``.

    ``words`` are int32 (native order). Empty when the record at word 0 does not fit. The
    candidates are the words whose value, as a point count, gives a record ending inside
    ``words``; true starts are among them and a spurious one (a +0.0 or denormal float) is
    never reached from word 0, because every record's ``next`` is a true start.
    """
    w = len(words)
    limit = (w - 1 - n_properties) // row
    if limit < 0:
        return np.zeros(0, np.int64)
    cand = np.flatnonzero(words.view(np.uint32) <= limit)  # negative counts are >= 2^31 as uint32
    nxt = cand + 1 + n_properties + words[cand].astype(np.int64) * row
    fits = nxt <= w
    cand, nxt = cand[fits], nxt[fits]
    if cand.size == 0 or cand[0] != 0:
        return np.zeros(0, np.int64)
    m = len(cand)
    at = np.searchsorted(cand, nxt)
    hit = cand[np.minimum(at, m - 1)] == nxt
    jump = np.append(np.where(hit, at, m), m)  # jump[i]: candidate after i; m: the chain ends
    member = np.zeros(m + 1, dtype=bool)
    member[0] = True
    while True:  # after round k the chain's first 2^(k+1) records are members
        targets = jump[np.flatnonzero(member[:m])]
        if (targets == m).all():
            break
        member[targets] = True
        jump = jump[jump]
    return cand[member[:m]]


def _points_of(floats: np.ndarray, starts: np.ndarray, lengths: np.ndarray, row: int,
               n_properties: int, end: int, out: np.ndarray) -> None:
    """x, y, z of the records at ``starts`` (ending at word ``end``) into ``out`` (k, 3)."""
    if row == 3:  # every word but the counts and the properties is a coordinate
        begin = int(starts[0])
        keep = np.ones(end - begin, dtype=bool)
        keep[starts - begin] = False
        if n_properties:
            first = starts - begin + 1 + lengths * 3
            keep[(first[:, None] + np.arange(n_properties)).reshape(-1)] = False
        np.compress(keep, floats[begin:end], out=out.reshape(-1))
        return
    total = int(lengths.sum())
    before = np.concatenate(([0], np.cumsum(lengths)[:-1]))
    rows = np.repeat(starts + 1 - before * row, lengths) + np.arange(total) * row
    out[:] = floats[rows[:, None] + np.arange(3)]


def read_trk_points(path: str | os.PathLike[str], header: dict[str, Any],
                    progress: Progress | None = None,
                    allocate: Allocate = allocate_in_memory) -> TrkPoints:
    """The streamlines of a .trk in RAS+ mm, as nibabel's eager load gives them, in chunks.

    ``header`` is nibabel's parsed header (``TrkFile._read_header``, or the ``header`` of a
    lazy ``nib.streamlines.load``). ``progress`` gets the read fraction after each chunk.
    Raises ``TrkError`` (one line) for a truncated or corrupt data section or non-finite points.
    """
    layout = TrkLayout.from_header(header)
    affine = trk_affine(header)
    identity = bool(np.all(affine == np.eye(4)))
    row, n_props = layout.row, layout.n_properties
    size = Path(path).stat().st_size
    data = size - layout.offset
    if data < 0:
        raise TrkError("the file ends before the data section (truncated?)")
    wanted = layout.count if layout.count > 0 else None
    out = allocate(data // (4 * row))  # points <= this; the tail stays unused
    words_dtype = np.dtype(layout.endian + "i4")
    buf = bytearray(min(CHUNK_WORDS, max(data // 4, 1)) * 4)
    lengths: list[np.ndarray] = []
    pos, n_points, n_streamlines, bad = layout.offset, 0, 0, 0
    with open(path, "rb") as f:
        while pos < size and (wanted is None or n_streamlines < wanted):
            left = size - pos
            if left < 4:
                raise TrkError(f"the file ends too early (truncated?): {left} bytes after streamline "
                               f"{n_streamlines}, inside a point count")
            words = _read_words(f, pos, buf, min(len(buf), left) // 4, words_dtype)
            first = int(words[0])
            if first < 0:
                raise TrkError(f"streamline {n_streamlines} has a negative point count ({first}): "
                               "corrupt file")
            need = 1 + first * row + n_props
            if 4 * need > left:
                raise TrkError(f"the file ends too early (truncated?): streamline {n_streamlines} "
                               f"needs {4 * need} bytes, {left} are left")
            if need > len(words):  # one streamline longer than a chunk: read it alone
                words = _read_words(f, pos, bytearray(4 * need), need, words_dtype)
            starts = record_starts(words, row, n_props)
            if wanted is not None and n_streamlines + len(starts) > wanted:
                starts = starts[: wanted - n_streamlines]
            counts = words[starts].astype(np.int64)
            end = int(starts[-1] + 1 + counts[-1] * row + n_props)
            k = int(counts.sum())
            block = out[n_points: n_points + k]
            _points_of(words.view(np.float32), starts, counts, row, n_props, end, block)
            if not identity:
                _to_rasmm(block, affine)  # as nibabel's apply_affine(inplace=True), in pieces
            bad += k - int(np.count_nonzero(finite_rows(block)))  # while the block is in cache
            lengths.append(counts)
            n_points += k
            n_streamlines += len(starts)
            pos += 4 * end
            if progress is not None:
                progress((pos - layout.offset) / max(data, 1))
    points = out[:n_points]
    if bad:
        raise TrkError(f"{bad} points are not finite (NaN/inf)")
    lens = np.concatenate(lengths) if lengths else np.zeros(0, np.int64)
    return TrkPoints(points, lens, size - pos)


def _read_words(f: Any, pos: int, buf: bytearray, w: int, dtype: np.dtype) -> np.ndarray:
    """``w`` words of the file at byte ``pos`` into ``buf``, as native int32."""
    f.seek(pos)
    if f.readinto(memoryview(buf)[: 4 * w]) != 4 * w:
        raise TrkError("the file ends too early (truncated?) while reading points")
    raw = np.frombuffer(buf, dtype=dtype, count=w)
    if dtype.byteorder not in ("=", "|", NATIVE):
        raw.byteswap(inplace=True)  # the bytes are native now
    return np.frombuffer(buf, dtype=np.int32, count=w)


WALK_MAX = 50_000
"""Streamlines up to which a sample walks every length prefix (one 4-byte read each, ~0.1 s)."""
SPAN_MAX_WORDS = 1 << 14
"""Longest span a resynchronising sample reads (64 kB; 1024 spans: 64 MB at most)."""


def sample_trk_points(path: str | os.PathLike[str], header: dict[str, Any], n_points: int,
                      blocks: int) -> np.ndarray:
    """About ``n_points`` points (float32, RAS+ mm) of a .trk in ``blocks`` evenly spaced runs.

    Why not the first streamlines: trackers write them in seed order, so the first 10^5
    points are one corner of the brain and the bounds and the inside-the-volumes share would
    be wrong. Evenly spaced runs need record starts in the middle of the file, found one of
    two ways:

    - up to ``WALK_MAX`` streamlines (few, so long ones), the length prefixes are walked by
      seeking from one to the next: exact, one small read per streamline;
    - beyond that, walking them would touch every page of the file (one prefix per ~1.2 kB:
      seconds for 10^6 streamlines), so each span is read at an arbitrary word and its
      records are found as the longest chain of at least two candidate records with a point
      count >= 1 (``record_starts``'s candidates: true starts, +0.0 and denormal floats). A
      wrong chain needs two or more denormal floats (below 1e-38 mm) at exactly the chained
      places, which tracker output does not hold. The first span starts at the data's first
      word, so it is exact; a span with no chain is skipped (and if every span is, the walk).

    Only the checks use this (bounds, inside share, framing); the full read walks the file
    from its start and diagnoses malformed data.
    """
    layout = TrkLayout.from_header(header)
    size = Path(path).stat().st_size
    data_words = (size - layout.offset) // 4
    per = max(1, n_points // max(blocks, 1))
    if data_words <= 0:
        return np.zeros((0, 3), np.float32)
    with open(path, "rb") as f:
        points = None
        if layout.count > WALK_MAX:
            points = _sample_spans(f, layout, data_words, per, blocks)
        if points is None:
            points = _sample_walk(f, layout, size, per, blocks)
    points = points[finite_rows(points)]
    _to_rasmm(points, trk_affine(header))
    return points


def _to_rasmm(points: np.ndarray, affine: np.ndarray) -> None:
    """nibabel's voxmm -> RAS+ mm in place, as ``read_trk_points`` applies it."""
    if np.all(affine == np.eye(4)):
        return
    for a in range(0, len(points), AFFINE_ROWS):
        part = points[a: a + AFFINE_ROWS]
        np.dot(part, affine[:3, :3].T, out=part)
        part += affine[:3, 3]


def _sample_spans(f: Any, layout: TrkLayout, data_words: int, per: int, blocks: int) -> np.ndarray | None:
    row, n_props = layout.row, layout.n_properties
    mean_record = data_words / max(layout.count, 1)
    span = int(min(data_words, SPAN_MAX_WORDS, per * row + 3 * mean_record + 1))
    dtype = np.dtype(layout.endian + "i4")
    parts = []
    for at in np.unique(np.linspace(0, data_words - span, num=max(1, blocks), dtype=np.int64)).tolist():
        f.seek(layout.offset + 4 * at)
        words = np.frombuffer(f.read(4 * span), dtype=dtype).astype(np.int32)
        chain = record_starts(words, row, n_props) if at == 0 else _longest_chain(words, row, n_props)
        if chain.size == 0:
            continue
        counts = words[chain].astype(np.int64)
        end = int(chain[-1] + 1 + counts[-1] * row + n_props)
        pts = np.empty((int(counts.sum()), 3), np.float32)
        _points_of(words.view(np.float32), chain, counts, row, n_props, end, pts)
        parts.append(pts[:per])
    return np.concatenate(parts) if len(parts) > 1 else None


def _sample_walk(f: Any, layout: TrkLayout, size: int, per: int, blocks: int) -> np.ndarray:
    row, n_props = layout.row, layout.n_properties
    count_dtype = np.dtype(layout.endian + "i4")
    offsets, counts = [], []
    pos = layout.offset
    while pos + 4 <= size and (layout.count <= 0 or len(counts) < layout.count):
        f.seek(pos)
        n = int(np.frombuffer(f.read(4), dtype=count_dtype)[0])
        end = pos + 4 * (1 + n * row + n_props)
        if n < 0 or end > size:
            break  # malformed from here: the full read says how
        offsets.append(pos + 4)
        counts.append(n)
        pos = end
    lengths = np.asarray(counts, np.int64)
    total = int(lengths.sum())
    if total == 0:
        return np.zeros((0, 3), np.float32)
    firsts = np.unique(np.linspace(0, max(total - per, 0), num=max(1, blocks), dtype=np.int64))
    ends = np.cumsum(lengths)
    value = np.dtype(layout.endian + "f4")
    parts = []
    for first in firsts.tolist():
        i = int(np.searchsorted(ends, first, side="right"))  # the streamline holding point `first`
        j = first - int(ends[i] - lengths[i])
        take = min(per, int(lengths[i]) - j)
        f.seek(offsets[i] + 4 * row * j)
        rows = np.frombuffer(f.read(4 * row * take), dtype=value).reshape(-1, row)
        parts.append(rows[:, :3].astype(np.float32))
    return np.concatenate(parts)


def _longest_chain(words: np.ndarray, row: int, n_properties: int) -> np.ndarray:
    """The longest chain (>= 2 records, point counts >= 1) of whole records in ``words``."""
    w = len(words)
    limit = (w - 1 - n_properties) // row
    if limit < 1:
        return np.zeros(0, np.int64)
    cand = np.flatnonzero((words >= 1) & (words <= limit))
    nxt = cand + 1 + n_properties + words[cand].astype(np.int64) * row
    fits = nxt <= w
    cand, nxt = cand[fits].tolist(), nxt[fits].tolist()
    index = {c: i for i, c in enumerate(cand)}
    depth = [1] * len(cand)
    for i in range(len(cand) - 1, -1, -1):  # next > start: later candidates are done first
        j = index.get(nxt[i])
        if j is not None:
            depth[i] = 1 + depth[j]
    if not depth or max(depth) < 2:
        return np.zeros(0, np.int64)
    i = depth.index(max(depth))
    chain = []
    while i is not None:
        chain.append(cand[i])
        i = index.get(nxt[i])
    return np.asarray(chain, np.int64)


WRITE_CHUNK = 1 << 16
"""Streamlines per write: bounded scratch."""


def write_trk(path: str | os.PathLike[str], points: np.ndarray, offsets: np.ndarray,
              header: dict[str, Any] | None = None) -> None:
    """Write a little-endian .trk (no scalars or properties) of packed RAS+ mm streamlines.

    Why our own writer: nibabel's ``TrkFile.save`` goes one streamline at a time (minutes at
    10^6); benchmarks and tests need big real files fast. The header is nibabel's own
    (``TrkFile.create_empty_header`` updated with ``header``), the points go to voxmm with
    nibabel's inverse affine, and the file is written to a temporary name and renamed.
    """
    from nibabel.streamlines.trk import get_affine_rasmm_to_trackvis

    path = Path(path)
    offsets = np.asarray(offsets, dtype=np.int64)
    n = len(offsets) - 1
    fields = TrkFile.create_empty_header()
    fields.update(header or {})
    fields[Field.NB_STREAMLINES] = n
    fields[Field.NB_SCALARS_PER_POINT] = 0
    fields[Field.NB_PROPERTIES_PER_STREAMLINE] = 0
    record = TrkFile._default_structarr(endianness="little")
    for key, value in fields.items():
        if key in record.dtype.names:
            record[key] = value
    to_voxmm = get_affine_rasmm_to_trackvis(fields)
    tmp = path.with_name(path.name + ".part")
    with open(tmp, "wb") as f:
        f.write(record.tobytes())
        for first in range(0, n, WRITE_CHUNK):
            last = min(first + WRITE_CHUNK, n)
            o = offsets[first: last + 1]
            lengths = np.diff(o)
            block = np.empty((int(o[-1] - o[0]) + len(lengths), 3), dtype="<f4")
            prefix = o[:-1] - o[0] + np.arange(len(lengths))  # row of each count
            keep = np.ones(len(block), dtype=bool)
            keep[prefix] = False
            pts = np.asarray(points[o[0]: o[-1]], np.float64)
            block[keep] = pts @ to_voxmm[:3, :3].T + to_voxmm[:3, 3]
            words = block.view("<i4")
            words[prefix, 0] = lengths  # the count takes one word; the row's other two are dropped
            flat = words.reshape(-1)
            drop = np.zeros(len(flat), dtype=bool)
            drop[(prefix * 3)[:, None] + np.array([1, 2])] = True
            f.write(flat[~drop].tobytes())
    os.replace(tmp, path)


class TrkFormat(TractogramFormat):
    """TrackVis .trk: nibabel's header parse, then ``read_trk_points`` and ``sample_trk_points``."""

    name = "TRK"
    suffixes = (".trk",)
    magic = TrkFile.MAGIC_NUMBER

    def read_header(self) -> dict[str, Any]:
        """nibabel's parse of the 1000-byte header (``TrkFile._read_header``: endianness, counts,
        vox_to_ras, voxel order, with its warnings) and nothing else: its lazy ``load`` would
        also read the first streamline."""
        size = self.path.stat().st_size
        if size < TrkFile.HEADER_SIZE:
            raise self.error(f"the file ends too early (truncated?): {size} bytes, the header alone is "
                             f"{TrkFile.HEADER_SIZE}")
        with self.reading():
            with open(self.path, "rb") as f:
                if not TrkFile.is_correct_format(f):
                    raise self.error("no 'TRACK' magic number (not a TrackVis file?)")
            with library_warnings(self.source, self.warnings):
                header = TrkFile._read_header(str(self.path))
            TrkLayout.from_header(header)
        return header

    def header_points(self, count: int) -> int | None:
        """(data bytes - S * 4 * (1 + n_properties)) / (4 * (3 + n_scalars)), when that is whole."""
        return TrkLayout.from_header(self.header).points_from_size(self.path.stat().st_size)

    def sample(self, n_points: int, blocks: int) -> np.ndarray:
        with self.reading():
            return sample_trk_points(self.path, self.header, n_points, blocks)

    def read(self, progress: Progress | None, allocate: Allocate = allocate_in_memory) -> Packed:
        with self.reading():
            points, lengths, ignored = read_trk_points(self.path, self.header, progress, allocate)
        if ignored:
            self.warnings.append(warning(self.source, f"{ignored} bytes after the header's "
                                                      f"{len(lengths)} streamlines are ignored"))
        return points, packed_starts(lengths), lengths
