"""What a command says to the person who ran it: a one-line user error (exit code 2), JSON lines.

A leaf on purpose: standard library only, no project imports. Any layer (the core, a device, a
renderer) may raise ``UserError`` or print JSON from the handler of its command without its
import chain reaching ``touchframe.commands.main``, which imports every layer (it is a composition root);
``touchframe.commands.main.main`` catches ``UserError`` and turns it into one line on stderr.
"""

from __future__ import annotations

import json
import sys

EXIT_USAGE = 2
"""The exit code of a user error (argparse's own, so a bad flag and a bad file read the same)."""


class UserError(ValueError):
    """A problem with what the user gave us (a flag, a file, a log, a device): printed as one line,
    exit code 2. Every error that is the user's to fix is one of these (``touchframe.commands.main``)."""


def print_json(obj: object) -> None:
    """One JSON object as one line on stdout (a ``--json`` or ``--trace`` result)."""
    sys.stdout.write(json.dumps(obj) + "\n")
