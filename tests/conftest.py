"""Shared test helpers: paths, and running the real ``touchframe`` command."""

from __future__ import annotations

import atexit
import os
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
RECORDINGS = ROOT / "recordings"
os.environ.setdefault("TOUCHFRAME_STRICT_UNIFORMS", "1")  # unknown uniforms fail (illustrative.context)
if "TOUCHFRAME_CACHE_DIR" not in os.environ:  # every cache (touchframe.cache_dir): one per run
    os.environ["TOUCHFRAME_CACHE_DIR"] = tempfile.mkdtemp(prefix="touchframe-test-cache-")
    atexit.register(shutil.rmtree, os.environ["TOUCHFRAME_CACHE_DIR"], True)


def run_cli(*args: str, cwd: Path = ROOT, timeout: float = 120) -> subprocess.CompletedProcess:
    """The CLI as a user runs it: a separate process, its own stdout/stderr and exit code."""
    return subprocess.run([sys.executable, "-m", "touchframe", *args], cwd=cwd,
                          capture_output=True, text=True, timeout=timeout)


@pytest.fixture
def cli():
    return run_cli
