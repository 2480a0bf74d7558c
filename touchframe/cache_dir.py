"""Where every on-disk cache of the project lives: one rule, one folder per kind.

Why one rule: the mesh cache had its own (``$TOUCHFRAME_CACHE_DIR`` *was* the mesh folder), and
the tractogram cache would have needed another; a user clearing, moving or measuring "the
cache" must find one folder. The root is ``$TOUCHFRAME_CACHE_DIR``, else
``$XDG_CACHE_HOME/touchframe`` (honoured on every OS: a user who sets it means it), else the
platform's default (``~/.cache/touchframe`` on Linux, ``~/Library/Caches/touchframe`` on macOS,
``%LOCALAPPDATA%\\touchframe\\Cache`` on Windows). Each kind has its folder under it
(``KINDS``): ``meshes/`` (iso-surface meshes and smoothed masks, ``renderers.isosurface``; the
framing points of what a scene shows, ``touchframe.data.shown``) and
``tractograms/`` (packed tractograms and their selection index, ``touchframe.data.tractogram_cache``).

This is core: the renderers import it, the application's ``touchframe cache`` lists and clears
what is under it. Nothing here creates a folder; the writers do, when they write. ``file_digest``
is the one whole-file hash the caches key on (the tractogram cache's ``--verify``, the scene's
sourced volumes).
"""

from __future__ import annotations

import hashlib
import os
import sys
from collections.abc import Iterator
from pathlib import Path

ENV = "TOUCHFRAME_CACHE_DIR"
KINDS = ("meshes", "tractograms")
"""The cache kinds, one folder each under the root."""
HASH_CHUNK = 1 << 23
"""Bytes read at a time by ``file_digest``."""


def platform_default() -> Path:
    """The OS's per-user cache folder for touchframe (used when neither variable is set)."""
    home = Path.home()
    if sys.platform == "darwin":
        return home / "Library" / "Caches" / "touchframe"
    if sys.platform.startswith("win"):
        base = os.environ.get("LOCALAPPDATA")
        return (Path(base) if base else home / "AppData" / "Local") / "touchframe" / "Cache"
    return home / ".cache" / "touchframe"


def cache_root() -> Path:
    """``$TOUCHFRAME_CACHE_DIR``, else ``$XDG_CACHE_HOME/touchframe``, else ``platform_default()``."""
    if os.environ.get(ENV):
        return Path(os.environ[ENV])
    if os.environ.get("XDG_CACHE_HOME"):
        return Path(os.environ["XDG_CACHE_HOME"]) / "touchframe"
    return platform_default()


def cache_dir(kind: str) -> Path:
    """The folder of one kind of cache (``KINDS``), under ``cache_root()``; not created here."""
    if kind not in KINDS:
        raise ValueError(f"unknown cache kind {kind!r} (one of {', '.join(KINDS)})")
    return cache_root() / kind


def file_digest(path: str | os.PathLike[str]) -> bytes:
    """16-byte BLAKE2b of every byte of the file at ``path`` (unkeyed)."""
    h = hashlib.blake2b(digest_size=16)
    with open(path, "rb") as f:
        while chunk := f.read(HASH_CHUNK):
            h.update(chunk)
    return h.digest()


def _sized(kind: str, only_files: bool) -> Iterator[tuple[Path, int]]:
    """(path, bytes) of each entry of one kind's folder whose size can be read (none when the
    folder does not exist); with ``only_files``, of the regular files (links followed) only."""
    folder = cache_dir(kind)
    if not folder.is_dir():
        return
    for path in folder.iterdir():
        try:
            if only_files and not path.is_file():
                continue
            size = path.stat().st_size
        except OSError:
            continue
        yield path, size


def usage(kind: str) -> tuple[int, int]:
    """(files, bytes) in one kind's folder (0, 0 when it does not exist)."""
    files = size = 0
    for _, n in _sized(kind, only_files=True):
        files += 1
        size += n
    return files, size


def clear_files(kind: str) -> tuple[int, int]:
    """Remove every file of one kind's folder: (files, bytes) removed. For caches whose files
    are read whole (meshes): a process reading one has its bytes already."""
    files = size = 0
    for path, n in _sized(kind, only_files=False):
        try:
            path.unlink()
        except OSError:
            continue
        files += 1
        size += n
    return files, size
