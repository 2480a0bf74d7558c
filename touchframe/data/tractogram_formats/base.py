"""What every tractogram file format answers, so that nothing above it asks which format it has.

A format is one class (``TrkFormat``, ``TckFormat``, ``TrxFormat``…) in one module of this
package, listed once in the package's registry (``touchframe.data.tractogram_formats``). The
class owns what tells its files apart (``suffixes``; ``magic`` and ``sniff`` for a file whose
name says nothing) and, made on one file, what reading it takes: the header (read when the
object is made: the counts without the points), the point count the header and the file size
give, a sample of the points read in place for the checks, the full read, and the wording of
its errors (``cannot read as TRK: …``, one ``DataError`` line naming the file).

Why here and not in ``TractogramFile``: there, every one of these was a branch on the format's
name, and the suffixes were listed wherever files were told apart; a new format meant editing
all of them. Now it is one module and one line of the registry.
"""

from __future__ import annotations

import contextlib
import os
import struct
import zlib
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any, ClassVar

import numpy as np
from nibabel.streamlines import Field
from nibabel.streamlines.tractogram_file import DataError as NibabelDataError
from nibabel.streamlines.tractogram_file import HeaderError

from touchframe.data.errors import DataError
from touchframe.progress import Progress

READ_ERRORS: tuple[type[BaseException], ...] = (
    HeaderError, NibabelDataError, ValueError, TypeError, OSError, EOFError, struct.error, zlib.error,
    KeyError, IndexError, MemoryError,
)
"""What nibabel, numpy and the OS raise on a bad file, turned into one ``DataError`` line."""

Packed = tuple[np.ndarray, np.ndarray, np.ndarray]
"""(points (P, 3) float32 in RAS+ mm, starts (S,) int64, lengths (S,) int64)."""
Allocate = Callable[[int], np.ndarray]
"""Gives a reader its (rows, 3) float32 output (rows: its upper bound of the points): a fresh
array, or one mapped over a cache file being written (``touchframe.data.tractogram_cache``)."""


def allocate_in_memory(rows: int) -> np.ndarray:
    return np.empty((rows, 3), dtype=np.float32)


class TractogramFormat:
    """One file format; an instance is one file of it, its header read (``header``).

    ``warnings`` is the caller's list: the header's and the read's warnings are appended to it
    as one-line strings naming ``source`` (the path as the user gave it)."""

    name: ClassVar[str]
    """What ``scene check`` prints ("TRK") and errors say ("cannot read as TRK")."""
    suffixes: ClassVar[tuple[str, ...]]
    """Lower-case file name endings, with the dot (".trk")."""
    magic: ClassVar[bytes] = b""
    """The first bytes of every file of the format (b"": it has none; then ``sniff`` says no)."""

    def __init__(self, path: str | os.PathLike[str], source: str, warnings: list[str]) -> None:
        self.path = Path(path)
        self.source = source
        self.warnings = warnings
        self.header: dict[str, Any] = self.read_header()

    # -- telling the files apart (no file needed for the suffix) --------------------------------

    @classmethod
    def claims(cls, path: str | os.PathLike[str]) -> bool:
        """The file name ends in one of the format's suffixes (any case)."""
        name = Path(path).name.lower()
        return any(name.endswith(suffix) for suffix in cls.suffixes)

    @classmethod
    def sniff(cls, path: Path, head: bytes) -> bool:
        """The file's first bytes (``head``; the registry reads them once for every format) are
        this format's. ``path`` is there for a format whose magic is shared (a zip)."""
        return bool(cls.magic) and head.startswith(cls.magic)

    # -- what each format reads ------------------------------------------------------------------

    def read_header(self) -> dict[str, Any]:
        """The header, without the points; a ``DataError`` (``error``) when it cannot be read."""
        raise NotImplementedError

    def header_points(self, count: int) -> int | None:
        """Point count from the header (and the file size) of a file whose header promises
        ``count`` streamlines, or None when only a full read can tell."""
        raise NotImplementedError

    @property
    def samples_in_place(self) -> bool:
        """A sample of the points can be read without reading or inflating them all."""
        return True

    def sample(self, n_points: int, blocks: int) -> np.ndarray:
        """About ``n_points`` finite points (float32, RAS+ mm) in ``blocks`` evenly spaced runs."""
        raise NotImplementedError

    @property
    def cacheable(self) -> bool:
        """Worth converting into the packed cache: the points are not already mapped in place."""
        return True

    def read(self, progress: Progress | None, allocate: Allocate = allocate_in_memory) -> Packed:
        """Every point, packed; non-finite points are refused while reading (a ``DataError``).
        ``progress`` (when given) is called with the done fraction as the read goes; the points
        are written into ``allocate(rows)`` (a view of it is returned)."""
        raise NotImplementedError

    # -- shared by the formats -------------------------------------------------------------------

    @property
    def header_count(self) -> int | None:
        """Streamline count the header promises (None when it does not say)."""
        header = self.header
        value = header.get(Field.NB_STREAMLINES, header.get("count", header.get("NB_STREAMLINES")))
        try:
            count = int(value)
        except (TypeError, ValueError):
            return None
        return count if count > 0 else None

    def error(self, detail: str) -> DataError:
        """The format's one line for a file it cannot read: ``path: cannot read as TRK: detail``."""
        return DataError(self.path, f"cannot read as {self.name}: {detail}")

    @contextlib.contextmanager
    def reading(self, *also: type[BaseException]) -> Iterator[None]:
        """What the libraries, numpy and the OS raise inside (``READ_ERRORS`` and ``also``) as the
        format's ``error`` line; a ``DataError`` raised inside is already one and passes as it is."""
        try:
            yield
        except DataError:
            raise
        except (*READ_ERRORS, *also) as exc:
            raise self.error(describe(exc)) from None

    def __repr__(self) -> str:
        return f"{type(self).__name__}({self.source!r})"


def packed_starts(lengths: np.ndarray) -> np.ndarray:
    """Each streamline's first point, from the lengths of packed streamlines."""
    return np.concatenate(([0], np.cumsum(lengths)[:-1])) if lengths.size else lengths


def describe(exc: BaseException) -> str:
    """A library exception as the user's detail: truncation and absurd counts said plainly."""
    text = str(exc)
    if isinstance(exc, EOFError | struct.error) or any(
            hint in text for hint in ("buffer is too small", "multiple of element")):
        return f"the file ends too early (truncated?): {exc}"
    if isinstance(exc, MemoryError):
        return "the header asks for more memory than there is (corrupt counts?)"
    return str(exc) or type(exc).__name__
