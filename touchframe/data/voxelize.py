"""Closed surfaces as a voxel mask, for the slice faces of a scene that has surfaces and no volume.

Why: the cutting planes cut the context open and fill the cut with slice faces sampled from a
context volume (inside white, the outline inked). ``touchframe render lh.pial rh.pial
bundle.trk`` names no volume, and without slice faces a cut would show the inside of the
shells, so such a scene would not be cut and its fibers would stay hidden inside the cortex.
The surfaces' own inside, as a mask, is the volume they lack: its iso-line on a plane is the
surfaces' cross-section (within a voxel), so the faces close the cut where the meshes end.

How: points on every triangle (its corners, edge midpoints and centroid, and denser samples
for triangles larger than a voxel) mark the shell's voxels; the shell is closed by one
dilation, its holes filled (``scipy.ndimage.binary_fill_holes``: the inside is whatever the
outside cannot reach), and eroded back by one voxel. The shell's own voxels stay inside, so the
mask's outline lies up to a voxel outside the surface (a 30 mm sphere: +6 % volume at 1 mm);
sulci narrower than about two voxels are filled. The grid is ``VOXEL_MM`` fine, coarser for
surfaces larger than ``MAX_CELLS`` voxels (fsaverage5's pials: 1.13 mm, 0.4 s).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

VOXEL_MM = 1.0
MAX_CELLS = 160
"""At most this many voxels along the longest side of the surfaces' box."""
MARGIN = 3
"""Empty voxels around the surfaces (the fill needs an outside that surrounds them)."""


def _samples(vertices: np.ndarray, faces: np.ndarray, step: float) -> np.ndarray:
    """Points on every triangle, no two further apart than about ``step`` (triangles grouped
    by how finely they must be sampled, each group in one array operation)."""
    a, b, c = vertices[faces[:, 0]], vertices[faces[:, 1]], vertices[faces[:, 2]]
    parts = [vertices, (a + b + c) / 3]
    longest = np.max(np.stack([np.linalg.norm(b - a, axis=1), np.linalg.norm(c - b, axis=1),
                               np.linalg.norm(a - c, axis=1)]), axis=0)
    n = np.clip(np.ceil(longest / step).astype(np.int64), 1, 64)
    for level in np.unique(n):
        pick = n == level
        i, j = np.meshgrid(np.arange(level + 1), np.arange(level + 1), indexing="ij")
        keep = i + j <= level
        u, v = i[keep] / level, j[keep] / level  # barycentric grid of the triangle
        ab, ac = (b[pick] - a[pick])[:, None], (c[pick] - a[pick])[:, None]
        parts.append((a[pick][:, None] + u[None, :, None] * ab + v[None, :, None] * ac).reshape(-1, 3))
    return np.concatenate(parts)


def surfaces_mask(meshes: Sequence[tuple[np.ndarray, np.ndarray]],
                  voxel_mm: float = VOXEL_MM) -> tuple[np.ndarray, np.ndarray]:
    """(mask, affine): the voxels inside the closed ``meshes`` ((vertices, faces) in world mm),
    on an axis-aligned grid whose affine maps voxel indices to world mm."""
    from scipy import ndimage

    points = np.concatenate([np.asarray(v, np.float64) for v, _ in meshes])
    lo, hi = points.min(axis=0), points.max(axis=0)
    h = max(voxel_mm, float((hi - lo).max()) / (MAX_CELLS - 2 * MARGIN))
    origin = lo - MARGIN * h
    shape = tuple(int(n) for n in np.ceil((hi - origin) / h).astype(int) + MARGIN + 1)
    shell = np.zeros(shape, dtype=bool)
    for vertices, faces in meshes:
        samples = _samples(np.asarray(vertices, np.float64), np.asarray(faces, np.int64), h)
        ijk = np.clip(np.rint((samples - origin) / h).astype(np.int64), 0, np.array(shape) - 1)
        shell[ijk[:, 0], ijk[:, 1], ijk[:, 2]] = True
    closed = ndimage.binary_dilation(shell)
    inside = ndimage.binary_erosion(ndimage.binary_fill_holes(closed))
    affine = np.diag([h, h, h, 1.0])
    affine[:3, 3] = origin
    return inside, affine
