"""The README's two set-up commands are the contract with a new user: keep them true."""

from __future__ import annotations

import importlib.util
import os
import re
import subprocess
import sys
import time

import pytest
from conftest import ROOT

from renderers.png import read_png
from touchframe.commands.table import COMMANDS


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


SMOKE = ("python3 -m venv .venv-runtime && .venv-runtime/bin/pip install -q -e . "
         "&& .venv-runtime/bin/python tools/smoke_commands.py")


def test_ci_first_runs_every_command_with_what_the_first_command_installs():
    """The test extras would hide a runtime import that only they bring in: before them, CI
    runs each command in a venv with exactly what the README's first command installs."""
    ci = (ROOT / ".ci" / "run").read_text(encoding="utf-8")
    main, tests = _setup_commands()
    assert "pip install -q -e . && " in main
    assert SMOKE in ci and ci.index(SMOKE) < ci.index(tests)


def _smoke_module():
    """tools/smoke_commands.py (a script, not a package module), imported once."""
    if "smoke_commands" not in sys.modules:
        spec = importlib.util.spec_from_file_location("smoke_commands", ROOT / "tools" / "smoke_commands.py")
        module = importlib.util.module_from_spec(spec)
        sys.modules["smoke_commands"] = module  # its dataclasses look their module up there
        spec.loader.exec_module(module)
    return sys.modules["smoke_commands"]


def test_the_smoke_has_a_case_for_every_command(tmp_path):
    cases = _smoke_module()._cases(tmp_path)
    assert {case.command for case in cases} == {c.words for c in COMMANDS}


def test_the_smoke_fails_a_traceback_a_wrong_exit_code_and_a_long_error():
    problem = _smoke_module()._problem

    def done(code: int, out: str = "", err: str = "") -> subprocess.CompletedProcess:
        return subprocess.CompletedProcess([], code, out, err)

    assert problem(done(0, "fine\n"), 0, "") is None
    assert problem(done(2, "", "touchframe: error: no such file\n"), 2, "no such") is None
    assert "traceback" in problem(done(0, "Traceback (most recent call last):\n  x\n"), 0, "")
    assert "exit code 1" in problem(done(1), 0, "")
    assert "one line" in problem(done(2, "", "touchframe: error: a\nand more\n"), 2, "a")
    assert "one line" in problem(done(2, "", "touchframe: error: other\n"), 2, "no such")


@pytest.mark.gl
def test_main_command_without_a_display_replays_the_tour_into_pngs(tmp_path):
    """The main command as a fresh machine without a display runs it: from any folder, it
    says why there is no window, replays the bundled tour offscreen through the whole
    explorer and writes the frames and the final illustration to ./touchframe-out/."""
    main = _setup_commands()[0]
    match = re.search(r"\.venv/bin/touchframe (explore)$", main)
    assert match, main
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY", "SDL_VIDEODRIVER")}
    started = time.perf_counter()
    result = subprocess.run([sys.executable, "-m", "touchframe", "explore"], cwd=tmp_path, env=env,
                            capture_output=True, text=True, timeout=120)
    seconds = time.perf_counter() - started
    assert result.returncode == 0, result.stderr
    assert result.stderr == ""
    out = result.stdout
    assert out.startswith("touchframe explore: no display")
    assert "offscreen through the whole explorer" in out
    folder = tmp_path / "touchframe-out"
    frames = sorted(folder.glob("frame*.png"))
    assert [f.name.split("-")[-1] for f in frames] == [
        "Translate.png", "Zoom.png", "BoxPlace.png", "BoxDrag.png", "PlaneDrag.png"]
    for f in [*frames, folder / "final.png"]:
        assert f"{folder.name}/{f.name}" in out  # it says where each file is
    final, dpi = read_png((folder / "final.png").read_bytes())
    assert final.shape == (720, round(720 * 1150 / 650), 3) and dpi == pytest.approx(300, abs=0.1)
    ink = (final.min(axis=2) < 100).mean()
    assert 0.02 < ink < 0.5, ink  # pen and ink on paper
    first, _ = read_png(frames[0].read_bytes())
    assert first.shape == (360, round(360 * 1150 / 650), 3)
    assert not list(folder.glob(".*"))  # no temp files left
    assert seconds < 60, seconds
