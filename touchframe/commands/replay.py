"""``touchframe replay``: JSON trace / final scene for tests, a readable account for people.

It reads the log with the core's own reader (``touchframe.touchlog``), not through the
``devices.logreplay`` transport: a replay of a whole file needs no transport (that one paces a
log in real time for the explorer), and the core never imports a device (docs/architecture.md).
"""

from __future__ import annotations

import argparse
import math
import sys
from typing import Any

from touchframe.commands.people_args import add_people_arguments, log_collaborates
from touchframe.console import UserError, print_json
from touchframe.replay import replay
from touchframe.scene import SELECTIONS
from touchframe.style_names import CLIP_MODES
from touchframe.touchlog import TouchLog, read_touchlog


def _bounds(text: str):
    from touchframe.scene import Bounds

    try:
        return Bounds.parse(text)
    except ValueError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("log", help="touch log (.jsonl, format v1)")
    parser.add_argument("--trace", action="store_true",
                        help="print one JSON object per state transition and per command")
    parser.add_argument("--final", action="store_true",
                        help="print the final state and scene as one JSON object (last line)")
    parser.add_argument("--bounds", type=_bounds, default=None,
                        help="scene bounds in mm: xmin,xmax,ymin,ymax,zmin,zmax "
                             "(default: an adult brain in MNI space)")
    parser.add_argument("--selection", choices=("boxes", "spheres"), default=None,
                        help="selection regions: boxes or spheres (default: the log header's, else boxes)")
    parser.add_argument("--clip", choices=CLIP_MODES, default=None,
                        help="partial selection the final state records for render --camera: none, inside "
                             "or between (default: the log header's, else none)")
    add_people_arguments(parser)


def run(args: argparse.Namespace) -> int:
    log = read_touchlog(args.log)
    for warning in log.warnings:
        print(f"touchframe: warning: {warning}", file=sys.stderr)
    trace, final, stats = replay(log.contacts, log.surface, bounds=args.bounds,
                                 max_contacts=log.max_contacts, selection=log_selection(args, log),
                                 collaborate=log_collaborates(args.users, log.header, log.max_contacts),
                                 camera=log.start_camera)
    final["clip"] = log_clip(args, log)
    if args.trace:
        for item in trace:
            print_json(item)
    if args.final:
        print_json(final)
    if not (args.trace or args.final):
        print(describe(args.log, log, trace, final, stats))
    return 0


def log_selection(args: argparse.Namespace, log: TouchLog) -> str:
    """``--selection``, else the log header's ``selection`` (a log recorded with spheres says
    so), else boxes.  A header with another value is a one-line error."""
    return header_choice(log, "selection", SELECTIONS, getattr(args, "selection", None), args.log)


def log_clip(args: argparse.Namespace, log: TouchLog) -> str:
    """``--clip``, else the log header's ``clip`` (the explorer's recordings write the partial
    selection they were made with), else none.  Another value is a one-line error."""
    return header_choice(log, "clip", CLIP_MODES, getattr(args, "clip", None), args.log)


def header_choice(log: TouchLog, key: str, allowed: tuple[str, ...], given: str | None, source: str) -> str:
    """``given``, else the log header's ``key``, else the first of ``allowed`` (a log without
    the key means what it meant before the key existed)."""
    chosen = given or log.header.get(key, allowed[0])
    if chosen not in allowed:
        raise UserError(f"{source}: header {key} must be one of {', '.join(allowed)}, got {chosen!r}")
    return chosen


def _segments(trace: list[dict[str, Any]]) -> list[tuple[float, str, str, dict[str, float]]]:
    """Group the trace into (start t, state, reason, summed command amounts)."""
    segments: list[tuple[float, str, str, dict[str, float]]] = []
    for item in trace:
        if "to" in item:
            who = f"person {item['user']}: " if "user" in item else ""
            refused = (f" (refused: person {item['held_by']} holds the {item['refused']})"
                       if "refused" in item else "")
            segments.append((item["t"], item["to"], who + item["reason"] + refused, {}))
            continue
        if "command" not in item:
            continue
        if not segments:
            segments.append((item["t"], "Idle", "", {}))
        sums = segments[-1][3]
        name = item["command"]
        if name == "pan":
            sums["pan_x"] = sums.get("pan_x", 0.0) + item["dx"]
            sums["pan_y"] = sums.get("pan_y", 0.0) + item["dy"]
        elif name == "zoom":
            sums["zoom"] = sums.get("zoom", 1.0) * item["factor"]
        elif name == "rotate":
            w = max(-1.0, min(1.0, item["q"][0]))
            sums["rotate_deg"] = sums.get("rotate_deg", 0.0) + math.degrees(2 * math.acos(abs(w)))
        elif name == "rotate_z":
            sums["rotate_z_deg"] = sums.get("rotate_z_deg", 0.0) + math.degrees(item["angle"])
        elif name == "move_plane":
            key = f"plane_{item['axis']}"
            sums[key] = sums.get(key, 0.0) + item["delta"]
        elif name in ("move_box", "move_sphere"):
            key = f"{name[5:]}{item['index']}_mm"
            sums[key] = sums.get(key, 0.0) + math.hypot(*item["delta"])
        elif name == "resize_sphere":
            key = f"sphere{item['index']}_scale"
            sums[key] = sums.get(key, 1.0) * item["factor"]
        else:
            sums[name] = sums.get(name, 0.0) + 1
    return segments


def _amounts(sums: dict[str, float]) -> str:
    parts = []
    if "pan_x" in sums:
        parts.append(f"pan {sums['pan_x']:+.1f}, {sums['pan_y']:+.1f} mm")
    for key, fmt in (("zoom", "zoom x{:.3f}"), ("rotate_deg", "trackball {:.1f}°"),
                     ("rotate_z_deg", "z-rotation {:+.1f}°"), ("plane_x", "x plane {:+.1f} mm"),
                     ("plane_y", "y plane {:+.1f} mm"), ("plane_z", "z plane {:+.1f} mm"),
                     ("box0_mm", "box 1 moved {:.1f} mm"), ("box1_mm", "box 2 moved {:.1f} mm"),
                     ("place_boxes", "boxes placed {:.0f}x"),
                     ("sphere0_mm", "sphere 1 moved {:.1f} mm"), ("sphere1_mm", "sphere 2 moved {:.1f} mm"),
                     ("sphere0_scale", "sphere 1 radius x{:.3f}"),
                     ("sphere1_scale", "sphere 2 radius x{:.3f}"),
                     ("place_spheres", "spheres placed {:.0f}x"),
                     ("toggle_selection", "selection mode toggled {:.0f}x")):
        if key in sums:
            parts.append(fmt.format(sums[key]))
    return "; ".join(parts)


def describe(path: str, log: TouchLog, trace: list[dict[str, Any]], final: dict[str, Any],
             stats) -> str:
    surface = log.surface
    w, h = surface.size_mm()
    size = f"{w:.0f}x{h:.0f} mm" if surface.has_mm else f"{surface.width_px}x{surface.height_px} px"
    duration = log.contacts[-1].t if log.contacts else 0.0
    lines = [f"Replayed {path}: {len(log.contacts)} touch samples over "
             f"{duration:.2f} s on a {size} surface.",
             f"Debounce: {stats.id_swaps} contact-id swaps repaired, {stats.ghosts} ghost contacts "
             f"dropped, {stats.retained_lifts} accidental lifts bridged, {stats.jitter_moves} "
             f"jitter moves suppressed, {stats.dropped_samples} bad samples dropped.",
             "Gestures:"]
    for t, state, reason, sums in _segments(trace):
        amounts = _amounts(sums)
        line = f"  {t:7.2f} s  {state:<11} {reason}"
        lines.append(line + (f"  ->  {amounts}" if amounts else ""))
    cam = final["camera"]
    planes = final["planes"]
    lines.append(
        f"Final: {final['state']}, zoom x{cam['zoom']:.3f}, pan {cam['pan'][0]:+.1f}, "
        f"{cam['pan'][1]:+.1f} mm, rotation (w,x,y,z) = "
        + ", ".join(f"{c:.3f}" for c in cam["rotation"])
        + f"; planes x={planes['x']:.1f} y={planes['y']:.1f} z={planes['z']:.1f} mm; "
        f"selection mode {'on' if final['selection_mode'] else 'off'} ({final['selection']}, "
        f"clip {final.get('clip', 'none')}).")
    lines.append("(--trace prints every transition and command as JSON, --final the scene.)")
    return "\n".join(lines)
