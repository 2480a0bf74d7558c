"""Smoothed label masks: no terraces, the surface where the mask's boundary is."""

from __future__ import annotations

import numpy as np
import pytest

from touchframe.data.smooth import ISO, smooth_mask


def _sphere(n: int = 48, radius: float = 15.3) -> tuple[np.ndarray, np.ndarray]:
    g = np.indices((n, n, n), dtype=np.float64) - (n - 1) / 2.0
    d = np.sqrt((g ** 2).sum(axis=0))
    return d <= radius, d


def test_smoothing_brings_the_iso_surface_closer_to_the_true_sphere():
    skimage = pytest.importorskip("skimage.measure")
    mask, _ = _sphere()
    c = (mask.shape[0] - 1) / 2.0
    raw, _, _, _ = skimage.marching_cubes(mask.astype(np.float32), 0.5)
    smooth, _, _, _ = skimage.marching_cubes(smooth_mask(mask, 1.0), ISO)
    err_raw = np.abs(np.linalg.norm(raw - c, axis=1) - 15.3)
    err_smooth = np.abs(np.linalg.norm(smooth - c, axis=1) - 15.3)
    # terraces: the raw vertices sit up to ~0.5 voxel off; the smoothed ones follow the sphere
    assert err_smooth.mean() < 0.6 * err_raw.mean()
    assert err_smooth.max() < err_raw.max()


def test_values_are_bytes_and_flat_regions_are_kept():
    mask = np.zeros((12, 12, 12), bool)
    mask[:, :, 6:] = True  # a flat boundary: its 0.5 level must not move
    s = smooth_mask(mask, 1.0)
    assert s.dtype == np.float32 and s.min() == 0.0 and s.max() == 255.0
    assert np.array_equal(s, np.round(s))
    assert s[6, 6, 0] == 0.0 and s[6, 6, 11] == 255.0
    column = s[6, 6]
    crossing = np.flatnonzero(np.diff(column >= ISO))[0]
    assert crossing == 5  # between voxel 5 (outside) and 6 (inside), as the raw mask says
    assert np.array_equal(smooth_mask(mask, 0.0), mask * 255.0)


def test_a_mask_touching_the_border_stays_closed_and_bad_shapes_are_refused():
    mask = np.ones((5, 5, 5), bool)
    assert (smooth_mask(mask) == 255.0).all()
    with pytest.raises(ValueError, match="3-D"):
        smooth_mask(np.ones((4, 4)))
