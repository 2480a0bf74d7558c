"""Shared test helpers: paths, and running the real ``touchframe`` command."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
RECORDINGS = ROOT / "recordings"
os.environ.setdefault("TOUCHFRAME_STRICT_UNIFORMS", "1")  # unknown uniforms fail (illustrative.context)


def run_cli(*args: str, cwd: Path = ROOT, timeout: float = 120) -> subprocess.CompletedProcess:
    """The CLI as a user runs it: a separate process, its own stdout/stderr and exit code."""
    return subprocess.run([sys.executable, "-m", "touchframe", *args], cwd=cwd,
                          capture_output=True, text=True, timeout=timeout)


@pytest.fixture
def cli():
    return run_cli
