"""Shared pieces of the renderer tests: a GL context fixture and small scenes."""

from __future__ import annotations

import numpy as np

from renderers.base import FiberSet, RenderScene, TriangleMesh
from renderers.meshes import icosphere
from touchframe.camera import Camera, Projection
from touchframe.fibers.tractogram import Tractogram
from touchframe.scene import Bounds

BOUNDS = Bounds(((-50.0, 50.0), (-50.0, 50.0), (-50.0, 50.0)))
SPHERE_R = 30.0
GRAY = (0.8, 0.8, 0.8, 1.0)
RED = (1.0, 0.0, 0.0, 1.0)


def gl_context():
    """Module-scoped in each GL test module: ``gl = pytest.fixture(scope="module")(gl_context)``."""
    from renderers.gl import GLContext

    context = GLContext.create()
    yield context
    context.release()


def sphere_mesh(color=GRAY, radius=SPHERE_R, center=(0.0, 0.0, 0.0), name="sphere") -> TriangleMesh:
    v, n = icosphere(radius, center, subdivisions=4)
    return TriangleMesh(name, v, n, color)


def fiber(points, color=RED, name="fiber") -> FiberSet:
    return FiberSet(name, Tractogram.from_arrays([np.asarray(p, dtype=np.float64) for p in points]), color)


def scene(surfaces=(), fibers=()) -> RenderScene:
    return RenderScene(BOUNDS, tuple(surfaces), tuple(fibers))


def projection(camera: Camera | None = None, aspect: float = 1.0) -> Projection:
    return Projection(camera or Camera(), BOUNDS.center, BOUNDS.radius, aspect, 30.0)
