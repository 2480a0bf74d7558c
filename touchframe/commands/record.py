"""``touchframe record``: a device's contact stream to a touch log v1 (or its raw HID reports).

A recording is evidence, so it must survive its own ending: the header is written as soon
as the device is open, every sample is flushed as it comes (``TouchLogWriter``), and Ctrl-C,
``--seconds`` or a lost device all end the same way — touches still down get their ``up`` at
the end time (a log that ends with a finger down would replay into a gesture that never
ends), the file is closed, and one line says how many samples, how long, and where.  A spec
that cannot be opened fails before any file exists, so no empty log is left behind.
"""

from __future__ import annotations

import argparse
import math
import sys
from contextlib import closing
from pathlib import Path
from typing import Any

from devices.base import DeviceError
from devices.open import open_device
from touchframe.commands.device_args import add_device_arguments, device_options
from touchframe.commands.people_args import add_people_arguments, parse_surface_mm, surface_of
from touchframe.console import UserError
from touchframe.live import LiveResult, is_status, pump, status_line
from touchframe.touch_surface import Surface
from touchframe.touchlog import LogRecorder, TouchLogWriter, make_header

DEFAULT_SURFACE = Surface(1920, 1080)
EXIT_LOST = 1
"""The log is valid, but the recording ended because the device went away."""


def _seconds(args: argparse.Namespace) -> float | None:
    seconds = getattr(args, "seconds", None)
    if seconds is not None and not (math.isfinite(seconds) and seconds > 0):
        raise UserError(f"--seconds must be a positive number of seconds, got {seconds}")
    return seconds


def device_header(spec: str, transport: Any, surface_mm: tuple[float, float] | None = None,
                  users: str = "auto") -> dict[str, Any]:
    """Header for a log of ``transport``: its surface (1920 x 1080 px when it declares none;
    ``surface_mm``, ``--surface``, gives the millimetres it does not declare) and what is known
    about the device, so a replay uses the same contact limit (and one person, when
    ``users`` is 1)."""
    info: dict[str, Any] = {}
    extra = getattr(transport, "device_info", None)
    if isinstance(extra, dict):
        info.update(extra)
    else:  # a replayed log: keep what its own header said about the device
        log_device = getattr(getattr(transport, "log", None), "header", {}).get("device")
        if isinstance(log_device, dict):
            info.update(log_device)
    description = getattr(transport, "description", None)
    if isinstance(description, str) and description:
        info.setdefault("name", description)
    info["spec"] = spec
    if transport.max_contacts is not None:
        info["max_contacts"] = transport.max_contacts
    extra: dict[str, Any] = {"users": "1"} if users == "1" else {}
    return make_header(surface_of(transport.surface, surface_mm, DEFAULT_SURFACE), device=info,
                       recorded_by="touchframe record", **extra)


def _open_log(out: Path, header: dict[str, Any]) -> LogRecorder:
    writer = TouchLogWriter(out, header)
    try:
        writer.open()
    except OSError as exc:
        raise UserError(f"cannot write {out}: {exc.strerror or exc}") from None
    return LogRecorder(writer)


def record_log(spec: str, out: Path, until: float | None, header: dict[str, Any] | None = None,
               device: dict[str, Any] | None = None, **loop: Any) -> tuple[LogRecorder, str]:
    """Open ``spec`` (with the ``device`` options of ``device_options``) and record it; see
    ``record_transport``."""
    return record_transport(open_device(spec, **(device or {})), spec, out, until, header, **loop)


def record_transport(transport: Any, spec: str, out: Path, until: float | None,
                     header: dict[str, Any] | None = None, **loop: Any) -> tuple[LogRecorder, str]:
    """Record until ``until`` s, the end of the source, Ctrl-C or a lost device; returns the
    recorder and why it ended (``done`` / ``interrupted`` / ``lost``).  ``loop`` goes to ``pump``
    (clock, sleep, idle_tick) so tests need not wait; ``header``: ``device_header``'s
    arguments (``surface_mm``, ``users``)."""
    result = LiveResult()
    recorder: LogRecorder | None = None
    ended, end_t = "done", 0.0
    try:
        with closing(pump(transport, until, result=result, **loop)) as batches:
            for now, batch in batches:
                if recorder is None:  # the device is open (start() worked): now the file
                    recorder = _open_log(out, device_header(spec, transport, **(header or {})))
                    for warning in getattr(transport, "warnings", None) or ():
                        print(f"touchframe: warning: {warning}", file=sys.stderr, flush=True)
                end_t = now
                for item in batch:
                    if is_status(item):
                        if item.kind == "lost":
                            print(status_line(item), file=sys.stderr, flush=True)
                            ended, end_t = "lost", item.t
                            break
                        continue
                    recorder.write(item)
                if ended == "lost":
                    break
    except KeyboardInterrupt:
        ended, end_t = "interrupted", result.elapsed
    finally:
        if recorder is not None:
            recorder.elapsed = end_t if ended == "lost" else result.elapsed
            recorder.close_touches(end_t)
            recorder.writer.close()
    if recorder is None:  # interrupted before the device was even open
        raise DeviceError(f"recording interrupted before {spec} was open; nothing written")
    return recorder, ended


def record_raw(spec: str, out: Path, until: float | None) -> tuple[int, float, str]:
    """Raw HID reports as a hid-recorder file: (reports, seconds, how it ended)."""
    if not spec.lower().startswith("hid:"):
        raise DeviceError(f"--raw records HID reports, so it needs a hid: device, not {spec!r}")
    from devices.hid.recorder import record_hid

    return record_hid(open_device(spec), out, until)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--device", required=True,
                        help="hid:VID:PID | hid:PATH | serial:///dev/ttyUSB0?protocol=…&baud=… | "
                             "tuio://[BIND][:PORT] (default 127.0.0.1:3333) | replay:LOG.jsonl")
    add_device_arguments(parser)
    out = parser.add_mutually_exclusive_group(required=True)
    out.add_argument("--out", help="touch log to write (.jsonl, flushed per event)")
    out.add_argument("--raw", help="hid-recorder file to write (HID devices only)")
    parser.add_argument("--seconds", type=float, default=None, help="stop after this long")
    add_people_arguments(parser)


def run(args: argparse.Namespace) -> int:
    until = _seconds(args)
    if getattr(args, "raw", None):
        if getattr(args, "tuio_allow", None) or getattr(args, "surface", None):
            raise UserError("--raw records HID reports as they are: --tuio-allow and --surface do not apply")
        count, seconds, ended = record_raw(args.device, Path(args.raw), until)
        print(f"Recorded {count} HID reports over {seconds:.2f} s to {args.raw}"
              + ("" if ended == "done" else f" ({ended})") + ".")
        return EXIT_LOST if ended == "lost" else 0
    out = Path(args.out)
    header = {"surface_mm": parse_surface_mm(args.surface), "users": args.users}
    recorder, ended = record_log(args.device, out, until, header, device_options(args))
    note = {"done": "", "interrupted": " (interrupted)", "lost": " (device lost)"}[ended]
    if recorder.closed_touches:
        note += f"; {recorder.closed_touches} touches still down were closed with an up"
    print(f"Recorded {recorder.samples} samples over {recorder.elapsed:.2f} s to {out}{note}.")
    return EXIT_LOST if ended == "lost" else 0
