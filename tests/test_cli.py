"""Every sub-command the parser offers reaches a real handler (no entry points to nowhere)."""

from __future__ import annotations

import importlib

import pytest

from touchframe.cli import COMMANDS, build_parser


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
    assert _parser_commands() == set(COMMANDS)


@pytest.mark.parametrize("key", sorted(COMMANDS))
def test_each_handler_imports_and_is_callable(key):
    module, _, function = COMMANDS[key].partition(":")
    assert callable(getattr(importlib.import_module(module), function))


def test_no_command_is_a_usage_error_exit_2(cli):
    result = cli()
    assert result.returncode == 2 and "usage:" in result.stderr
