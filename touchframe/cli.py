"""The ``touchframe`` command.

User errors (a bad log, bad arguments) end with one line on stderr and exit code 2, never a
traceback; the traceback of a real bug is kept (that is a report we want).
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Sequence

from touchframe.touchlog import TouchLogError

EXIT_USAGE = 2


class UserError(Exception):
    """A problem with what the user gave us; printed as one line, exit code 2."""


def _bounds(text: str):
    from touchframe.scene import Bounds

    try:
        return Bounds.parse(text)
    except ValueError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="touchframe", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True)

    rp = sub.add_parser("replay", help="replay a touch log through pipeline, gestures and scene")
    rp.add_argument("log", help="touch log (.jsonl, format v1)")
    rp.add_argument("--trace", action="store_true",
                    help="print one JSON object per state transition and per command")
    rp.add_argument("--final", action="store_true",
                    help="print the final state and scene as one JSON object (last line)")
    rp.add_argument("--bounds", type=_bounds, default=None,
                    help="scene bounds in mm: xmin,xmax,ymin,ymax,zmin,zmax "
                         "(default: an adult brain in MNI space)")

    bp = sub.add_parser("bench", help="measure performance")
    bsub = bp.add_subparsers(dest="bench", required=True)
    bi = bsub.add_parser("input", help="events/s through pipeline + gesture machine, "
                                       "and the retain-touch trade")
    bi.add_argument("--events", type=int, default=1_000_000, help="log length (default 10^6)")
    bi.add_argument("--runs", type=int, default=5, help="runs per measurement (median)")
    bi.add_argument("--json", action="store_true", help="print one JSON object")
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        if args.command == "replay":
            from touchframe.replay_cli import run_replay

            return run_replay(args)
        if args.command == "bench":
            from touchframe.bench.input import run_bench_input

            return run_bench_input(args)
    except (TouchLogError, UserError) as exc:
        print(f"touchframe: error: {exc}", file=sys.stderr)
        return EXIT_USAGE
    except BrokenPipeError:
        return 0
    except KeyboardInterrupt:
        print("touchframe: interrupted", file=sys.stderr)
        return 130
    parser.error(f"unknown command {args.command!r}")
    return EXIT_USAGE


def print_json(obj: object) -> None:
    sys.stdout.write(json.dumps(obj) + "\n")


if __name__ == "__main__":
    sys.exit(main())
