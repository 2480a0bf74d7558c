"""Label masks to smooth iso-surfaces: a small Gaussian before marching cubes.

Why: marching cubes on a 0/1 voxel mask at iso 0.5 puts every vertex half way between two
voxel centres, so the surface is a staircase of 1 mm terraces; screen-space hatching follows
the positions, and on terraces its strokes turn into contour lines of the voxel grid (seen on
the sample's brain mask). A Gaussian of sigma = 1 voxel before extraction removes the
terraces and moves the 0.5 level by well under a voxel on surfaces curved more gently than
the kernel (test: a voxelised sphere's surface lands closer to the true sphere). The result is
quantised to 0..255 (iso 127.5) so the volume still goes to the GPU as one byte per voxel.
"""

from __future__ import annotations

import numpy as np

LEVELS = 255.0
ISO = 127.5
"""The 0.5 level of a smoothed mask, in its 0..255 quantised values."""


def gaussian_kernel(sigma: float) -> np.ndarray:
    """Normalised 1-D Gaussian taps out to 2 sigma (float64)."""
    radius = max(1, round(2.0 * sigma))
    x = np.arange(-radius, radius + 1, dtype=np.float64)
    k = np.exp(-0.5 * (x / sigma) ** 2)
    return k / k.sum()


def smooth_mask(mask: np.ndarray, sigma: float = 1.0) -> np.ndarray:
    """``mask`` (bool or 0/1, 3-D) blurred by a separable Gaussian of ``sigma`` voxels,
    as float32 values 0..255 (iso ``ISO``); sigma <= 0 returns the mask times 255.

    Edges are padded with the nearest value, so a mask touching the grid's border stays closed
    the way it was.
    """
    out = np.asarray(mask, dtype=np.float64)
    if out.ndim != 3:
        raise ValueError(f"smooth_mask needs a 3-D mask, got shape {out.shape}")
    if sigma > 0:
        k = gaussian_kernel(sigma)
        r = len(k) // 2
        for axis in range(3):
            pad = [(r, r) if a == axis else (0, 0) for a in range(3)]
            padded = np.pad(out, pad, mode="edge")
            acc = np.zeros_like(out)
            n = out.shape[axis]
            for i, w in enumerate(k):
                window = [slice(None)] * 3
                window[axis] = slice(i, i + n)
                acc += w * padded[tuple(window)]
            out = acc
    return np.round(np.clip(out, 0.0, 1.0) * LEVELS).astype(np.float32)
