#!/usr/bin/env python3
"""Regenerate the committed stipple tile set ``renderers/stipple/wang_tiles.npz``.

    python tools/make_wang_tiles.py [--out FILE] [--points N] [--seed S]

Deterministic: the same seed and point count give the same arrays (``tests/test_stipple.py``
regenerates the default set and compares it with the committed file). ``--points`` is a
multiple of 9 (a tile's points are its 3x3 children's first points). Run it only when the
generator (``renderers.stipple.tiles.generate``) changes on purpose; it takes ~2 s.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from renderers.stipple.tiles import DEFAULT_POINTS, FILE, SEED, generate  # noqa: E402


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--out", type=Path, default=ROOT / "renderers" / "stipple" / FILE)
    parser.add_argument("--points", type=int, default=DEFAULT_POINTS, help="ranked points per tile")
    parser.add_argument("--seed", type=int, default=SEED)
    args = parser.parse_args(argv)
    if args.points < 9 or args.points % 9:
        print("make_wang_tiles: --points must be a positive multiple of 9", file=sys.stderr)
        return 2
    tiles = generate(args.points, args.seed)
    tiles.save(args.out)
    print(f"{args.out}: {tiles.points.shape[0]} tiles x {tiles.n_points} points, "
          f"{tiles.subdiv}x{tiles.subdiv} subdivision, seed {tiles.seed}, {args.out.stat().st_size} bytes")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
