"""``touchframe cache list``: the cache root, each kind's size, and each tractogram entry."""

from __future__ import annotations

import argparse
import time

from touchframe.cache_dir import cache_dir, cache_root, usage


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """No options: every kind is listed (``touchframe.cache_dir.KINDS``)."""


def _age(seconds: float) -> str:
    for unit, size in (("d", 86400), ("h", 3600), ("min", 60)):
        if seconds >= size:
            return f"{seconds / size:.0f} {unit} ago"
    return "just now"


def run(args: argparse.Namespace) -> int:
    from touchframe.data import tractogram_cache

    print(f"cache: {cache_root()}")
    files, size = usage("meshes")
    print(f"meshes: {files} files, {size / 1e6:.1f} MB in {cache_dir('meshes')}")
    found = tractogram_cache.entries()
    total = sum(e.bytes for e in found)
    cap = tractogram_cache.default_cap(found)
    print(f"tractograms: {len(found)} entries, {total / 1e6:.1f} MB (cap {cap / 1e6:.0f} MB) in "
          f"{cache_dir('tractograms')}")
    now = time.time()
    for e in reversed(found):  # most recently used first
        what = f"{e.streamlines} streamlines" if e.streamlines is not None else "no pack"
        flags = ", indexed" if e.indexed else ""
        flags += ", in use" if e.in_use else ""
        used = _age(now - e.last_used)
        print(f"  {e.source or e.name}: {what}, {e.bytes / 1e6:.1f} MB, used {used}{flags}")
    return 0
