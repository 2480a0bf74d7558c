"""The illustrative renderer tiled equals it untiled (screen-space kernels across tile edges).

Why a tolerance and not equality: each tile rasterises with its own projection (``View.crop``),
so a vertex's window x is ``(sx ndc + tx + 1) w / 2`` in float32 instead of ``(ndc + 1) W / 2``;
the two round differently (the tile's coordinates are smaller: finer float32 steps) and the
rasteriser snaps them to its sub-pixel grid (1/256 px on llvmpipe), so once in a while an edge
moves by 1/256 px across a pixel centre. No crop factor makes that exact: the rounding is in
the rasteriser's viewport transform, not in a matrix we choose (a viewport at minus the tile
origin rounds at other offsets just the same: ``renderers/view.py``). Measured on llvmpipe:
the sample at 440x360, tiles of 256 (ssaa 1) and 512 (ssaa 2) render px: 1 of 158 400 pixels
differs; the scene below: none. The hatching, SSAO and silhouette kernels themselves see the
same neighbours in both (the overlap covers them), so the only differences are such edges.
"""

from __future__ import annotations

import numpy as np
import pytest
from render_rig import gl_context, projection, scene, sphere_mesh

from renderers.frame import OffscreenFrame
from renderers.illustrative import IllustrativeRenderer
from touchframe import quaternion as qt
from touchframe.camera import Camera

pytestmark = pytest.mark.gl
gl = pytest.fixture(scope="module", name="gl")(gl_context)


@pytest.mark.parametrize(("ssaa", "max_tile"), [(1, 100), (2, 192)])
def test_tiled_equals_untiled(gl, ssaa, max_tile):
    s = scene([sphere_mesh(), sphere_mesh(radius=12.0, center=(20.0, 25.0, 25.0), name="small")])
    camera = Camera(qt.from_axis_angle((0.3, 1.0, 0.2), 0.9), (4.0, 2.0), 1.6)
    size = (200, 150)
    r = IllustrativeRenderer()
    r.prepare(gl, s)
    frame = OffscreenFrame(gl)
    whole = frame.render(r, projection(camera, size[0] / size[1]), size, ssaa)
    assert len(frame.last_plan.origins()) == 1
    tiled = frame.render(r, projection(camera, size[0] / size[1]), size, ssaa, max_tile=max_tile)
    assert len(frame.last_plan.origins()) >= 9
    r.release()
    assert 0.01 < np.all(whole == 0, axis=2).mean() < 0.5  # strokes and silhouettes to compare
    differ = int(np.any(whole != tiled, axis=2).sum())
    assert differ <= 3, differ  # measured 0 (module docstring)
