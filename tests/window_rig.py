"""Shared piece of the window tests: a child Python that opens the explorer's real kivy window.

Why a child: kivy creates its window when first imported and keeps it for the process, so each
window test runs its own interpreter, with SDL's offscreen driver (no display needed)."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from typing import Any

from conftest import ROOT


def run_offscreen(args: list[str], timeout: float) -> subprocess.CompletedProcess[str]:
    """``python ARGS…`` from the repository root with ``SDL_VIDEODRIVER=offscreen``; the test
    fails with the child's stderr unless it exits 0."""
    env = dict(os.environ, SDL_VIDEODRIVER="offscreen")
    result = subprocess.run([sys.executable, *args], cwd=ROOT, env=env, capture_output=True,
                            text=True, timeout=timeout)
    assert result.returncode == 0, result.stderr[-3000:]
    return result


def last_json(result: subprocess.CompletedProcess[str]) -> Any:
    """The object the child printed as its last line of stdout."""
    return json.loads(result.stdout.strip().splitlines()[-1])
