"""Fiber selection semantics on hand-made cases with exact expectations, and partial selection."""

from __future__ import annotations

import numpy as np
import pytest

from touchframe.commands.bench.tractogram_synth import MNI_BOUNDS, decimate, synthetic_tractogram
from touchframe.fibers.boxes import box_bounds, segments_hit
from touchframe.fibers.clip import clip
from touchframe.fibers.index import FiberIndex
from touchframe.fibers.select import select_bruteforce
from touchframe.fibers.tractogram import Tractogram
from touchframe.scene import Box

UNIT = Box((0.5, 0.5, 0.5), (1.0, 1.0, 1.0))  # [0, 1]^3


def both(tr: Tractogram, include, exclude=(), vertex_only=False) -> list[int]:
    """The selection, asserting that brute force and index say the same."""
    brute = np.flatnonzero(select_bruteforce(tr, include, exclude, vertex_only)).tolist()
    for cell_mm in (None, 0.3, 5.0):
        assert FiberIndex(tr, cell_mm).query(include, exclude, vertex_only).tolist() == brute
    return brute


def lines(*streamlines) -> Tractogram:
    return Tractogram.from_arrays([np.array(s, dtype=np.float32) for s in streamlines])


def test_segment_crossing_with_both_vertices_outside_is_selected_but_not_by_vertices():
    tr = lines([(-1, 0.5, 0.5), (2, 0.5, 0.5)], [(-1, 3, 0.5), (2, 3, 0.5)])
    assert both(tr, [UNIT]) == [0]
    assert both(tr, [UNIT], vertex_only=True) == []


@pytest.mark.parametrize("streamline, hit", [
    ([(1, 0.5, 0.5), (2, 0.5, 0.5)], True),            # a vertex on a face
    ([(-1, 1, 0.5), (2, 1, 0.5)], True),               # the segment lies in a face's plane
    ([(-1, 1, 1), (2, 1, 1)], True),                   # along an edge
    ([(0, 2, 0.5), (2, 0, 0.5)], True),                # touches the edge x = y = 1 diagonally
    ([(0, 2, 2), (2, 0, 0)], True),                    # through the corner (1, 1, 1)
    ([(0, 2.25, 0.5), (2.25, 0, 0.5)], False),         # just past the edge
    ([(-1, 1.0000001, 0.5), (2, 1.0000001, 0.5)], False),  # float32 just above the face
    ([(1.5, -3, 0.5), (1.5, 3, 0.5)], False),          # parallel, outside
])
def test_touching_a_face_edge_or_corner_counts(streamline, hit):
    assert both(lines(streamline), [UNIT]) == ([0] if hit else [])


def test_zero_size_box_is_a_point():
    tr = lines([(0, 0, 0), (1, 1, 1)], [(0, 0, 0), (1, 0, 0)])
    on = Box((0.5, 0.5, 0.5), (0.0, 0.0, 0.0))
    assert both(tr, [on]) == [0]
    assert both(tr, [Box((0.5, 0.0, 0.0), (0.0, 0.0, 0.0))]) == [1]
    assert both(tr, [Box((0.5, 0.25, 0.5), (0.0, 0.0, 0.0))]) == []
    # a vertex exactly at the point box
    assert both(tr, [Box((1.0, 1.0, 1.0), (0.0, 0.0, 0.0))]) == [0]
    # zero thickness on one axis only: a square in the plane x = 0.5 (its edge y = z = 0
    # touches streamline 1)
    assert both(tr, [Box((0.5, 0.5, 0.5), (0.0, 1.0, 1.0))]) == [0, 1]
    assert both(tr, [Box((0.5, 0.5, 0.5), (0.0, 0.5, 0.5))]) == [0]


def test_boxes_outside_the_data_select_nothing():
    tr = synthetic_tractogram(50, seed=3)
    far = Box((500.0, 0.0, 0.0), (20.0, 20.0, 20.0))
    assert both(tr, [far]) == []
    assert both(tr, [UNIT, far]) == []
    assert both(tr, [], [far]) == list(range(50))  # excluding nowhere keeps everything


def test_two_boxes_and_exclude_boxes():
    tr = lines([(0, 0, 0), (10, 0, 0)],          # A and B
               [(0, 0, 0), (4, 0, 0)],           # A only
               [(0, 5, 0), (10, 5, 0)],          # misses both
               [(0, 0, 0), (5, 3, 0), (10, 0, 0)])  # A and B, through the exclude box
    a = Box((1, 0, 0), (2, 2, 2))
    b = Box((9, 0, 0), (2, 2, 2))
    ex = Box((5, 3, 0), (1, 1, 1))
    assert both(tr, [a, b]) == [0, 3]
    assert both(tr, [a, b], [ex]) == [0]
    assert both(tr, [a]) == [0, 1, 3]
    assert both(tr, [], [ex]) == [0, 1, 2]
    assert both(tr, []) == [0, 1, 2, 3]


def test_single_point_streamlines():
    tr = lines([(0.5, 0.5, 0.5)], [(3, 3, 3)], [(1, 1, 1)], [(0, 0, 0), (3, 3, 3)])
    assert both(tr, [UNIT]) == [0, 2, 3]
    assert both(tr, [UNIT], vertex_only=True) == [0, 2, 3]
    assert both(tr, [Box((3, 3, 3), (0, 0, 0))]) == [1, 3]


def test_empty_tractogram():
    tr = Tractogram.from_arrays([])
    assert tr.n_streamlines == 0 and tr.bounds is None and tr.nbytes == 8
    assert both(tr, [UNIT]) == []
    assert both(tr, []) == []


def test_tractogram_validation_messages():
    with pytest.raises(ValueError, match=r"shape \(P, 3\)"):
        Tractogram(np.zeros((4, 2)), np.array([0, 4]))
    with pytest.raises(ValueError, match="end at the number of points"):
        Tractogram(np.zeros((4, 3)), np.array([0, 3]))
    with pytest.raises(ValueError, match="streamline 1 has 0 points"):
        Tractogram(np.zeros((4, 3)), np.array([0, 2, 2, 4]))
    with pytest.raises(ValueError, match="not finite"):
        Tractogram(np.array([[0, 0, np.nan]]), np.array([0, 1]))
    with pytest.raises(ValueError, match=r"streamline 0 must have shape \(n, 3\)"):
        Tractogram.from_arrays([np.zeros((3, 2))])
    with pytest.raises(ValueError, match="box size"):
        box_bounds(Box((0, 0, 0), (1, -1, 1)))
    with pytest.raises(ValueError, match="finite"):
        box_bounds(Box((0, 0, np.inf), (1, 1, 1)))


def test_tractogram_from_packed_like_nibabel():
    data = np.arange(30, dtype=np.float32).reshape(10, 3)
    tr = Tractogram.from_packed(data, np.array([0, 4, 10]))
    assert tr.points is not None and np.shares_memory(tr.points, data)
    assert tr.lengths.tolist() == [4, 6]
    # ArraySequence after slicing: starts not back to back
    tr2 = Tractogram.from_packed(data, np.array([6, 0]), np.array([2, 3]))
    assert tr2.streamline(0).tolist() == data[6:8].tolist()
    assert tr2.streamline(-1).tolist() == data[0:3].tolist()
    tr3 = Tractogram.from_packed(data, lengths=np.array([5, 5]))
    assert tr3.offsets.tolist() == [0, 5, 10]
    with pytest.raises(ValueError, match="outside the data"):
        Tractogram.from_packed(data, np.array([8]), np.array([5]))
    with pytest.raises(IndexError):
        tr.streamline(2)
    assert tr.bounds == ((0.0, 27.0), (1.0, 28.0), (2.0, 29.0))
    assert tr.subset(np.array([1])).streamline(0).tolist() == data[4:].tolist()


def test_synthetic_tractogram_is_deterministic_smooth_and_in_the_box():
    a, b = synthetic_tractogram(300, seed=7), synthetic_tractogram(300, seed=7)
    assert np.array_equal(a.points, b.points) and np.array_equal(a.offsets, b.offsets)
    assert not np.array_equal(a.points, synthetic_tractogram(300, seed=8).points)
    assert a.lengths.min() >= 50 and a.lengths.max() <= 150
    for (lo, hi), (dlo, dhi) in zip(MNI_BOUNDS, a.bounds, strict=True):
        assert lo <= dlo and dhi <= hi
    s = a.streamline(0).astype(np.float64)
    steps = np.linalg.norm(np.diff(s, axis=0), axis=1)
    assert np.allclose(steps, 1.0, atol=1e-3)
    d = np.diff(s, axis=0)
    cos = (d[1:] * d[:-1]).sum(axis=1) / (steps[1:] * steps[:-1])
    assert np.median(cos) > 0.98  # smooth: neighbouring steps nearly parallel
    c = decimate(a, 5)
    assert c.streamline(0).tolist()[:2] == a.streamline(0)[[0, 5]].tolist()
    assert c.streamline(0).tolist()[-1] == a.streamline(0).tolist()[-1]


def test_segments_hit_direct():
    lo, hi = np.zeros(3), np.ones(3)
    a = np.array([[-1.0, 0.5, 0.5], [2.0, 2.0, 2.0], [0.5, 0.5, 0.5]])
    b = np.array([[2.0, 0.5, 0.5], [3.0, 3.0, 3.0], [0.5, 0.5, 0.5]])
    assert segments_hit(a, b, lo, hi).tolist() == [True, False, True]


# partial selection -------------------------------------------------------------------------

def _x_line() -> Tractogram:
    return lines([(float(x), 0.0, 0.0) for x in range(11)], [(0.0, 5.0, 0.0), (10.0, 5.0, 0.0)])


BOX_A = Box((2.0, 0.0, 0.0), (1.0, 2.0, 2.0))  # x 1.5..2.5
BOX_B = Box((7.0, 0.0, 0.0), (1.0, 2.0, 2.0))  # x 6.5..7.5


def test_clip_between_two_boxes():
    tr = _x_line()
    sel = FiberIndex(tr).select([BOX_A, BOX_B])
    assert sel.tolist() == [True, False]
    pieces, source = clip(tr, sel, [BOX_A, BOX_B], mode="between")
    assert source.tolist() == [0]
    assert pieces.streamline(0)[:, 0].tolist() == [2.5, 3, 4, 5, 6, 6.5]
    # order of the boxes does not matter; the piece follows the streamline
    pieces, _ = clip(tr, np.array([0]), [BOX_B, BOX_A], mode="between")
    assert pieces.streamline(0)[:, 0].tolist() == [2.5, 3, 4, 5, 6, 6.5]


def test_clip_inside_boxes():
    tr = _x_line()
    pieces, source = clip(tr, np.array([0]), [BOX_A, BOX_B], mode="inside")
    assert source.tolist() == [0, 0]
    assert pieces.streamline(0)[:, 0].tolist() == [1.5, 2, 2.5]
    assert pieces.streamline(1)[:, 0].tolist() == [6.5, 7, 7.5]


def test_clip_edge_cases():
    tr = lines([(0, 0, 0), (10, 0, 0)], [(0.5, 0.5, 0.5)])
    # a single segment through both boxes: between = the part from one box to the other
    pieces, _ = clip(tr, np.array([0]), [BOX_A, BOX_B])
    assert pieces.streamline(0)[:, 0].tolist() == [2.5, 6.5]
    # overlapping boxes: the shortest piece in both is a point
    pieces, _ = clip(tr, np.array([0]), [BOX_A, Box((2.5, 0, 0), (1, 1, 1))])
    assert pieces.streamline(0).tolist() == [[2.0, 0.0, 0.0]]
    # single point streamline inside the box
    pieces, source = clip(tr, np.array([1]), [UNIT], mode="inside")
    assert source.tolist() == [1] and pieces.streamline(0).tolist() == [[0.5, 0.5, 0.5]]
    # not passing: nothing
    pieces, source = clip(tr, np.array([1]), [BOX_A], mode="between")
    assert pieces.n_streamlines == 0 and source.size == 0
    with pytest.raises(ValueError, match="mode"):
        clip(tr, np.array([0]), [BOX_A], mode="outside")
