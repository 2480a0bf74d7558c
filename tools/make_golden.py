"""Regenerate the golden images tests/golden/*.png that tests/test_golden.py compares against.

    python tools/make_golden.py [--out tests/golden]

Run it only when a renderer's look changes on purpose (a new style default, a shader fix
that moves strokes, a changed embedded sample or default camera), after checking the new
images by eye; never to make a failing test pass without knowing why it failed. The images
are small (96x80, 1x SSAA, the embedded sample from its start view) so they stay a few KB
in git and render in about a second each on llvmpipe; they are written by the CLI itself
(``touchframe render``, i.e. ``renderers.png.write_png``), the same path the test renders.
"""

from __future__ import annotations

import argparse
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
SIZE = "96x80"
RENDERERS = ("shaded", "illustrative")


def golden_path(folder: Path, renderer: str) -> Path:
    return folder / f"sample_{renderer}_{SIZE}.png"


def render_args(renderer: str, out: Path) -> list[str]:
    """The ``touchframe`` arguments for one golden image (the test uses the same)."""
    return ["render", "sample", "--renderer", renderer, "--size", SIZE, "--ssaa", "1", "--out", str(out)]


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--out", type=Path, default=ROOT / "tests" / "golden")
    args = parser.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)
    for renderer in RENDERERS:
        path = golden_path(args.out, renderer)
        subprocess.run([sys.executable, "-m", "touchframe", *render_args(renderer, path)],
                       cwd=ROOT, check=True)
        print(f"{path.relative_to(ROOT) if path.is_relative_to(ROOT) else path}: "
              f"{path.stat().st_size} bytes")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
