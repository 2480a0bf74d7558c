"""The flags beside ``--device`` that ``record`` and ``explore`` share, and how they reach
``devices.open.open_device`` (stdlib only: every command's arguments are built from it).

``--tuio-allow`` is the allow list of a ``tuio://`` listener (``devices.tuio``); ``--surface``
the touch surface in mm, for devices whose positions are normalized or that declare no size.
Each becomes an ``open_device`` option only when given, so a device that cannot use it says so
in one line instead of ignoring it.
"""

from __future__ import annotations

import argparse
from typing import Any

from touchframe.commands.sizes import add_surface_argument, parse_surface


def add_device_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--tuio-allow", default=None, metavar="ADDR|CIDR[,…]",
                        help="tuio://: the senders accepted (default the loopback); required to "
                             "listen on any address but the loopback")
    add_surface_argument(parser)


def device_options(args: argparse.Namespace) -> dict[str, Any]:
    """``open_device`` options from the parsed flags (None = not given)."""
    spec = str(getattr(args, "device", "") or "")
    surface = parse_surface(getattr(args, "surface", None))  # a bad one is one line, whatever the device
    # a tuio:// listener is opened with its size (its positions are normalized); any other device's
    # surface gets the millimetres after it opens, where it declares none (people_args.surface_of)
    return {"allow": getattr(args, "tuio_allow", None),
            "surface": surface if spec.startswith("tuio:") else None}
