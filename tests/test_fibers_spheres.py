"""Sphere selection: the exact segment/sphere test, and the index agreeing with brute force."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
from fiber_strategies import cells, centre, point, tractograms
from hypothesis import given, settings
from hypothesis import strategies as st

from touchframe.commands.bench.tractogram_synth import synthetic_tractogram
from touchframe.fibers.index import FiberIndex
from touchframe.fibers.regions import region_key
from touchframe.fibers.select import select_bruteforce
from touchframe.fibers.spheres import (
    SphereBounds,
    segment_interval_sphere,
    segments_hit_sphere,
    sphere_bounds,
)
from touchframe.fibers.tractogram import Tractogram
from touchframe.scene import Box, Sphere

radius = st.one_of(st.just(0.0), st.sampled_from([0.5, 1.0, 2.0, 3.0]), st.floats(0.0, 8.0),
                   st.just(1000.0))
spheres = st.builds(Sphere, centre, radius)
boxes = st.builds(lambda c, s: Box(c, (s, s, s)), centre, st.sampled_from([0.0, 1.0, 3.0, 12.0]))


def _exact_hit(a: np.ndarray, b: np.ndarray, c: np.ndarray, r: float) -> bool:
    """The same question answered one segment at a time, in Python floats (the reference of
    the reference): nearest point on the segment, or the vertex itself when it has no length."""
    d = b - a
    dd = float(d @ d)
    t = 0.0 if dd == 0.0 else min(1.0, max(0.0, float((c - a) @ d) / dd))
    p = a + t * d
    return math.dist(p, c) <= r


def reference(tr, include, exclude=(), vertex_only=False):
    return np.flatnonzero(select_bruteforce(tr, include, exclude, vertex_only))


@settings(max_examples=150, deadline=None)
@given(tractograms, st.lists(st.one_of(spheres, spheres, boxes), min_size=0, max_size=3),
       st.lists(spheres, max_size=2), cells)
def test_sphere_query_equals_bruteforce(tr, include, exclude, cell_mm):
    index = FiberIndex(tr, cell_mm)
    expected = reference(tr, include, exclude)
    assert index.query(include, exclude).tolist() == expected.tolist()
    assert index.query(include, exclude).tolist() == expected.tolist()  # cached answers
    vertex = index.query(include, exclude, vertex_only=True)
    assert vertex.tolist() == reference(tr, include, exclude, vertex_only=True).tolist()
    if not exclude:
        assert set(vertex.tolist()) <= set(expected.tolist())


@settings(max_examples=60, deadline=None)
@given(tractograms, spheres, spheres, st.lists(st.tuples(st.integers(0, 2), st.sampled_from(
    [-1.0, -0.5, 0.5, 1.0, 0.25])), min_size=1, max_size=8), cells)
def test_dragging_a_sphere_stays_exact(tr, a, b, moves, cell_mm):
    index = FiberIndex(tr, cell_mm)
    for step, (axis, delta) in enumerate(moves):
        moving = a if step % 4 < 2 else b
        c = list(moving.center)
        c[axis] += delta
        moved = Sphere(tuple(c), moving.radius)
        if moving is a:
            a = moved
        else:
            b = moved
        assert index.query([a, b]).tolist() == reference(tr, [a, b]).tolist()


@settings(max_examples=300, deadline=None)
@given(point, point, centre, st.floats(0.0, 6.0))
def test_segment_sphere_test_matches_the_nearest_point_away_from_the_surface(a, b, c, r):
    a, b, c = np.array(a), np.array(b), np.array(c)
    got = bool(segments_hit_sphere(a[None], b[None], c, r)[0])
    d = b - a
    dd = float(d @ d)
    t = 0.0 if dd == 0.0 else min(1.0, max(0.0, float((c - a) @ d) / dd))
    distance = math.dist(a + t * d, c)
    if abs(distance - r) > 1e-9 * max(1.0, r):  # off the surface: no rounding can decide it
        assert got == (distance <= r)
    assert got == bool(segments_hit_sphere(b[None], a[None], c, r)[0]) or abs(distance - r) < 1e-9


def test_segment_through_a_sphere_with_both_vertices_outside_is_selected_but_not_by_vertices():
    tr = Tractogram.from_arrays([np.array([[-5, 0, 0], [5, 0, 0]], np.float32),
                                 np.array([[-5, 3, 0], [5, 3, 0]], np.float32)])
    sphere = Sphere((0.0, 0.0, 0.0), 2.0)
    assert reference(tr, [sphere]).tolist() == [0]
    assert reference(tr, [sphere], vertex_only=True).tolist() == []
    assert FiberIndex(tr, 1.0).query([sphere]).tolist() == [0]


def test_touching_the_surface_counts_and_zero_radius_is_a_point():
    tr = Tractogram.from_arrays([np.array([[-5, 2, 0], [5, 2, 0]], np.float32),  # tangent at y=2
                                 np.array([[4, -4, 1]], np.float32),                # single point
                                 np.array([[3, 3, 3], [3, 3, 3]], np.float32)])     # zero length
    assert reference(tr, [Sphere((0.0, 0.0, 0.0), 2.0)]).tolist() == [0]
    assert reference(tr, [Sphere((4.0, -4.0, 1.0), 0.0)]).tolist() == [1]
    assert reference(tr, [Sphere((3.0, 3.0, 3.5), 0.5)]).tolist() == [2]
    assert reference(tr, [Sphere((3.0, 3.0, 3.6), 0.5)]).tolist() == []
    for cell in (None, 0.3, 2.0):
        index = FiberIndex(tr, cell)
        assert index.query([Sphere((0.0, 0.0, 0.0), 2.0)]).tolist() == [0]
        assert index.query([Sphere((3.0, 3.0, 3.5), 0.5)]).tolist() == [2]


def test_zero_length_segments_give_no_nan():
    a = np.array([[1.0, 2.0, 3.0], [0.0, 0.0, 0.0]])
    with np.errstate(all="raise"):
        hit = segments_hit_sphere(a, a.copy(), np.array([1.0, 2.0, 3.5]), 0.4)
        both = segment_interval_sphere(a, a.copy(), np.array([0.0, 0.0, 0.0]), 1.0)
    assert hit.tolist() == [False, False]
    assert both[0].tolist() == [False, True]


def test_two_spheres_and_an_exclude_sphere_on_synthetic_fibers():
    tr = synthetic_tractogram(300, seed=3)
    a, b = Sphere((-20.0, 0.0, 0.0), 15.0), Sphere((20.0, 0.0, 0.0), 15.0)
    ex = Sphere((0.0, 0.0, 0.0), 5.0)
    index = FiberIndex(tr)
    want = reference(tr, [a, b], [ex])
    assert index.query([a, b], [ex]).tolist() == want.tolist()
    # and the Python-float reference agrees on every streamline off the surfaces
    pts, offsets = tr.points.astype(np.float64), tr.offsets
    mine = []
    for s in range(tr.n_streamlines):
        p = pts[offsets[s]:offsets[s + 1]]
        segs = list(itertools.pairwise(p)) or [(p[0], p[0])]
        through = [any(_exact_hit(u, v, np.array(sp.center), sp.radius) for u, v in segs)
                   for sp in (a, b, ex)]
        if through[0] and through[1] and not through[2]:
            mine.append(s)
    assert mine == want.tolist()


def test_sphere_interval_ends_lie_on_the_surface():
    a, b = np.array([[-5.0, 0.0, 0.0]]), np.array([[5.0, 0.0, 0.0]])
    hit, t0, t1 = segment_interval_sphere(a, b, np.array([0.0, 0.0, 0.0]), 2.0)
    assert hit.tolist() == [True]
    assert (t0[0], t1[0]) == pytest.approx((0.3, 0.7))


def test_bad_spheres_are_one_line_errors():
    with pytest.raises(ValueError, match="radius must be >= 0"):
        sphere_bounds(Sphere((0.0, 0.0, 0.0), -1.0))
    with pytest.raises(ValueError, match="finite"):
        sphere_bounds(Sphere((math.nan, 0.0, 0.0), 1.0))
    assert region_key(Sphere((1, 2, 3), 4)) == SphereBounds((1.0, 2.0, 3.0), 4.0)
    assert region_key(Box((0, 0, 0), (2, 2, 2))) == ((-1.0, -1.0, -1.0), (1.0, 1.0, 1.0))


def test_clip_between_and_inside_two_spheres():
    from touchframe.fibers.clip import clip

    tr = Tractogram.from_arrays([np.array([[-10, 0, 0], [-4, 0, 0], [4, 0, 0], [10, 0, 0]], np.float32)])
    a, b = Sphere((-5.0, 0.0, 0.0), 2.0), Sphere((5.0, 0.0, 0.0), 2.0)
    pieces, source = clip(tr, np.array([True]), [a, b], "between")
    assert source.tolist() == [0]
    assert pieces.streamline(0)[[0, -1], 0].tolist() == pytest.approx([-3.0, 3.0])
    inside, _ = clip(tr, np.array([True]), [a, b], "inside")
    assert [inside.streamline(i)[[0, -1], 0].tolist() for i in range(2)] == [
        pytest.approx([-7.0, -3.0]), pytest.approx([3.0, 7.0])]


def test_the_explorer_selects_through_the_scene_s_regions():
    """``touchframe.commands.explorer.frames.select_fibers`` asks the index for the regions that select:
    spheres in a sphere scene, boxes otherwise (what both renderers then draw)."""
    from renderers.base import FiberSet, RenderScene
    from touchframe.commands.explorer.frames import select_fibers
    from touchframe.scene import Bounds, Scene

    tr = Tractogram.from_arrays([np.array([[-30, 0, 0], [30, 0, 0]], np.float32),     # both
                                 np.array([[-30, 9, 9], [30, 9, 9]], np.float32),     # boxes only
                                 np.array([[-30, 0, 40], [30, 0, 40]], np.float32)])  # neither
    bounds = Bounds(((-50.0, 50.0), (-50.0, 50.0), (-50.0, 50.0)))
    render = RenderScene(bounds, (), (FiberSet("f", tr),))
    spheres = (Sphere((-25.0, 0.0, 0.0), 10.0), Sphere((25.0, 0.0, 0.0), 10.0))
    boxes = (Box((-25.0, 0.0, 0.0), (20.0, 20.0, 20.0)), Box((25.0, 0.0, 0.0), (20.0, 20.0, 20.0)))
    indexes: dict = {}
    by_spheres = Scene(bounds=bounds, selection_mode=True, selection="spheres", spheres=spheres, boxes=boxes)
    assert np.flatnonzero(select_fibers(by_spheres, render, indexes)["f"]).tolist() == [0]
    by_boxes = Scene(bounds=bounds, selection_mode=True, spheres=spheres, boxes=boxes)
    assert np.flatnonzero(select_fibers(by_boxes, render, indexes)["f"]).tolist() == [0, 1]
