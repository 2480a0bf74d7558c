"""Benchmarks behind ``touchframe bench ...`` and the trades of ``bench tradeoffs``: medians,
the sizes they ran at, and a baseline measured in the same run (absolute times are noisy on a
shared machine). Measurement lives here, and only here: the renderers and the core offer it
hooks (an observer, ``touchframe.instrument``) and know no bench.
"""

from __future__ import annotations

import argparse


def add_runs_and_json(parser: argparse.ArgumentParser, runs: int,
                      per: str = "runs per measurement") -> None:
    """``--runs N`` (the median is over them) and ``--json``, as every bench reads them."""
    parser.add_argument("--runs", type=int, default=runs, help=f"{per} (median)")
    parser.add_argument("--json", action="store_true", help="print one JSON object")
