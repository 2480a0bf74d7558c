"""Exact distances between points and triangles, float64, vectorised with numpy.

Why a module of its own: the iso-surface stride trade measures a coarse mesh against the
stride-1 one (``touchframe.commands.bench.isosurface_trade``) and the ray-traced AO reference finds which side
of the mesh a point lies on (``touchframe.commands.bench.ao_reference``); both need the same exact distance,
and neither is the other's bench.
"""

from __future__ import annotations

from typing import Any

import numpy as np


def point_triangle_distance(p: np.ndarray, a: np.ndarray, b: np.ndarray, c: np.ndarray) -> np.ndarray:
    """Exact distance from points to triangles (broadcast over leading axes): the plane when
    the projection falls inside, else the nearest edge."""
    n = np.cross(b - a, c - a)
    n_len = np.linalg.norm(n, axis=-1)
    safe = np.where(n_len > 0, n_len, 1.0)[..., None]
    unit = n / safe
    height = np.einsum("...i,...i->...", p - a, unit)
    q = p - height[..., None] * unit
    inside = n_len > 0
    for u, v in ((a, b), (b, c), (c, a)):
        inside &= np.einsum("...i,...i->...", np.cross(v - u, q - u), n) >= 0
    best = np.where(inside, np.abs(height), np.inf)
    for u, v in ((a, b), (b, c), (c, a)):
        e = v - u
        along = np.einsum("...i,...i->...", p - u, e)
        t = np.clip(along / np.maximum(np.einsum("...i,...i->...", e, e), 1e-30), 0.0, 1.0)
        best = np.minimum(best, np.linalg.norm(p - (u + t[..., None] * e), axis=-1))
    return best


def distance_to_soup(points: np.ndarray, soup: np.ndarray, tree: Any, k: int = 24) -> np.ndarray:
    """Distance of each point to a triangle soup (3T, 3): the nearest of the triangles that own
    the ``k`` soup vertices nearest to it (vertex ``i`` belongs to triangle ``i // 3``).
    ``tree``: a KD-tree of ``soup`` (``scipy.spatial.cKDTree``), built by the caller once."""
    out = np.empty(len(points))
    triangles = soup.reshape(-1, 3, 3)
    for start in range(0, len(points), 16384):  # chunks: (M, k, 3, 3) stays a few MB
        chunk = points[start:start + 16384]
        _, idx = tree.query(chunk, k=min(k, len(soup)))
        tri = triangles[np.asarray(idx).reshape(len(chunk), -1) // 3]
        p = np.broadcast_to(chunk[:, None, :], (*tri.shape[:2], 3))
        out[start:start + len(chunk)] = point_triangle_distance(
            p, tri[..., 0, :], tri[..., 1, :], tri[..., 2, :]).min(axis=1)
    return out
