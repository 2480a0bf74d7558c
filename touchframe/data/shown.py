"""What a scene shows, as voxel masks and points, without a renderer: for framing the camera.

``label_mask`` is the one rule for "voxels with these labels" (``touchframe.commands.scene_inputs``
smooths it into the surface it extracts); ``shown_points`` gives points on or inside every
shown thing (surface-file vertices, the voxels at or above a context's iso-value or inside
its labels, on a grid of every other voxel, and fiber points), so ``touchframe.view_framing``
frames what will be drawn, the same for ``render`` and ``explore``; ``shown_box`` bounds a
framed scene (``SceneSpec.bounds``). The unsmoothed masks differ from the drawn, smoothed
surfaces by under a voxel.

The anatomy's points are kept on disk too, under the meshes' cache folder
(``touchframe.cache_dir``), keyed by the shown entries and their files' size and mtime: a
framed scene's bounds and start view need them before the first frame, and a second launch
should not rebuild label masks that its meshes, read from the same cache, no longer need.
The stored points are the computed ones, bit for bit, so a cached start frames exactly as a
cold one.
"""

from __future__ import annotations

import hashlib
import io
import os
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from touchframe.atomic import atomic_write
from touchframe.cache_dir import cache_dir

if TYPE_CHECKING:  # spec.py imports this module (SceneSpec.bounds of a framed scene)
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


def volume_mask(spec: SceneSpec, path, labels: tuple[int, ...]) -> np.ndarray:
    """``label_mask`` of one of the scene's volumes, computed once per (file, labels): the
    framing, the bounds and the renderer's inputs all ask for the same masks."""
    def make() -> np.ndarray:
        mask = label_mask(spec.volume(path).data, labels)
        mask.setflags(write=False)
        return mask

    return spec.caches.label_masks.get((path, labels), make)


def _voxel_points(mask: np.ndarray, affine: np.ndarray) -> np.ndarray:
    ijk = np.argwhere(mask[::2, ::2, ::2]) * 2.0
    a = np.asarray(affine, dtype=np.float64)
    return ijk @ a[:3, :3].T + a[:3, 3]


def shown_points(spec: SceneSpec, tractograms: bool = True) -> np.ndarray:
    """World points (N, 3) on or inside what ``spec`` draws (a random subset of at most
    ``SILHOUETTE_POINTS``); empty when it draws nothing."""
    points = _all_points(spec, tractograms)
    if len(points) > SILHOUETTE_POINTS:
        points = points[np.random.default_rng(0).choice(len(points), SILHOUETTE_POINTS, replace=False)]
    return points


def shown_box(spec: SceneSpec, tractograms: bool = True) -> np.ndarray | None:
    """(3, 2) world box around every point of what ``spec`` draws; None when it draws nothing."""
    points = _all_points(spec, tractograms)
    if not len(points):
        return None
    return np.stack([points.min(axis=0), points.max(axis=0)], axis=1)


def _all_points(spec: SceneSpec, tractograms: bool) -> np.ndarray:
    """Every shown point, the anatomy's computed once per spec (``SceneCaches.shown``)."""
    anatomy = spec.caches.shown.get("anatomy", lambda: _stored_anatomy(spec))
    fibers = [np.asarray(spec.tractogram_file(t.path).check_points(), dtype=np.float64)
              for t in spec.tractograms if t.show and tractograms]
    fibers = [f for f in fibers if len(f)]
    return np.concatenate([anatomy, *fibers]) if fibers else anatomy


SHOWN_VERSION = 1
"""Bumped when ``_anatomy`` changes what it returns: older stored points are then not read."""


def _anatomy_key(spec: SceneSpec) -> str:
    """What the anatomy's points depend on: each shown entry (its fields) and its file's
    identity (resolved path, size, mtime_ns)."""
    digest = hashlib.blake2b(digest_size=16)
    digest.update(f"shown-{SHOWN_VERSION}".encode())
    for entry in [*(c for c in spec.contexts if c.show), *(o for o in spec.objects if o.show)]:
        path = Path(entry.path).resolve()
        stat = path.stat()
        digest.update(repr((entry, str(path), stat.st_size, stat.st_mtime_ns)).encode())
    return digest.hexdigest()


def _stored_anatomy(spec: SceneSpec) -> np.ndarray:
    """``_anatomy``, from the disk cache when a launch before made it (written atomically;
    a cache that cannot be read or written is no error, only slower)."""
    try:
        path: Path | None = cache_dir("meshes") / f"{_anatomy_key(spec)}.shown.npy"
    except OSError:  # a file gone since the scene was read: its own read says so, in one line
        path = None
    if path is not None and path.is_file():
        try:
            points = np.load(path, allow_pickle=False)
            if points.ndim == 2 and points.shape[1] == 3 and points.dtype == np.float64:
                return points
        except (OSError, ValueError):
            pass  # a damaged entry: made again below, and replaced
    points = _anatomy(spec)
    if path is not None:
        try:
            os.makedirs(path.parent, exist_ok=True)
            buffer = io.BytesIO()
            np.save(buffer, points, allow_pickle=False)
            atomic_write(path, buffer.getvalue())
        except OSError:
            pass
    return points


def _anatomy(spec: SceneSpec) -> np.ndarray:
    parts: list[np.ndarray] = []
    for c in (c for c in spec.contexts if c.show):
        if c.surface:
            parts.append(spec.surface_file(c.path).vertices)
            continue
        volume = spec.volume(c.path)
        mask = volume.data >= spec.iso_of(c)[0] if c.label is None else volume_mask(spec, c.path, c.label)
        parts.append(_voxel_points(mask, volume.affine))
    for o in (o for o in spec.objects if o.show):
        if o.surface:
            parts.append(spec.surface_file(o.path).vertices)
        else:
            parts.append(_voxel_points(volume_mask(spec, o.path, o.labels), spec.volume(o.path).affine))
    parts = [p for p in parts if len(p)]
    return np.concatenate(parts) if parts else np.zeros((0, 3))
