"""``touchframe render``: a scene, offscreen through EGL, into a PNG (atomic, with DPI).

    touchframe render [SCENE | FILE…] [--labels FILE] --out FILE.png [--size WxH] [--ssaa N]
                      [--dpi N] [--bw] [--renderer NAME] [--view NAME]
                      [--camera FILE.json | --replay LOG.jsonl] [--memory] [--tile PX] [--anaglyph]

The scene: ``sample``, a ``SCENE.toml``, or data files and folders
(``touchframe.data.from_files``: ``touchframe render lh.pial rh.pial bundle.trk --out fig.png``).
The renderer: the illustrative one (the product) unless ``--renderer`` names another.

The camera: ``--camera`` takes the JSON ``touchframe replay --final`` prints (the whole object
or just its ``camera``); ``--replay`` replays a touch log first (with the scene's bounds, so the
gestures framed the same box the image shows) and renders its final camera. Otherwise
``--view NAME`` (``touchframe.view_framing.VIEWS``) frames what is shown so it fills 90 % of the
frame's shorter side; data files without ``--view`` are framed from the ``oblique`` view. A
TOML scene or the sample without ``--view`` keeps the start view (from above, zoom 1: the
golden images' view, and the explorer's start). The bounds (planes, camera centre) are the
anatomy's (the scene's volumes and surfaces, headers and vertices only).

The work is ``touchframe.commands.render_job.render`` (the one render function, which each
``touchframe batch`` task calls too); this module only turns the command line into its
``RenderRequest`` and prints the result.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from touchframe.commands.render_job import (
    DEFAULT_DPI,
    DEFAULT_SSAA,
    RenderRequest,
    camera_from_json,  # noqa: F401  (re-exported: tests/test_render_cli.py imports it from here)
    render,
)
from touchframe.commands.sizes import add_size_argument, parse_size


def add_picture_arguments(parser: argparse.ArgumentParser, pngs: str = "the PNG") -> None:
    """How each picture is made, the same flags for ``render`` (one PNG) and ``batch`` (one per
    subject): ``--size``, ``--ssaa``, ``--dpi``, ``--bw``, ``--renderer``."""
    add_size_argument(parser, "image size")
    parser.add_argument("--ssaa", type=int, default=DEFAULT_SSAA,
                        help=f"supersampling factor 1-4 (default {DEFAULT_SSAA})")
    parser.add_argument("--dpi", type=float, default=DEFAULT_DPI,
                        help=f"DPI written to {pngs} (default {DEFAULT_DPI:g})")
    parser.add_argument("--bw", action="store_true", help=f"write {pngs} as 1-bit black and white")
    parser.add_argument("--renderer", default=None,
                        help="renderer name (entry point group touchframe.renderers; default illustrative)")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """The ``render`` flags: the scene, the file, the picture, its camera."""
    from touchframe.data.scene_args import add_scene_arguments  # stdlib only

    add_scene_arguments(parser, view=True)
    parser.add_argument("--out", required=True, help="PNG file to write (atomically)")
    add_picture_arguments(parser)
    cam = parser.add_mutually_exclusive_group()
    cam.add_argument("--camera", default=None,
                     help="camera JSON: the output of 'touchframe replay --final' or its 'camera'")
    cam.add_argument("--replay", default=None, help="touch log (.jsonl) to replay first; "
                                                    "its final camera is rendered")
    parser.add_argument("--memory", action="store_true",
                        help="print every GPU buffer and texture with its bytes")
    parser.add_argument("--tile", type=int, default=None,
                        help="largest render-target side in px (default: the GL limit); "
                             "smaller values force tiled rendering")
    parser.add_argument("--anaglyph", action="store_true",  # renderers/anaglyph.py
                        help="red/cyan stereo (also the scene's [style] anaglyph = true)")


def request_of(args: argparse.Namespace) -> RenderRequest:
    """The ``RenderRequest`` of parsed ``render`` flags."""
    return RenderRequest(out=Path(args.out), scene=args.scene, size=parse_size(args.size), ssaa=args.ssaa,
                         dpi=args.dpi, bw=args.bw, renderer=args.renderer, camera=args.camera,
                         replay=args.replay, tile=getattr(args, "tile", None),
                         anaglyph=bool(getattr(args, "anaglyph", False)))


def run(args: argparse.Namespace) -> int:
    from renderers.gl import format_memory

    result = render(request_of(args))
    print(result.summary())
    if args.memory:
        print(format_memory(list(result.memory)))
    return 0
