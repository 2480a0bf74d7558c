"""The .tck chunk parse's two forms agree row for row, and a small file loads no numba.

Why two forms (``tck.COMPILED_FROM_BYTES``): the compiled loop wins on big files, but loading
numba costs a process ~1 s, which a small file (the sample's bundles) would put in front of the
explorer's first frame."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest
from conftest import ROOT

from touchframe.data.tractogram_formats.tck import parse_rows_numpy
from touchframe.data.tractogram_formats.tck_parse import parse_rows


def _chunks(seed: int) -> list[np.ndarray]:
    """Random rows: points, delimiters (NaN rows, some back to back), a few bad points (inf, a
    lone NaN), cut into chunks at random places so runs carry across them."""
    rng = np.random.default_rng(seed)
    n = int(rng.integers(1, 400))
    rows = rng.normal(size=(n, 3)).astype(np.float32)
    kind = rng.random(n)
    rows[kind < 0.15] = np.nan
    bad = (kind > 0.97)
    rows[bad, rng.integers(0, 3, bad.sum())] = rng.choice([np.inf, -np.inf, np.nan], bad.sum())
    cuts = np.sort(rng.integers(0, n + 1, int(rng.integers(0, 5))))
    return np.split(rows, cuts)


@pytest.mark.parametrize("seed", range(60))
def test_the_numpy_and_the_compiled_parse_agree_row_for_row(seed: int) -> None:
    chunks = _chunks(seed)
    total = sum(len(c) for c in chunks)
    results = []
    for parse in (parse_rows_numpy, parse_rows):
        out = np.full((total, 3), -7.0, np.float32)
        at = run = bad = 0
        lengths: list[int] = []
        for chunk in chunks:
            scratch = np.zeros(max(1, len(chunk)), np.int64)
            at, run, k, not_finite = parse(np.ascontiguousarray(chunk), out, at, run, scratch)
            bad += not_finite
            lengths += scratch[:k].tolist()
        results.append((out[:at].copy(), lengths, run, bad))
    (p0, l0, r0, b0), (p1, l1, r1, b1) = results
    assert np.array_equal(p0, p1) and l0 == l1 and r0 == r1 and b0 == b1
    assert sum(l0) + r0 == len(p0)  # every point is in a streamline or the open run


def test_a_small_tck_is_read_without_loading_numba(tmp_path) -> None:
    from touchframe.data.tractogram_formats.tck import COMPILED_FROM_BYTES, write_tck

    points = np.random.default_rng(1).normal(size=(3000, 3)).astype(np.float32)
    path = tmp_path / "small.tck"
    write_tck(path, points, np.arange(0, 3001, 30))
    assert path.stat().st_size < COMPILED_FROM_BYTES
    code = ("import sys\nfrom touchframe.data.tractogram_files import TractogramFile\n"
            f"t = TractogramFile({str(path)!r}).tractogram\n"
            "print(len(t.offsets) - 1, 'numba' in sys.modules)")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT,
                          timeout=120)
    assert done.returncode == 0, done.stderr[-2000:]
    assert done.stdout.split() == ["100", "False"]
