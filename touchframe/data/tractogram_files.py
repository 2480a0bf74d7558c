"""Tractogram files as ``Tractogram``, whatever their format: ``TractogramFile``.

Why one class over the formats: the scene, ``scene check`` and the app ask the same of every
tractogram file (its counts, a sample of its points for the checks, all its points once) and
get the same warnings. What differs by format (where the counts are, how the points are read
and sampled, how a bad file is worded) is asked of the file's format class
(``touchframe.data.tractogram_formats``: the registry picks it by suffix, then by content).
Every format ends in RAS+ millimetres, the world of the NIfTI volumes.

Why lazy: ``TractogramFile.from_path`` reads the header (format, streamline count, and for
.tck/.trk/.trx the point count from the header and the file size); the points are read once,
on first use of ``tractogram``. ``scene check`` on a big file uses the header and a sample
(``facts``, ``check_points``), never the full read.

Why a cache: a .tck, a .trk or a deflated .trx is parsed once (``touchframe.data.tractogram_cache``):
the first read writes its points into a packed entry as it goes, later opens map it (no parse,
file-backed pages instead of private memory); a stored .trx is mapped in place already.

Checks, one line each: a file that cannot be read is a ``DataError``; an empty tractogram,
single-point streamlines and points outside every volume of the scene (the classic
voxel-vs-mm mix-up) are warnings.
"""

from __future__ import annotations

import contextlib
import os
from collections.abc import Sequence
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path
from typing import Any

import numpy as np

from touchframe.data import tractogram_cache, tractogram_formats
from touchframe.data.errors import DataError, warning
from touchframe.data.tractogram_formats.base import TractogramFormat
from touchframe.fibers.tractogram import Tractogram
from touchframe.progress import Progress, TerminalBar

CHECK_SAMPLE_POINTS = 100_000
"""Points a check reads from a file bigger than this (else all): the inside-the-volumes share
and the bounds of 10^5 points are good to a percent and a few mm, read in milliseconds."""
CHECK_BLOCKS = 1024
"""Evenly spaced runs the sample is read in (each ~100 points: a streamline or two)."""

OUTSIDE_WARN_FRACTION = 0.05
"""Warn when more than this share of the points lies outside every volume of the scene."""


class TractogramFile:
    """A tractogram file: header facts at once, points on first use of ``tractogram``."""

    def __init__(self, path: str | os.PathLike[str], verify: bool | None = None) -> None:
        self.path = Path(path)
        self.verify = tractogram_cache.verify_requested() if verify is None else verify
        """Hash every byte before trusting a cache entry (``--verify``)."""
        self.cache_entry: tractogram_cache.PackedEntry | None = None
        """The mapped cache entry the points come from, once read (None: read from the file)."""
        self.source = str(path)
        self.warnings: list[str] = []
        self.progress: Progress | None = None
        """Called with the read fraction while the points are read (a terminal bar, the app's line)."""
        file_format = tractogram_formats.format_of(path)
        self.format = file_format.name
        if not self.path.exists():
            raise DataError(path, "no such file")
        if self.path.is_dir():
            raise DataError(path, "is a directory, not a tractogram file")
        self.reader: TractogramFormat = file_format(self.path, self.source, self.warnings)
        """The file in its format: the header, the sample, the full read, the error wording."""
        self.header: dict[str, Any] = self.reader.header

    @classmethod
    def from_path(cls, path: str | os.PathLike[str], verify: bool | None = None) -> TractogramFile:
        return cls(path, verify)

    @property
    def header_count(self) -> int | None:
        """Streamline count the header promises (None when it does not say)."""
        return self.reader.header_count

    @cached_property
    def tractogram(self) -> Tractogram:
        """All streamlines in RAS+ mm, packed; read once. Warnings go to ``self.warnings``.

        ``self.progress`` (when set) is called with the done fraction while the points are read
        (.tck and .trk per chunk read, .trx per chunk of the finiteness scan that pages the
        memory-mapped points in). Without one, a read that
        takes over a second draws a bar on stderr when it is a terminal (``TerminalBar``).

        A cached file is mapped from its entry instead (its warnings as when it was read); an
        uncached one is read into a new entry where the cache can take it (else into memory)."""
        writer = None
        if self.cacheable and not tractogram_cache.available():
            tractogram_cache.say_off()
        elif self.cacheable:
            identity = None  # taken once for the lookup and the conversion (None: each tries again)
            with contextlib.suppress(OSError):
                identity = tractogram_cache.Identity.of(self.path)
            entry = tractogram_cache.open_entry(self.path, self.verify, identity)
            if entry is not None:
                self.cache_entry = entry
                self.warnings.extend(entry.warnings)
                return entry.tractogram
            with contextlib.suppress(tractogram_cache.CacheFull, OSError):
                writer = tractogram_cache.PackWriter(self.path, self.verify, identity)
        before = len(self.warnings)
        verb = "converting" if writer is not None else "reading"
        bar = TerminalBar(f"{verb} {self.path.name}") if self.progress is None else None
        progress = self.progress or bar
        if writer is not None:
            progress = writer.hearing(progress)
        try:
            if progress is not None:
                progress(0.0)
            try:
                data, starts, lengths = (self.reader.read(progress, writer.allocate) if writer is not None
                                         else self.reader.read(progress))
            except tractogram_cache.CacheFull:  # warned; read as without a cache
                writer = None
                data, starts, lengths = self.reader.read(progress)
            if progress is not None:
                progress(1.0)
        except BaseException:
            if writer is not None:
                writer.abandon()
            raise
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
            del data, starts, lengths, empty  # the offsets replace them (240 MB at 10^7 streamlines)
        except ValueError as exc:
            if writer is not None:
                writer.abandon()
            raise DataError(self.path, f"inconsistent streamline data: {exc}") from None
        self._check(tractogram)
        if self.mapped_in_place:
            return tractogram_cache.mapped_in_place(self.path, tractogram, self.verify)
        if writer is not None:
            entry = writer.finish(tractogram, self.warnings[before:])
            if entry is not None:  # the same points, mapped read-only from the renamed entry
                self.cache_entry = entry
                return entry.tractogram
        return tractogram

    @property
    def cacheable(self) -> bool:
        """Read through the packed cache: a format that is not mapped in place, a file big
        enough to be worth it (``tractogram_cache.MIN_FILE_BYTES``)."""
        return self._big and self.reader.cacheable

    @property
    def mapped_in_place(self) -> bool:
        """Points mapped from the file as it is (a stored .trx), big enough that what is derived
        from them (display order, index) is kept in the cache (``tractogram_cache.mapped_in_place``)."""
        return self._big and not self.reader.cacheable and tractogram_cache.available()

    @property
    def _big(self) -> bool:
        """Big enough to be worth a cache entry (``tractogram_cache.MIN_FILE_BYTES``)."""
        try:
            return self.path.stat().st_size >= tractogram_cache.MIN_FILE_BYTES
        except OSError:
            return False

    @property
    def loaded(self) -> bool:
        """The points have been read (``tractogram`` was used)."""
        return "tractogram" in self.__dict__

    # -- what a check needs, from the header where the file is big -------------------------

    @property
    def header_points(self) -> int | None:
        """Point count from the header (and the file size), or None when it cannot tell
        (``TractogramFormat.header_points``; never without a streamline count)."""
        count = self.header_count
        return None if count is None else self.reader.header_points(count)

    @property
    def reads_sample(self) -> bool:
        """A check samples the points instead of reading them: a file with more than
        ``CHECK_SAMPLE_POINTS`` points by its header whose format can sample it in place.
        Smaller files, a .trk without a streamline count and a compressed .trx are read whole.
        The same sample whether or not the points were read since, so the checks and the
        framing do not depend on what ran first."""
        if not self.reader.samples_in_place:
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
            self.__dict__["_sample"] = self.reader.sample(CHECK_SAMPLE_POINTS, CHECK_BLOCKS)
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
