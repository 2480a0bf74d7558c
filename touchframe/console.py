"""What a command says to the person who ran it: a one-line user error (exit code 2), JSON lines.

A leaf on purpose: standard library only, no project imports. Any layer (the core, a device, a
renderer) may raise ``UserError`` or print JSON from the handler of its command without its
import chain reaching ``touchframe.cli``, which imports every layer (it is a composition root);
``touchframe.cli.main`` catches ``UserError`` and turns it into one line on stderr.
"""

from __future__ import annotations

import json
import sys

EXIT_USAGE = 2
"""The exit code of a user error (argparse's own, so a bad flag and a bad file read the same)."""


class UserError(Exception):
    """A problem with what the user gave us; printed as one line, exit code 2."""


def print_json(obj: object) -> None:
    """One JSON object as one line on stdout (a ``--json`` or ``--trace`` result)."""
    sys.stdout.write(json.dumps(obj) + "\n")
