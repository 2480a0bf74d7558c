"""The picture size every command starts from, and the one way ``--size WxH`` is read.

The thesis's window, 880 × 720 px, is the default of the explorer, ``render``, ``batch`` and the
benches alike, so a figure, a cohort sheet and a timing all mean the same picture unless the user
says otherwise (stdlib only: every command's arguments are built from it).
"""

from __future__ import annotations

import argparse
import re

from touchframe.console import UserError
from touchframe.touch_surface import Surface

DEFAULT_SIZE: tuple[int, int] = (880, 720)
"""The thesis's window, width × height in px."""
DEFAULT_SIZE_TEXT = f"{DEFAULT_SIZE[0]}x{DEFAULT_SIZE[1]}"
MAX_SURFACE_MM = 100_000.0
"""100 m: a wall of any building; a bigger number is a typo (metres for mm is the other way)."""


def add_size_argument(parser: argparse.ArgumentParser, what: str = "image size",
                      default: str = DEFAULT_SIZE_TEXT) -> None:
    """``--size WxH``: ``what`` in px, read with ``parse_size`` when the command runs."""
    parser.add_argument("--size", default=default, help=f"{what} in px, WxH (default {default})")


def parse_size(text: str) -> tuple[int, int]:
    """``"880x720"`` -> (880, 720); a one-line user error for anything else."""
    m = re.fullmatch(r"\s*(\d+)\s*[xX]\s*(\d+)\s*", text)
    if not m or int(m.group(1)) < 1 or int(m.group(2)) < 1:
        raise UserError(f"--size must be WxH in pixels, e.g. {DEFAULT_SIZE_TEXT}, got {text!r}")
    return int(m.group(1)), int(m.group(2))


def add_surface_argument(parser: argparse.ArgumentParser) -> None:
    """``--surface WxH``: the touch surface in mm, for devices that send normalized positions
    (``tuio://``) or declare no size; read with ``parse_surface``."""
    parser.add_argument("--surface", dest="surface", default=None, metavar="WxH",
                        help="touch surface size in mm, e.g. 1650x930 (tuio:// positions are "
                             "normalized; written into a recorded log's header)")


def parse_surface(text: str | None) -> Surface | None:
    """``"1650x930"`` (mm) -> a ``Surface`` of that size; None for None; a one-line user error
    for anything else.  The pixel size is nominal: with millimetres known, nothing reads it."""
    if text is None:
        return None
    m = re.fullmatch(r"\s*(\d+(?:\.\d*)?)\s*[xX]\s*(\d+(?:\.\d*)?)\s*", text)
    w, h = (float(m.group(1)), float(m.group(2))) if m else (0.0, 0.0)
    if not (0 < w <= MAX_SURFACE_MM and 0 < h <= MAX_SURFACE_MM):
        raise UserError(f"--surface must be WxH in mm, e.g. 1650x930, got {text!r}")
    return Surface(1920, 1080, w, h)
