"""Two GL contexts in one process (llvmpipe): a frame on one after another was made, used and
released draws what it drew before (``GLContext.make_current``)."""

from __future__ import annotations

import numpy as np
import pytest
from render_rig import projection, scene, sphere_mesh

from renderers.frame import OffscreenFrame
from renderers.gl import GLContext
from renderers.illustrative import IllustrativeRenderer
from touchframe.camera import Camera

pytestmark = pytest.mark.gl


def sphere_frame(gl: GLContext, renderer: IllustrativeRenderer) -> np.ndarray:
    """A hatched sphere (prepare, then a frame)."""
    renderer.prepare(gl, scene([sphere_mesh()]))
    return OffscreenFrame(gl).render(renderer, projection(Camera(zoom=2.0), 4 / 3), (160, 120), 1)


def test_a_frame_after_another_context_was_used_and_released_is_unchanged():
    first = GLContext.create()
    renderer = IllustrativeRenderer()
    before = sphere_frame(first, renderer)
    other = GLContext.create()
    elsewhere = IllustrativeRenderer()
    assert np.array_equal(sphere_frame(other, elsewhere), before)  # the same picture there
    elsewhere.release()
    other.release()
    after = sphere_frame(first, renderer)                          # prepare and frame: current again
    renderer.release()
    first.release()
    assert 0.01 < (before < 128).mean() < 0.5
    assert np.array_equal(after, before)
