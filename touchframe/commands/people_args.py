"""``--users`` and what ``--surface`` means for people: the options of explore, replay and record
that say who is at the wall and how big it is (collaboration works in millimetres: ``Settings.reach_mm``)."""

from __future__ import annotations

import argparse
from dataclasses import replace
from typing import Any

from touchframe.commands.sizes import parse_surface
from touchframe.crowd import USERS, collaborates
from touchframe.touch_surface import Surface
from touchframe.touchlog import header_device


def add_people_arguments(parser: argparse.ArgumentParser) -> None:
    """``--users``; ``--surface`` is the device flags' (``device_args``), where a replay has none."""
    parser.add_argument("--users", choices=USERS, default="auto",
                        help="auto: several people share a wall whose device tracks more than two "
                             "contacts (never a SMART Board); 1: one person (default auto)")


def parse_surface_mm(text: str | None) -> tuple[float, float] | None:
    """``--surface WxH`` (mm) as (width, height) in mm, read by the one ``--surface`` parser."""
    surface = parse_surface(text)
    return None if surface is None else (surface.width_mm, surface.height_mm)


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
    chosen = "1" if users == "1" else header_users(header)
    return collaborates(chosen, header_device(header), max_contacts)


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
