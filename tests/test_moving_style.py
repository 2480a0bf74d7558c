"""A moving frame leaves out what ``MovingStyle`` says, and only a moving frame: still frames
(prints, goldens) are drawn as before whatever its fields."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from render_rig import gl_context

from renderers.base import FrameState
from renderers.frame import OffscreenFrame
from renderers.illustrative import IllustrativeRenderer, MovingStyle
from touchframe.commands.bench import moving_trade
from touchframe.commands.bench.render_trades import sample_scene

pytestmark = pytest.mark.gl
gl = pytest.fixture(scope="module", name="gl")(gl_context)

SIZE = (160, 128)
LEAVE_ALL_OUT = MovingStyle(ssao_samples=4, stipple_density=0.0, halo_px=0.0)


@pytest.fixture(scope="module")
def sample():
    scene, projection = sample_scene(2)
    return scene, replace(projection, aspect=SIZE[0] / SIZE[1])


def _draw(gl, sample, moving_style, moving):
    scene, projection = sample
    renderer = IllustrativeRenderer(moving=moving_style)
    renderer.prepare(gl, scene)
    frame = OffscreenFrame(gl)
    state = FrameState(planes=tuple(float(c) for c in scene.bounds.center), moving=moving)
    try:
        image = frame.render(renderer, projection, SIZE, 1, state=state, overlays=False)
        return image, renderer.slice_layer.count
    finally:
        frame.release()
        renderer.release()
        gl.targets.release()


def test_a_still_frame_ignores_the_moving_style(gl, sample):
    default, dots = _draw(gl, sample, MovingStyle(), moving=False)
    stripped, same_dots = _draw(gl, sample, LEAVE_ALL_OUT, moving=False)
    assert np.array_equal(default, stripped) and dots == same_dots > 0


def test_a_moving_frame_leaves_out_each_knob(gl, sample):
    still = MovingStyle(**moving_trade.STILL)
    full, dots = _draw(gl, sample, still, moving=True)
    assert dots > 0
    no_dots, none = _draw(gl, sample, replace(still, stipple_density=0.0), moving=True)
    assert none == 0 and not np.array_equal(full, no_dots)
    for knob in ({"ssao_samples": 4}, {"halo_px": 0.0}):
        image, _ = _draw(gl, sample, replace(still, **knob), moving=True)
        assert not np.array_equal(full, image), knob


def test_compare_counts_shared_ink():
    paper = np.full((2, 2, 3), 255, np.uint8)
    ink = paper.copy()
    ink[0, 0] = 0
    more = ink.copy()
    more[1, 1] = 0
    assert moving_trade.compare(ink, ink) == {"mae": 0.0, "ink_iou": 1.0}
    assert moving_trade.compare(more, ink) == {"mae": round(255 / 4, 3), "ink_iou": 0.5}
    assert moving_trade.compare(paper, paper)["ink_iou"] == 1.0


def test_indexed_meshes_draw_the_same_pixels_with_a_sixth_of_the_vertices(gl, sample):
    """``index_meshes`` (the explorer's moving renderer): the same triangles through an index
    buffer of the distinct vertices, so the same frame, cut by the planes (the ``CUT`` variant's
    vertex arrays) and not, moving and still."""
    scene, projection = sample
    renderer = IllustrativeRenderer()
    renderer.prepare(gl, scene)
    frame = OffscreenFrame(gl)
    states = [FrameState(moving=True), FrameState(planes=tuple(float(c) for c in scene.bounds.center))]
    try:
        before = [frame.render(renderer, projection, SIZE, 1, state=s, overlays=False) for s in states]
        counts = [m.buffer.vertex_count for m in renderer._meshes]
        renderer.index_meshes()
        assert [m.buffer.vertex_count for m in renderer._meshes] == counts  # now the index's count
        distinct = [m.buffer.vbo.size // 16 for m in renderer._meshes]
        assert all(4 * d < c for d, c in zip(distinct, counts, strict=True))  # marching cubes: ~6x
        after = [frame.render(renderer, projection, SIZE, 1, state=s, overlays=False) for s in states]
        assert all(np.array_equal(a, b) for a, b in zip(before, after, strict=True))
        assert renderer.memory()[0].bytes < counts[0] * 16  # the vertices and the index, not 3 per triangle
    finally:
        frame.release()
        renderer.release()
        gl.targets.release()


def test_distinct_vertices_index_the_first_occurrences_in_order():
    from renderers.mesh_normal import VERTEX_DTYPE, distinct_vertices

    rows = np.zeros(6, VERTEX_DTYPE)
    rows["position"] = [[0, 0, 0], [1, 0, 1], [0, 1, 2], [0, 1, 2], [1, 0, 1], [1, 1, 3]]
    rows["normal"] = [7, 7, 7, 7, 7, 8]
    vertices, index = distinct_vertices(rows.tobytes())
    assert index.dtype == np.uint32 and index.tolist() == [0, 1, 2, 2, 1, 3]
    assert np.array_equal(np.frombuffer(vertices, VERTEX_DTYPE)[index], rows)
    # vertices that share z and the normal (the sort's word) but not x, y: never merged, at worst
    # one kept twice
    rows["position"][:, 2] = 0
    rows["normal"] = 7
    vertices, index = distinct_vertices(rows.tobytes())
    assert np.array_equal(np.frombuffer(vertices, VERTEX_DTYPE)[index], rows)
    assert 4 <= len(vertices) // 16 <= 5
    assert distinct_vertices(b"")[1].size == 0
