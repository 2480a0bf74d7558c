"""``--users`` and ``--surface``: the options of explore, replay and record that say who is at
the wall and how big it is (collaboration works in millimetres: ``Settings.reach_mm``)."""

from __future__ import annotations

import argparse
import math
from dataclasses import replace
from typing import Any

from touchframe.console import UserError
from touchframe.crowd import USERS, collaborates
from touchframe.touch_surface import Surface


def add_people_arguments(parser: argparse.ArgumentParser, surface: bool = True) -> None:
    parser.add_argument("--users", choices=USERS, default="auto",
                        help="auto: several people share a wall whose device tracks more than two "
                             "contacts (never a SMART Board); 1: one person (default auto)")
    if surface:
        parser.add_argument("--surface", default=None, metavar="WxH",
                            help="the touch surface's size in mm, for devices that declare none")


def parse_surface_mm(text: str | None) -> tuple[float, float] | None:
    if text is None:
        return None
    parts = text.lower().split("x")
    try:
        w, h = (float(p) for p in parts) if len(parts) == 2 else (math.nan, math.nan)
    except ValueError:
        w = h = math.nan
    if not (math.isfinite(w) and math.isfinite(h) and w > 0 and h > 0):
        raise UserError(f"--surface must be WIDTHxHEIGHT in mm (e.g. 1900x1070), got {text!r}")
    return w, h


def surface_of(declared: Surface | None, size_mm: tuple[float, float] | None,
               fallback: Surface) -> Surface:
    """The device's surface; ``--surface`` gives the millimetres where it declares none."""
    surface = declared or fallback
    if size_mm is not None and not surface.has_mm:
        surface = replace(surface, width_mm=size_mm[0], height_mm=size_mm[1])
    return surface


def header_users(header: dict[str, Any]) -> str:
    """A log recorded with ``--users 1`` says so: its replay is one person too."""
    return "1" if str(header.get("users", "auto")) == "1" else "auto"


def log_collaborates(users: str, header: dict[str, Any], max_contacts: int | None) -> bool:
    device = header.get("device")
    chosen = "1" if users == "1" else header_users(header)
    return collaborates(chosen, device if isinstance(device, dict) else None, max_contacts)


def transport_collaborates(users: str, transport: Any) -> bool:
    """``--users`` for a device or a replayed log (the log's header says what it was)."""
    if transport is None:
        return False  # the mouse: one person
    max_contacts = getattr(transport, "max_contacts", None)
    log = getattr(transport, "log", None)
    if log is not None:
        return log_collaborates(users, log.header, max_contacts)
    info = getattr(transport, "device_info", None)
    return collaborates(users, info if isinstance(info, dict) else None, max_contacts)
