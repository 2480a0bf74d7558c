"""The issue's "done when" for a second render, measured as a user meets it, in one run.

    python tools/second_render.py [--streamlines 3000000] [--folder DIR] [--size WxH]

Writes a whole-brain-like .tck (``touchframe bench scale``'s synthetic tractogram), then, each in
a fresh process: nibabel's eager load (its time and peak private memory), ``touchframe render
FILE.tck`` on an empty cache (it converts), and ``touchframe render`` again (mapped from the
cache). Private memory is the peak RssAnon of the process, sampled from ``/proc/PID/status``;
a render's time is its whole process, Python's start and imports included. Prints JSON, with
the second render's time and private memory over nibabel's (the goal: at most 0.25 each).
Why a tool and not a test: the issue's size is a 3.9 GB file and minutes of work.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def timed(command: list[str], env: dict[str, str]) -> dict[str, float]:
    """Wall time and peak RssAnon / RssFile (MB) of one process running ``command``."""
    from touchframe.commands.bench.scale import MemorySampler

    start = time.perf_counter()
    process = subprocess.Popen(command, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    with MemorySampler(process.pid) as memory:
        _, err = process.communicate()
    seconds = time.perf_counter() - start
    if process.returncode:
        raise SystemExit(f"{' '.join(command)} failed ({process.returncode}): {err.strip()[-500:]}")
    return {"s": seconds, "anon_mb": memory.peak["RssAnon"], "file_mb": memory.peak["RssFile"]}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--streamlines", type=int, default=3_000_000)
    parser.add_argument("--folder", default=None, help="where the .tck and the cache go (default: temp)")
    parser.add_argument("--size", default="880x720")
    args = parser.parse_args(argv)
    with tempfile.TemporaryDirectory(prefix="touchframe-second-render-", dir=args.folder) as tmp:
        path = os.path.join(tmp, f"whole_brain_{args.streamlines}.tck")
        env = {**os.environ, "PYTHONPATH": str(ROOT), "TOUCHFRAME_CACHE_DIR": os.path.join(tmp, "cache")}
        python = [sys.executable, "-c"]
        subprocess.run([*python, "import touchframe.commands.bench.scale as b; "
                        f"b.write_file({path!r}, {args.streamlines}, 0)"], env=env, check=True)
        nibabel = timed([*python, f"import nibabel; nibabel.streamlines.load({path!r})"], env)
        render = [sys.executable, "-m", "touchframe", "render", path, "--size", args.size, "--ssaa", "1"]
        first = timed([*render, "--out", os.path.join(tmp, "first.png")], env)
        second = timed([*render, "--out", os.path.join(tmp, "second.png")], env)
        same = Path(tmp, "first.png").read_bytes() == Path(tmp, "second.png").read_bytes()
    result = {"streamlines": args.streamlines, "nibabel": nibabel, "first_render": first,
              "second_render": second, "same_png": same,
              "second_over_nibabel_s": second["s"] / nibabel["s"],
              "second_over_nibabel_anon": second["anon_mb"] / nibabel["anon_mb"]}
    print(json.dumps(result, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
