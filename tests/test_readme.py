"""The README's two set-up commands are the contract with a new user: keep them true."""

from __future__ import annotations

import re

from conftest import ROOT, run_cli


def _setup_commands() -> list[str]:
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    block = text.split("Set up and run", 1)[1]
    lines = []
    for line in block.splitlines()[1:]:
        if line.startswith("    "):
            lines.append(line.strip())
        elif lines:
            break
    return lines


def test_readme_opens_with_exactly_two_setup_commands():
    commands = _setup_commands()
    assert len(commands) == 2, commands
    main, tests = commands
    assert "touchframe" in main and "pytest" in tests


def test_ci_runs_the_readme_test_command_verbatim():
    ci = (ROOT / ".ci" / "run").read_text(encoding="utf-8")
    assert _setup_commands()[1] in ci


def test_main_command_replays_the_bundled_tour_and_says_what_happened():
    main = _setup_commands()[0]
    match = re.search(r"touchframe (replay \S+)", main)
    assert match, main
    result = run_cli(*match.group(1).split())
    assert result.returncode == 0, result.stderr
    out = result.stdout
    assert out.startswith("Replayed recordings/tour.jsonl:")
    # the tour exercises the main gestures, and the account names them with their effect
    for state in ("Border", "Translate", "Zoom", "Trackball", "PlaneDrag"):
        assert f" {state} " in out, state
    assert "Final: Idle" in out
    assert "selection mode" in out
    assert result.stderr == ""
