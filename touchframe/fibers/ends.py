"""Where a streamline's end dot goes: on the nearest context surface within a snap distance.

Why snap: tracts end in the gray matter, a few mm under the surface that is drawn; a dot at the
end point itself would hide under the surface or float beside it. The thesis's experts asked
for the end points on the surface (after Mesulam and Mufson 1982), so each end moves to the
nearest point of a context surface when one lies within ``snap_mm``, and stays where it is
otherwise (an end in the white matter, far from any surface, is shown where it is).

Two kinds of surface: an iso-surface of a volume (a T1 at its iso-value, a smoothed mask at
127.5) and a triangle mesh (a surface file). On a volume the nearest point is found by Newton
steps along the gradient of the trilinear field, ``p -= (f(p) - iso) grad f / |grad f|^2``: a few
steps from a point a few mm away land on the iso-surface, in float64, for any number of points at
once, without extracting the mesh. On a mesh it is the nearest vertex (``scipy.spatial.cKDTree``),
within half an edge of the nearest point of the surface.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

NEWTON_STEPS = 12
"""Newton steps towards the iso-surface; each moves at most ``MAX_STEP_VOXELS``."""
MAX_STEP_VOXELS = 1.5
"""A step's longest move, in voxels: the field's gradient far from the surface is small and
noisy, a longer step could jump over a thin sheet of cortex."""
CONVERGED = 0.02
"""Converged where |f - iso| is below this share of the field's range at the points."""


def end_points(points: np.ndarray, offsets: np.ndarray, indices: np.ndarray | None = None) -> np.ndarray:
    """(2 S, 3) each streamline's first and last point in turn (of streamlines ``indices`` only,
    in that order, when given)."""
    if indices is None:
        first, last = offsets[:-1], offsets[1:] - 1
    else:
        first, last = offsets[indices], offsets[indices + 1] - 1
    return np.stack([points[first], points[last]], axis=1).reshape(-1, 3)


def end_rows(indices: np.ndarray) -> np.ndarray:
    """The rows ``2 i`` and ``2 i + 1`` of streamlines ``indices`` in an ``end_points`` array."""
    return (2 * np.asarray(indices, dtype=np.int64).reshape(-1, 1) + np.arange(2)).reshape(-1)


def _sample(data: np.ndarray, ijk: np.ndarray) -> np.ndarray:
    from scipy.ndimage import map_coordinates

    return map_coordinates(data, ijk.T, order=1, mode="nearest")


def snap_to_volume(ends: np.ndarray, data: np.ndarray, affine: np.ndarray, iso: float,
                   snap_mm: float) -> tuple[np.ndarray, np.ndarray]:
    """(snapped points, distance moved in mm; inf where no surface point was found within
    ``snap_mm``) of ``ends`` (N, 3 RAS+ mm) onto the iso-surface ``data == iso``."""
    ends = np.asarray(ends, dtype=np.float64)
    affine = np.asarray(affine, dtype=np.float64)
    inverse = np.linalg.inv(affine)
    ijk = ends @ inverse[:3, :3].T + inverse[:3, 3]
    field = np.asarray(data, dtype=np.float64)
    span = max(float(field.max() - field.min()), 1e-12)
    for _ in range(NEWTON_STEPS):
        value = _sample(field, ijk) - iso
        grad = np.stack([(_sample(field, ijk + 0.5 * e) - _sample(field, ijk - 0.5 * e)) for e in np.eye(3)],
                        axis=1)
        norm2 = np.einsum("ij,ij->i", grad, grad)
        scale = np.where(norm2 > 1e-12, value / np.maximum(norm2, 1e-12), 0.0)
        step = scale[:, None] * grad
        length = np.linalg.norm(step, axis=1)
        step *= np.minimum(1.0, MAX_STEP_VOXELS / np.maximum(length, 1e-12))[:, None]
        ijk = ijk - step
    done = np.abs(_sample(field, ijk) - iso) <= CONVERGED * span
    moved = ijk @ affine[:3, :3].T + affine[:3, 3]
    distance = np.linalg.norm(moved - ends, axis=1)
    distance = np.where(done & (distance <= snap_mm), distance, np.inf)
    return moved, distance


def snap_to_mesh(ends: np.ndarray, vertices: np.ndarray, snap_mm: float) -> tuple[np.ndarray, np.ndarray]:
    """(nearest vertex, distance; inf beyond ``snap_mm``) of each of ``ends`` on a mesh."""
    from scipy.spatial import cKDTree

    ends = np.asarray(ends, dtype=np.float64)
    vertices = np.asarray(vertices, dtype=np.float64).reshape(-1, 3)
    distance, index = cKDTree(vertices).query(ends, distance_upper_bound=snap_mm)
    found = np.isfinite(distance)
    moved = ends.copy()
    moved[found] = vertices[index[found]]
    return moved, np.where(found, distance, np.inf)


def nearest_of(ends: np.ndarray, candidates: list[tuple[np.ndarray, np.ndarray]]) -> np.ndarray:
    """Each end on the nearest of the surfaces' snapped points, or where it is when none is near."""
    out = np.asarray(ends, dtype=np.float64).copy()
    best = np.full(len(out), np.inf)
    for moved, distance in candidates:
        closer = distance < best
        out[closer] = moved[closer]
        best = np.minimum(best, distance)
    return out


Snapper = Callable[[np.ndarray], tuple[np.ndarray, np.ndarray]]
"""One surface's snap of (N, 3) ends: (snapped points, distance moved; inf: not near)."""


class PlacedEnds:
    """Where each streamline's two end dots go, placed when first asked for: rows ``2 i`` and
    ``2 i + 1`` for streamline ``i``, on the nearest surface within the snap distance
    (``nearest_of``), else at the end point.

    Why on demand: snapping costs ~60 us a streamline (Newton steps on the volume), a minute at
    10^6 streamlines, while a big set draws a display prefix of a few thousand and a selection of
    it; each snap is pointwise (the field's range, the only global, is the surface's), so placing
    a subset first gives exactly the rows placing the whole set would. Placed rows are kept."""

    def __init__(self, points: np.ndarray, offsets: np.ndarray, snappers: list[Snapper]) -> None:
        self.points, self.offsets, self.snappers = points, offsets, snappers
        n = len(offsets) - 1
        self._placed = np.empty((2 * n, 3), dtype=np.float64)  # pages touched as rows are placed
        self._done = np.zeros(n, dtype=bool)

    def __len__(self) -> int:
        return len(self._placed)

    @property
    def placed(self) -> int:
        """Streamlines placed so far."""
        return int(np.count_nonzero(self._done))

    def rows(self, indices: np.ndarray | None = None) -> np.ndarray:
        """(2 k, 3) float64: the end dots of streamlines ``indices`` (all when None), in order."""
        if indices is None:
            indices = np.arange(len(self._done))
        indices = np.asarray(indices, dtype=np.int64).reshape(-1)
        todo = np.unique(indices[~self._done[indices]])
        if len(todo):
            ends = end_points(self.points, self.offsets, todo)
            self._placed[end_rows(todo)] = nearest_of(ends, [snap(ends) for snap in self.snappers])
            self._done[todo] = True
        return self._placed[end_rows(indices)]

    def __array__(self, dtype: Any = None, copy: Any = None) -> np.ndarray:
        whole = self.rows()
        return whole if dtype is None else whole.astype(dtype)
