"""The picture size every command starts from, and the one way ``--size WxH`` is read.

The thesis's window, 880 × 720 px, is the default of the explorer, ``render``, ``batch`` and the
benches alike, so a figure, a cohort sheet and a timing all mean the same picture unless the user
says otherwise (stdlib only: every command's arguments are built from it).
"""

from __future__ import annotations

import argparse
import re

from touchframe.console import UserError

DEFAULT_SIZE: tuple[int, int] = (880, 720)
"""The thesis's window, width × height in px."""
DEFAULT_SIZE_TEXT = f"{DEFAULT_SIZE[0]}x{DEFAULT_SIZE[1]}"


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
