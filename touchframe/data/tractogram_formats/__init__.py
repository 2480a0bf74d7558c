"""The tractogram file formats, one module and one class each, and the registry that lists them.

Modules: ``base`` (``TractogramFormat``, what every format answers), ``trk`` (TrackVis),
``tck`` (MRtrix; its chunk parse compiled in ``tck_parse``), ``trx`` (TRX, stored or
deflated zip). ``FORMATS`` below is the one list of them: whatever tells tractogram files
apart (``TractogramFile``, the command line's data files, help texts) asks it, so a new format
is one new module and one line here.

Which format a file is (``format_of``): its suffix first, the name the user gave it, as
nibabel's image classes do; where several formats claim the suffix, or none does (a file named
``tracts``), its first bytes (each class's ``sniff``). A file neither tells apart is one
``DataError`` line listing the suffixes.
"""

from __future__ import annotations

import os
from pathlib import Path

from touchframe.data.errors import DataError
from touchframe.data.tractogram_formats.base import TractogramFormat
from touchframe.data.tractogram_formats.tck import TckFormat
from touchframe.data.tractogram_formats.trk import TrkFormat
from touchframe.data.tractogram_formats.trx import TrxFormat

FORMATS: list[type[TractogramFormat]] = [TrkFormat, TckFormat, TrxFormat]
"""Every tractogram format, in the order the suffixes are listed to the user."""

SNIFF_BYTES = 64
"""The file's first bytes every ``sniff`` is given (the longest magic is 13)."""


def suffixes() -> tuple[str, ...]:
    """Every format's suffixes, in ``FORMATS`` order (".trk", ".tck", ".trx")."""
    return tuple(suffix for file_format in FORMATS for suffix in file_format.suffixes)


def suffix_text(last: str = ", ") -> str:
    """The suffixes for a message: ".trk, .tck, .trx", or with ``last=" or "`` ".trk, .tck or .trx"."""
    *rest, final = suffixes()
    return f"{', '.join(rest)}{last}{final}" if rest else final


def by_suffix(path: str | os.PathLike[str]) -> type[TractogramFormat] | None:
    """The format whose suffix ends the file's name, None when none does. Where several claim
    it, the one whose ``sniff`` the file's first bytes pass, else the first of them."""
    claimed = [file_format for file_format in FORMATS if file_format.claims(path)]
    if len(claimed) > 1:
        return by_content(path, claimed) or claimed[0]
    return claimed[0] if claimed else None


def by_content(path: str | os.PathLike[str],
               among: list[type[TractogramFormat]] | None = None) -> type[TractogramFormat] | None:
    """The format (of ``among``, default all) whose ``sniff`` the file's first bytes pass; None
    when none does, or the file cannot be read."""
    path = Path(path)
    try:
        with open(path, "rb") as f:
            head = f.read(SNIFF_BYTES)
    except OSError:
        return None
    return next((file_format for file_format in among or FORMATS if file_format.sniff(path, head)), None)


def format_of(path: str | os.PathLike[str]) -> type[TractogramFormat]:
    """The format of the file at ``path``: by suffix, then by content; a ``DataError`` naming
    the file when neither tells (a file that does not exist is known by its suffix only)."""
    found = by_suffix(path) or by_content(path)
    if found is None:
        suffix = Path(path).suffix.lower()
        raise DataError(path, f"not a tractogram file ({suffix_text(' or ')} expected, got "
                              f"{suffix or 'no extension'!r})")
    return found
