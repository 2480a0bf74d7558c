"""Phantoms: synthetic volumes and scenes whose true geometry is known, built in memory.

Why here, beside ``renderers.meshes``: the benches, the trades and the tests measure on them
(an error needs a truth; a timing needs a scene that does not depend on a data file), and
production code (``touchframe bench vtk``'s gyroid) uses one too, so they belong to no bench.

- ``IsoCase``: a volume, its iso-value and, when known, the exact distance to its surface
  (what ``touchframe.commands.bench.isosurface_trade.bench_isosurface`` measures an extraction against);
- ``sphere_case``, ``torus_case``: signed distance fields with analytic surfaces;
- ``gyroid_surface``: a closed-form surface of any triangle count (``--mesh-triangles``);
- ``far_sphere_scene``: a smooth sphere at brain-like world coordinates (position precision);
- ``spheres_scene``: two overlapping spheres, a ring-shaped crease (SSAO, supersampling).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from renderers.meshes import icosphere


@dataclass(frozen=True)
class IsoCase:
    """A volume to extract at ``iso``, with the distance to its true surface when one is known."""

    name: str
    data: np.ndarray
    affine: np.ndarray
    iso: float
    distance: Callable[[np.ndarray], np.ndarray] | None = None
    """Distance (mm) of world points (N, 3) to the true surface; None: no analytic surface."""


def sphere_case(n: int = 128, radius: float = 50.0) -> IsoCase:
    """A signed distance field of a sphere (> 0 inside) on an n^3 grid of 1 mm voxels, centre off
    the grid's symmetry (no ties), iso 0."""
    centre = np.array([(n - 1) / 2 + 0.31, (n - 1) / 2 - 0.17, (n - 1) / 2 + 0.07])
    grid = np.indices((n, n, n), dtype=np.float64)
    r = np.sqrt(sum((grid[i] - centre[i]) ** 2 for i in range(3)))
    data = (radius - r).astype(np.float32)
    return IsoCase(f"sphere{n}", data, np.eye(4), 0.0,
                   lambda p: np.abs(np.linalg.norm(p - centre, axis=1) - radius))


def torus_case(n: int, major: float | None = None, minor: float | None = None) -> IsoCase:
    """A signed distance field of a torus about z (major radius 0.3 n, minor 0.12 n; > 0 inside,
    like ``sphere_case``) on an n^3 grid of 1 mm voxels, iso 0."""
    big = 0.3 * n if major is None else major
    small = 0.12 * n if minor is None else minor
    centre = np.array([(n - 1) / 2 + 0.23, (n - 1) / 2 - 0.11, (n - 1) / 2 + 0.05])

    def tube(q: np.ndarray) -> np.ndarray:
        """Distance of points (relative to the centre) to the torus's core circle."""
        return np.hypot(np.hypot(q[:, 0], q[:, 1]) - big, q[:, 2])

    def distance(p: np.ndarray) -> np.ndarray:
        return np.abs(tube(p - centre) - small)

    g = np.indices((n, n, n), dtype=np.float64).reshape(3, -1).T - centre
    data = small - tube(g)
    return IsoCase(f"torus{n}", data.reshape(n, n, n).astype(np.float32), np.eye(4), 0.0, distance)


GYROID_TRIANGLES_PER_CELL = 9.58
"""Marching-cubes triangles of the gyroid per n^2 k (n voxels a side, k periods), measured with
scikit-image at n = 128..192, 32 voxels a period: within 0.3 % over that range."""
GYROID_MIN_TRIANGLES = 1000
"""Below this the 16-voxel floor of the grid makes the count meaningless."""


def gyroid_surface(triangles: int, center: tuple[float, float, float], side_mm: float = 150.0) -> Any:
    """A ``VolumeSurface``: the gyroid sin x cos y + sin y cos z + sin z cos x = 0 on a cube of
    ``side_mm`` around ``center``, sampled so marching cubes gives about ``triangles``.

    Why a gyroid: a closed-form surface that fills the view evenly at any triangle count (the
    sample brain only comes at 0.39 M), with creases for the SSAO and curvature for the strokes.
    Raises ``ValueError`` below ``GYROID_MIN_TRIANGLES`` (the CLIs say it as a usage error first).
    """
    from renderers.base import VolumeSurface

    if triangles < GYROID_MIN_TRIANGLES:
        raise ValueError(f"a gyroid needs at least {GYROID_MIN_TRIANGLES} triangles, got {triangles}")
    n = max(16, round((32.0 * triangles / GYROID_TRIANGLES_PER_CELL) ** (1.0 / 3.0)))
    k = n / 32.0
    x = np.linspace(0.0, 2.0 * np.pi * k, n)
    gx, gy, gz = np.meshgrid(x, x, x, indexing="ij")
    field = np.sin(gx) * np.cos(gy) + np.sin(gy) * np.cos(gz) + np.sin(gz) * np.cos(gx)
    step = side_mm / (n - 1)
    affine = np.diag([step, step, step, 1.0])
    affine[:3, 3] = np.asarray(center, dtype=np.float64) - side_mm / 2.0
    return VolumeSurface("gyroid", field.astype(np.float32), affine, 0.0)


def far_sphere_scene(center: tuple[float, float, float] = (100.0, 90.0, 80.0), radius: float = 30.0) -> Any:
    """A ``RenderScene``: a smooth sphere (icosphere, 5 subdivisions) at brain-like world
    coordinates (float16 steps 0.0625 mm at 64..128; its view depths, a few hundred mm, step by
    0.125-0.25 mm in float16)."""
    from renderers.base import RenderScene, TriangleMesh
    from touchframe.scene import Bounds

    v, n = icosphere(radius, center, subdivisions=5)
    b = Bounds(tuple((c - 1.5 * radius, c + 1.5 * radius) for c in center))  # type: ignore[arg-type]
    return RenderScene(b, (TriangleMesh("sphere", v, n, (0.8, 0.8, 0.8, 1.0)),), ())


def spheres_scene() -> tuple[Any, Any]:
    """(``RenderScene``, ``Projection``): two overlapping spheres (r 30 mm, centres 40 mm apart),
    a ring-shaped crease, seen 30 degrees from above; no files to load, no extraction."""
    from renderers.base import RenderScene, TriangleMesh
    from touchframe.camera import Camera, Projection
    from touchframe.scene import Bounds

    meshes = tuple(TriangleMesh(f"sphere{i}", *icosphere(30.0, (x, 0.0, 0.0), subdivisions=4))
                   for i, x in enumerate((-20.0, 20.0)))
    bounds = Bounds(((-55.0, 55.0), (-35.0, 35.0), (-35.0, 35.0)))
    camera = Camera(rotation=(0.9659258262890683, 0.25881904510252074, 0.0, 0.0))  # 30 deg about x
    return RenderScene(bounds, meshes), Projection(camera, bounds.center, bounds.radius, 1.0, 30.0)
