"""The command table: every command the parser offers is one module with its flags and its
handler, every such module is in the table, and ``--help`` imports none of them."""

from __future__ import annotations

import importlib
import pkgutil
import subprocess
import sys

import pytest

import touchframe.commands
from touchframe.commands.main import build_parser
from touchframe.commands.table import COMMANDS, find

WORDS = {command.words for command in COMMANDS}


def _parser_commands() -> set[tuple[str, ...]]:
    parser = build_parser()
    top = next(a for a in parser._actions if a.dest == "command")
    found = set()
    for name, sub in top.choices.items():
        nested = [a for a in sub._actions if getattr(a, "choices", None) and a.dest == name]
        if nested:
            found |= {(name, leaf) for leaf in nested[0].choices}
        else:
            found.add((name,))
    return found


def test_the_table_and_the_parser_agree():
    assert _parser_commands() == WORDS
    assert len(WORDS) == len(COMMANDS)


@pytest.mark.parametrize("command", COMMANDS, ids=lambda c: " ".join(c.words))
def test_each_command_module_declares_its_flags_and_its_handler(command):
    module = importlib.import_module(command.module)
    assert callable(module.add_arguments) and callable(module.run)
    assert find(command.words) is command


def test_every_module_with_a_handler_is_in_the_table():
    """A command module the table forgot would be code no user can run."""
    named = {command.module for command in COMMANDS}
    found = set()
    for info in pkgutil.walk_packages(touchframe.commands.__path__, "touchframe.commands."):
        module = importlib.import_module(info.name)
        if callable(getattr(module, "add_arguments", None)) and callable(getattr(module, "run", None)):
            found.add(info.name)
    assert found == named


def test_help_imports_no_command_module():
    code = ("import sys; from touchframe.commands.main import build_parser; build_parser(()); "
            "from touchframe.commands.table import COMMANDS; "
            "print(sorted(c.module for c in COMMANDS if c.module in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "[]"


def test_no_command_is_a_usage_error_exit_2(cli):
    result = cli()
    assert result.returncode == 2 and "usage:" in result.stderr
