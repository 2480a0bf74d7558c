"""Run every ``touchframe`` command once in its smallest mode: the install's promise, checked.

    .venv-runtime/bin/python tools/smoke_commands.py [--only WORD]

CI (``.ci/run``) runs this with the Python of a venv made by ``pip install -e .`` alone, before
the test extras exist: a command that needs a package only the extras bring in, or that turns a
missing optional piece into a traceback, fails here, where the test suite (run with the extras)
cannot see it. Each command runs as a user runs it (the installed ``touchframe`` script, its own
process, a scratch folder as working directory, no display) and must end with its expected exit
code and no traceback; a user error (exit 2) must be exactly one line on stderr. One line per
command with its time; exit 1 if any failed.

Every sub-command of ``touchframe.commands.table.COMMANDS`` must have a case below (and gets a ``--help``
run too), so a new command cannot skip the smoke.
"""

from __future__ import annotations

import argparse
import importlib.util
import os
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
TIMEOUT_S = 300.0
"""Per command; the slowest (bench render, bench app) take ~20 s on 2 cores."""


@dataclass(frozen=True)
class Case:
    command: tuple[str, ...]
    """The ``COMMANDS`` key this case covers."""
    args: tuple[str, ...]
    exit_code: int = 0
    stderr_has: str = ""
    """Text the one-line error must contain (exit code 2 only)."""


def _manifest(out: Path) -> Path:
    """A two-subject cohort for ``batch``: the sample, and the sample's ventricles with a bundle."""
    sample = ROOT / "touchframe" / "sample"
    path = out / "cohort.csv"
    bundle = f"{sample / 'ventricles.nii.gz'} {sample / 'af_l.trk'}"
    path.write_text(f"subject,scene\nsub-01,sample\nsub-02,{bundle}\n")
    return path


def _cases(out: Path) -> list[Case]:
    """The smallest run of each command; ``out`` is a scratch folder for what they write."""
    vtk = importlib.util.find_spec("vtkmodules") is not None
    log = str(ROOT / "recordings" / "plane_x.jsonl")
    return [
        Case(("replay",), ("replay", log, "--final")),
        Case(("scene", "check"), ("scene", "check", "sample")),
        Case(("scene", "new"), ("scene", "new", str(ROOT / "touchframe" / "sample" / "ventricles.nii.gz"),
                                "--out", str(out / "new.toml"))),
        Case(("render",), ("render", "sample", "--size", "96x72", "--out", str(out / "render.png"))),
        Case(("render",), ("render", str(ROOT / "touchframe" / "sample" / "brain_mask.nii.gz"),
                           str(ROOT / "touchframe" / "sample" / "af_l.trk"), "--fibers", "both",
                           "--size", "96x72", "--out", str(out / "ends.png"))),
        Case(("render",), ("render", "sample", "--fibers", "dots", "--out", str(out / "never.png")),
             2, "invalid choice"),
        Case(("render",), ("render", str(ROOT / "touchframe" / "sample" / "af_l.trk"), "--clip", "inside",
                           "--size", "96x72", "--out", str(out / "clip.png"))),
        Case(("render",), ("render", "sample", "--clip", "half", "--out", str(out / "never.png")),
             2, "invalid choice"),
        Case(("batch",), ("batch", str(_manifest(out)), "--out", str(out / "batch"), "--workers", "1",
                          "--size", "96x72", "--ssaa", "1")),
        Case(("explore",), ("explore", "--headless", "--out", str(out / "explore"))),
        Case(("bench", "input"), ("bench", "input", "--events", "20000", "--runs", "1")),
        Case(("bench", "devices"), ("bench", "devices", "--reports", "1000", "--runs", "1")),
        Case(("bench", "select"), ("bench", "select", "--streamlines", "2000", "--runs", "1")),
        Case(("bench", "scale"), ("bench", "scale", "--streamlines", "2000", "--size", "96x72",
                                  "--runs", "1")),
        Case(("bench", "render"), ("bench", "render", "--size", "96x72", "--runs", "1")),
        Case(("bench", "batch"), ("bench", "batch", "--subjects", "2", "--workers", "1", "--size", "96x72")),
        Case(("bench", "app"), ("bench", "app", "--size", "160x120", "--seconds", "2")),
        Case(("bench", "tradeoffs"), ("bench", "tradeoffs", "--tiny", "--out", str(out / "tradeoffs"))),
        # vtk is an optional extra: without it, one line and exit code 2
        Case(("bench", "vtk"), ("bench", "vtk", "--size", "96x72", "--runs", "1"),
             *((0, "") if vtk else (2, "needs VTK"))),
        # the scratch folder's cache ($TOUCHFRAME_CACHE_DIR, _env): the user's own is never cleared
        Case(("cache", "list"), ("cache", "list")),
        Case(("cache", "clear"), ("cache", "clear")),
        Case(("devices", "list"), ("devices", "list")),
        Case(("devices", "decode"),
             ("devices", "decode", str(ROOT / "devices" / "hid" / "fixtures" / "smart_two_fingers.hid"))),
        Case(("record",), ("record", "--device", f"replay:{log}", "--out", str(out / "recorded.jsonl"),
                           "--seconds", "0.5")),
        Case(("record",), ("record", "--device", "nosuch:device", "--out", str(out / "never.jsonl")),
             2, "unknown device"),
        # tuio: a loopback listener that hears nothing for 0.5 s; an open bind without an allow list
        Case(("record",), ("record", "--device", "tuio://127.0.0.1:0", "--surface", "1650x930",
                           "--out", str(out / "tuio.jsonl"), "--seconds", "0.5")),
        Case(("record",), ("record", "--device", "tuio://0.0.0.0:3333", "--out", str(out / "never.jsonl")),
             2, "needs --tuio-allow"),
    ]


def _touchframe() -> list[str]:
    """The installed console script next to this Python, else ``python -m touchframe``."""
    script = Path(sys.executable).with_name("touchframe")
    return [str(script)] if script.exists() else [sys.executable, "-m", "touchframe"]


def _env(cwd: Path) -> dict[str, str]:
    """No display (CI has none; the commands must say so themselves, not crash), and the
    caches in the scratch folder (``cache clear`` is a case)."""
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY", "SDL_VIDEODRIVER")}
    return {**env, "TOUCHFRAME_CACHE_DIR": str(cwd / "cache")}


def _problem(result: subprocess.CompletedProcess[str], exit_code: int, stderr_has: str) -> str | None:
    """What is wrong with one run (None: nothing)."""
    for stream in (result.stdout, result.stderr):
        if "Traceback (most recent call last)" in stream:
            return "a traceback:\n" + stream[stream.index("Traceback"):][-3000:]
    if result.returncode != exit_code:
        return f"exit code {result.returncode}, expected {exit_code}:\n{result.stderr[-3000:]}"
    if exit_code == 2:
        lines = result.stderr.strip().splitlines()
        if len(lines) != 1 or stderr_has not in lines[0]:
            return f"expected one line on stderr with {stderr_has!r}, got:\n{result.stderr[-3000:]}"
    return None


def run(cases: list[Case], cwd: Path) -> int:
    """Run the cases in ``cwd``; one line each; the number that failed."""
    failed = 0
    for case in cases:
        start = time.perf_counter()
        try:
            result = subprocess.run([*_touchframe(), *case.args], cwd=cwd, env=_env(cwd), text=True,
                                    capture_output=True, timeout=TIMEOUT_S, stdin=subprocess.DEVNULL)
            problem = _problem(result, case.exit_code, case.stderr_has)
        except subprocess.TimeoutExpired:
            problem = f"still running after {TIMEOUT_S:.0f} s"
        seconds = time.perf_counter() - start
        shown = " ".join(a.replace(str(cwd), "$TMP").replace(str(ROOT) + "/", "") for a in case.args)
        print(f"{'ok  ' if problem is None else 'FAIL'} {seconds:6.1f} s  exit {case.exit_code}  "
              f"touchframe {shown}", flush=True)
        if problem is not None:
            failed += 1
            print("     " + problem.replace("\n", "\n     "), flush=True)
    return failed


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--only", default=None, help="run only the cases whose command line has WORD")
    args = parser.parse_args(argv)

    from touchframe.commands.table import COMMANDS  # the installed package: the venv this script runs in

    with tempfile.TemporaryDirectory(prefix="touchframe-smoke-") as scratch:
        cwd = Path(scratch)
        cases = _cases(cwd)
        missing = {c.words for c in COMMANDS} - {case.command for case in cases}
        if missing:
            print(f"FAIL no smoke case for: {', '.join(' '.join(k) for k in sorted(missing))}")
            return 1
        words = sorted(c.words for c in COMMANDS)
        helps = [Case((), ("--help",))] + [Case(key, (*key, "--help")) for key in words]
        cases = helps + cases
        if args.only:
            cases = [c for c in cases if args.only in " ".join(c.args)]
        print(f"smoke: {len(cases)} commands, {' '.join(_touchframe())}, in $TMP = {cwd}", flush=True)
        start = time.perf_counter()
        failed = run(cases, cwd)
    seconds = time.perf_counter() - start
    print(f"smoke: {len(cases) - failed} ok, {failed} failed, {seconds:.0f} s", flush=True)
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
