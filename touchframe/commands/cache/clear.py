"""``touchframe cache clear``: remove the cached meshes and tractograms (an entry in use stays)."""

from __future__ import annotations

import argparse

from touchframe.cache_dir import KINDS, cache_dir, clear_files


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--kind", choices=KINDS, action="append", default=None,
                        help="clear only this kind (repeatable; default: every kind)")


def run(args: argparse.Namespace) -> int:
    from touchframe.data import tractogram_cache

    for kind in args.kind or KINDS:
        if kind == "tractograms":
            before = len(tractogram_cache.entries())
            n, freed = tractogram_cache.clear()
            kept = before - n
            note = f" ({kept} in use, kept)" if kept else ""
            print(f"tractograms: removed {n} entries, {freed / 1e6:.1f} MB{note} from {cache_dir(kind)}")
        else:
            n, freed = clear_files(kind)
            print(f"{kind}: removed {n} files, {freed / 1e6:.1f} MB from {cache_dir(kind)}")
    return 0
