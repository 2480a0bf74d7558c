"""The one error type of the data layer, and the one-line form of its warnings.

A user's file that cannot be used is a ``DataError``: ``str()`` is one line, ``path: what``,
so the CLI can print it as it is. Library exceptions (nibabel's, gzip's, zlib's, the OS's)
never escape this package: they are caught where a file is read and turned into one of these.
Problems that do not stop the scene (NaN voxels, single-point streamlines) are warnings: plain
one-line strings of the same ``path: what`` form, collected on the object that found them.
"""

from __future__ import annotations

import contextlib
import os
import warnings
from collections.abc import Iterator

from touchframe.console import UserError


class DataError(UserError):
    """A data or scene file that cannot be used; ``str()`` is one line: ``path: what``."""

    def __init__(self, path: str | os.PathLike[str], message: str) -> None:
        self.path = str(path)
        self.message = one_line(message)
        super().__init__(f"{self.path}: {self.message}")


def one_line(text: object, limit: int = 300) -> str:
    """Library messages can span lines (nibabel's often do); the user gets the gist on one."""
    words = " ".join(str(text).split())
    return words if len(words) <= limit else words[: limit - 1] + "…"


def warning(path: str | os.PathLike[str], message: str) -> str:
    """A warning line in the same form as a ``DataError``."""
    return f"{path}: warning: {one_line(message)}"


@contextlib.contextmanager
def library_warnings(path: str | os.PathLike[str], into: list[str]) -> Iterator[None]:
    """Turn what nibabel says through ``warnings`` into our one-line warnings in ``into``.

    Why: nibabel warns (multi-line, with a source location) about headers it repairs, e.g. a
    bad qfac or an unusual voxel order; the user should see that once, in our form, next to
    the file's other warnings, not as a Python warning on stderr.
    """
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        yield
    for item in caught:
        line = warning(path, f"nibabel: {item.message}")
        if line not in into:
            into.append(line)
