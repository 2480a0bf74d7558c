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
what is under it. Nothing here creates a folder; the writers do, when they write.
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

ENV = "TOUCHFRAME_CACHE_DIR"
KINDS = ("meshes", "tractograms")
"""The cache kinds, one folder each under the root."""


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


def usage(kind: str) -> tuple[int, int]:
    """(files, bytes) in one kind's folder (0, 0 when it does not exist)."""
    files = size = 0
    folder = cache_dir(kind)
    if folder.is_dir():
        for path in folder.iterdir():
            try:
                if path.is_file():
                    files += 1
                    size += path.stat().st_size
            except OSError:
                continue
    return files, size


def clear_files(kind: str) -> tuple[int, int]:
    """Remove every file of one kind's folder: (files, bytes) removed. For caches whose files
    are read whole (meshes): a process reading one has its bytes already."""
    files = size = 0
    folder = cache_dir(kind)
    if folder.is_dir():
        for path in folder.iterdir():
            try:
                n = path.stat().st_size
                path.unlink()
            except OSError:
                continue
            files += 1
            size += n
    return files, size
