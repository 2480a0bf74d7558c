"""``touchframe scene new FILE… [--out SCENE.toml]``: the TOML scene that data files make, to edit.

It is the files' scene written back (``touchframe.data.to_toml``): reading it again gives the
same contexts, objects and tractograms, so a user starts from what the command line showed.

Every file is read as ``touchframe scene check`` reads it (``check.report``: the voxels, the
surface's triangles, the tractogram's points) before anything is written: opening the headers
alone would write a scene for a ``junk.gii`` that is no GIfTI, and the user would hear of it
only in front of the wall. The first bad file is one line and exit 2, and no TOML is written.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from touchframe.commands.scene.check import report
from touchframe.console import UserError
from touchframe.data.from_toml import load_scene
from touchframe.data.to_toml import scene_toml


def add_arguments(parser: argparse.ArgumentParser) -> None:
    from touchframe.data.scene_args import add_scene_arguments  # stdlib only

    add_scene_arguments(parser, dest="scene_file", nargs="+")
    parser.add_argument("--out", default=None, help="TOML file to write (default: print it)")


def run(args: argparse.Namespace) -> int:
    """Write (or print, without ``--out``) the TOML scene that the named files make."""
    from touchframe.atomic import atomic_write

    out = Path(args.out) if args.out else None
    if out is not None and not out.parent.is_dir():
        raise UserError(f"{out}: folder {out.parent} does not exist")
    spec = load_scene(args.scene_file)
    if not spec.from_files:
        raise UserError(f"{args.scene_file}: scene new takes data files and folders, not a scene")
    report(spec)  # every file read as scene check reads it; the first bad one is a DataError
    text = scene_toml(spec, out.resolve().parent if out else Path.cwd())
    if out is None:
        print(text, end="")
    else:
        atomic_write(out, text.encode("utf-8"))
        print(f"wrote {out}: {len(spec.contexts)} contexts, {len(spec.objects)} objects, "
              f"{len(spec.tractograms)} tractograms; edit it, then: touchframe scene check {out}")
    return 0
