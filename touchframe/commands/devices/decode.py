"""``touchframe devices decode FILE.hid [--surface WxH]``: a hid-recorder file as a touch log v1.

The decoding is the device layer's (``devices.hid.recorder``); this is the command around it:
which device of a multi-device file, the warnings on stderr, the log on stdout.
"""

from __future__ import annotations

import argparse
import json
import sys
from typing import IO

from devices.hid.recorder import (
    MAX_WARNINGS,
    Decoded,
    choose_device,
    decode_recording,
    parse_surface,
    read_recordings_path,
)
from touchframe.touchlog import format_contact


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("file", help="hid-recorder recording (R:/N:/I:/E: lines)")
    parser.add_argument("--surface", default="1920x1080", help="surface size in px, WxH")


def print_warnings(decoded: Decoded, source: str, stream: IO[str]) -> None:
    for text in decoded.warnings[:MAX_WARNINGS]:
        print(f"touchframe: warning: {text}", file=stream)
    hidden = len(decoded.warnings) - MAX_WARNINGS
    if hidden > 0:
        print(f"touchframe: warning: {source}: {hidden} more warnings not shown", file=stream)
    if decoded.skipped:
        print(f"touchframe: warning: {source}: {decoded.skipped} of {decoded.reports} reports "
              f"skipped as bad", file=stream)
    for what, count in sorted(decoded.decoder_warnings.items()):
        print(f"touchframe: warning: {source}: decoder: {what} ({count}x)", file=stream)


def run(args: argparse.Namespace) -> int:
    """``touchframe devices decode FILE.hid [--surface WxH]``: the touch log v1 on stdout."""
    surface_px = parse_surface(args.surface)
    recordings = read_recordings_path(args.file)
    recording, decoder = choose_device(recordings)
    if len(recordings) > 1:
        print(f"touchframe: note: {args.file}: {len(recordings)} devices recorded; decoding "
              f"D: {recording.index} ({recording.name or 'no name'})", file=sys.stderr)
    decoded = decode_recording(recording, surface_px, decoder)
    print_warnings(decoded, str(args.file), sys.stderr)
    out = sys.stdout
    out.write(json.dumps(decoded.header) + "\n")
    out.writelines(format_contact(c) + "\n" for c in decoded.contacts)
    out.flush()
    return 0
