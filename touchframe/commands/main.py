"""The ``touchframe`` command: the table's commands, and the one rule for errors that are the user's.

The rule: bad input (a flag, a file, a touch log, a device, a scene) is the user's to fix, so it
ends with one line on stderr, ``touchframe: error: …``, and exit code 2 (``EXIT_USAGE``), never
a traceback. Every such error is a ``touchframe.console.UserError``: the data layer's
``DataError``, the touch log's ``TouchLogError`` and the devices' ``DeviceError`` are kinds of
it, raised where the fault is found with the file, line or device in the message. Anything
else is a bug or a broken machine and keeps its traceback (that is a report we want).
Ctrl-C ends with exit code 130, a closed pipe (``| head``) with 0.

Only ``touchframe.__main__`` and the console script import this module, so no import chain of
a device, a renderer or the core ends here (tests/test_layering.py).
"""

from __future__ import annotations

import argparse
import importlib
import sys
from collections.abc import Sequence

from touchframe.commands.table import COMMANDS, GROUPS, find
from touchframe.console import EXIT_USAGE, UserError
from touchframe.data.scene_args import merge_scene_items


class _OneLineParser(argparse.ArgumentParser):
    """A flag's error in one line, exit 2 (``touchframe.console.UserError``'s rule): the usage
    is ``--help``'s, not repeated above every mistyped value."""

    def error(self, message: str):  # type: ignore[override]
        self.exit(EXIT_USAGE, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


def build_parser(selected: tuple[str, ...] | None = None) -> argparse.ArgumentParser:
    """Every command's sub-parser; the flags of ``selected`` only (None: of every command), so a
    run imports no other command's module."""
    parser = argparse.ArgumentParser(prog="touchframe", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_OneLineParser)
    groups: dict[str, argparse._SubParsersAction] = {}
    for command in COMMANDS:
        first = command.words[0]
        if len(command.words) == 1:
            sub_parser = sub.add_parser(first, help=command.help)
        else:
            if first not in groups:
                group = sub.add_parser(first, help=GROUPS[first])
                groups[first] = group.add_subparsers(dest=first, required=True, parser_class=_OneLineParser)
            sub_parser = groups[first].add_parser(command.words[1], help=command.help)
        if selected is None or command.words == selected:
            importlib.import_module(command.module).add_arguments(sub_parser)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    command = find(tuple(argv[:2]))
    parser = build_parser(command.words if command else ())
    args, extra = parser.parse_known_args(argv)
    if extra and not merge_scene_items(args, extra):
        parser.error(f"unrecognized arguments: {' '.join(extra)}")
    assert command is not None  # argparse has exited on anything the table does not name
    try:
        return importlib.import_module(command.module).run(args)
    except UserError as exc:
        print(f"touchframe: error: {exc}", file=sys.stderr)
        return EXIT_USAGE
    except BrokenPipeError:
        return 0
    except KeyboardInterrupt:
        print("touchframe: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
