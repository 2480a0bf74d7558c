"""Douglas-Peucker streamline simplification: error within the tolerance (property test),
end points kept, fewer points for a larger tolerance, chunking invisible, bad input refused."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from hypothesis import given
from hypothesis import settings as hsettings
from hypothesis import strategies as st

from touchframe.commands.bench.tractogram_synth import synthetic_tractogram
from touchframe.fibers import simplify as simplify_module
from touchframe.fibers.simplify import (
    _errors_general,
    max_error_mm,
    mean_error_mm,
    simplify_indices,
    simplify_tractogram,
)
from touchframe.fibers.tractogram import Tractogram

coordinate = st.floats(-50, 50, allow_nan=False, width=32)
streamline = st.integers(1, 40).flatmap(
    lambda n: st.lists(st.tuples(coordinate, coordinate, coordinate), min_size=n, max_size=n))


@hsettings(max_examples=60, deadline=None)
@given(st.lists(streamline, min_size=1, max_size=6), st.floats(0.01, 20.0))
def test_error_within_tolerance_and_ends_kept(streamlines, tolerance):
    tg = Tractogram.from_arrays([np.array(s, np.float32) for s in streamlines])
    out = simplify_tractogram(tg, tolerance)
    assert out.n_streamlines == tg.n_streamlines
    for i in range(tg.n_streamlines):
        a, b = tg.streamline(i), out.streamline(i)
        assert np.array_equal(a[0], b[0]) and np.array_equal(a[-1], b[-1])
        assert 2 <= len(b) <= len(a) or len(a) == len(b) == 1
    # the measure this module reports, and an independent one (distance to the whole polyline)
    assert max_error_mm(tg, out) <= tolerance * (1 + 1e-9) + 1e-9
    assert _errors_general(tg, out).max() <= tolerance * (1 + 1e-9) + 1e-9


def test_fewer_points_for_larger_tolerances_and_measured_errors():
    tg = synthetic_tractogram(300, seed=3)
    counts, errors = [], []
    for tol in (0.0, 0.05, 0.1, 0.5, 1.0, 2.0):
        out = simplify_tractogram(tg, tol)
        counts.append(out.n_points)
        errors.append((max_error_mm(tg, out), mean_error_mm(tg, out)))
        assert errors[-1][0] <= tol + 1e-9 and errors[-1][1] <= errors[-1][0]
    assert counts[0] == tg.n_points
    assert all(a > b for a, b in itertools.pairwise(counts)), counts
    assert counts[3] < 0.3 * tg.n_points                 # 1 mm steps: 0.5 mm keeps < 30 %
    assert errors[3][0] > 0.4                            # and uses the tolerance it is given
    # fast path (kept indices known) equals the general polyline distance here
    out = simplify_tractogram(tg.subset(np.arange(40)), 0.5)
    sub = tg.subset(np.arange(40))
    assert np.allclose(simplify_module._errors(sub, out), _errors_general(sub, out), atol=1e-9)


def test_chunks_do_not_change_the_result(monkeypatch):
    tg = synthetic_tractogram(60, seed=5)
    whole = simplify_indices(tg, 0.3)
    monkeypatch.setattr(simplify_module, "CHUNK_POINTS", 500)
    assert np.array_equal(simplify_indices(tg, 0.3), whole)


def test_straight_collinear_points_collapse_to_two():
    line = np.stack([np.linspace(0, 10, 11), np.zeros(11), np.zeros(11)], axis=1)
    tg = Tractogram.from_arrays([line, line[:1], line[:2]])
    out = simplify_tractogram(tg, 1e-6)
    assert out.lengths.tolist() == [2, 1, 2]
    assert max_error_mm(tg, out) < 1e-6


@pytest.mark.parametrize("tolerance", [-1.0, float("nan"), float("inf")])
def test_bad_tolerance(tolerance):
    tg = Tractogram.from_arrays([np.zeros((3, 3))])
    with pytest.raises(ValueError, match="tolerance"):
        simplify_tractogram(tg, tolerance)
