"""What a scene shows, as voxel masks and points, without a renderer: for framing the camera.

``label_mask`` is the one rule for "voxels with these labels" (``renderers.scene_inputs``
smooths it into the surface it extracts); ``shown_points`` gives points on or inside every
shown thing (surface-file vertices, the voxels at or above a context's iso-value or inside
its labels, on a grid of every other voxel, and fiber points), so ``touchframe.framing``
frames what will be drawn, the same for ``render`` and ``explore``. The unsmoothed masks
differ from the drawn, smoothed surfaces by under a voxel.
"""

from __future__ import annotations

import numpy as np

from touchframe.data.spec import SceneSpec

SILHOUETTE_POINTS = 200_000
"""Points handed to the framing hull at most (a random subset of more frames to under 1 px)."""


def label_mask(data: np.ndarray, labels: tuple[int, ...]) -> np.ndarray:
    """Voxels whose value is one of ``labels``, as runs of consecutive labels (a group such as
    FreeSurfer's ``cortex``, 3, 42, 1000..2999, is three comparisons, not 2002)."""
    values = np.unique(np.asarray(labels, dtype=np.int64))
    mask = np.zeros(data.shape, dtype=bool)
    if values.size == 0:
        return mask
    breaks = np.flatnonzero(np.diff(values) != 1)
    starts = np.concatenate(([values[0]], values[breaks + 1]))
    ends = np.concatenate((values[breaks], [values[-1]]))
    for lo, hi in zip(starts, ends, strict=True):
        mask |= (data >= lo - 0.5) & (data <= hi + 0.5)
    return mask


def _voxel_points(mask: np.ndarray, affine: np.ndarray) -> np.ndarray:
    ijk = np.argwhere(mask[::2, ::2, ::2]) * 2.0
    a = np.asarray(affine, dtype=np.float64)
    return ijk @ a[:3, :3].T + a[:3, 3]


def shown_points(spec: SceneSpec) -> np.ndarray:
    """World points (N, 3) on or inside what ``spec`` draws; empty when it draws nothing."""
    parts: list[np.ndarray] = []
    for c in (c for c in spec.contexts if c.show):
        if c.surface:
            parts.append(spec.surface_file(c.path).vertices)
            continue
        volume = spec.volume(c.path)
        mask = volume.data >= spec.iso_of(c)[0] if c.label is None else label_mask(volume.data, c.label)
        parts.append(_voxel_points(mask, volume.affine))
    for o in (o for o in spec.objects if o.show):
        if o.surface:
            parts.append(spec.surface_file(o.path).vertices)
        else:
            volume = spec.volume(o.path)
            parts.append(_voxel_points(label_mask(volume.data, o.labels), volume.affine))
    for t in (t for t in spec.tractograms if t.show):
        tractogram = spec.tractogram_file(t.path).tractogram
        if tractogram.n_points:
            parts.append(np.asarray(tractogram.points, dtype=np.float64))
    parts = [p for p in parts if len(p)]
    if not parts:
        return np.zeros((0, 3))
    points = np.concatenate(parts)
    if len(points) > SILHOUETTE_POINTS:
        points = points[np.random.default_rng(0).choice(len(points), SILHOUETTE_POINTS, replace=False)]
    return points
