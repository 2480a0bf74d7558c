"""End dots placed on demand (``PlacedEnds``) are exactly the dots placed all at once.

Why it matters: a big set draws a display prefix and selections of it, so only the drawn
streamlines' ends are snapped; a frame must not depend on which ones were drawn before."""

from __future__ import annotations

from functools import partial

import numpy as np

from renderers.base import FiberSet
from renderers.fiber_draws import end_dots
from touchframe.fibers.ends import PlacedEnds, end_points, nearest_of, snap_to_mesh, snap_to_volume
from touchframe.fibers.tractogram import Tractogram


def _ball(n: int = 40) -> tuple[np.ndarray, np.ndarray]:
    """A distance field of a 30 mm ball on a 1 mm grid centred at the origin, and its affine."""
    ax = np.arange(n, dtype=np.float64) - n / 2
    x, y, z = np.meshgrid(ax, ax, ax, indexing="ij")
    affine = np.eye(4)
    affine[:3, 3] = -n / 2
    return np.sqrt(x * x + y * y + z * z), affine


def _tractogram(seed: int = 3, n: int = 300) -> Tractogram:
    rng = np.random.default_rng(seed)
    lengths = rng.integers(2, 9, n)
    offsets = np.concatenate(([0], np.cumsum(lengths)))
    return Tractogram(rng.uniform(-19, 19, (offsets[-1], 3)).astype(np.float32), offsets)


def _snappers() -> list:
    data, affine = _ball()
    sphere = np.random.default_rng(0).normal(size=(2000, 3))
    vertices = 12.0 * sphere / np.linalg.norm(sphere, axis=1, keepdims=True)
    return [partial(snap_to_volume, data=data, affine=affine, iso=15.0, snap_mm=6.0),
            partial(snap_to_mesh, vertices=vertices, snap_mm=6.0)]


def test_a_subset_first_gives_the_rows_of_placing_every_streamline_at_once() -> None:
    t = _tractogram()
    ends = end_points(t.points, t.offsets)
    snappers = _snappers()
    whole = nearest_of(ends, [snap(ends) for snap in snappers])
    lazy = PlacedEnds(t.points, t.offsets, snappers)
    some = np.array([7, 3, 250, 3, 99])
    got = lazy.rows(some)
    assert lazy.placed == 4  # only the streamlines asked for (3 once)
    rows = (2 * some[:, None] + np.arange(2)).reshape(-1)
    assert np.array_equal(got, whole[rows])
    assert np.array_equal(lazy.rows(), whole) and lazy.placed == t.n_streamlines
    assert np.array_equal(np.asarray(lazy), whole)
    moved = np.linalg.norm(whole - ends, axis=1)
    assert (moved > 0).mean() > 0.2 and (moved == 0).mean() > 0.05  # some snapped, some left


def test_end_dots_of_a_prefix_are_the_placed_rows() -> None:
    t = _tractogram()
    snappers = _snappers()
    lazy = FiberSet("t", t, mode="endpoints", ends=PlacedEnds(t.points, t.offsets, snappers))
    ends = end_points(t.points, t.offsets)
    eager = FiberSet("t", t, mode="endpoints", ends=nearest_of(ends, [snap(ends) for snap in snappers]))
    prefix = np.arange(50, 120)
    drawn = t.subset(prefix)
    a, b = end_dots(lazy, drawn, prefix), end_dots(eager, drawn, prefix)
    assert np.array_equal(a.points, b.points) and np.array_equal(a.offsets, b.offsets)
    assert lazy.ends.placed == len(prefix)
    assert np.array_equal(end_dots(lazy).points, end_dots(eager).points)
