"""Small analytic meshes (icosphere), no data files needed; the scenes built from them are in
``touchframe.commands.bench.phantoms``."""

from __future__ import annotations

import numpy as np

_T = (1.0 + 5.0 ** 0.5) / 2.0
_ICO_VERTICES = np.array([
    [-1, _T, 0], [1, _T, 0], [-1, -_T, 0], [1, -_T, 0], [0, -1, _T], [0, 1, _T],
    [0, -1, -_T], [0, 1, -_T], [_T, 0, -1], [_T, 0, 1], [-_T, 0, -1], [-_T, 0, 1]], dtype=np.float64)
_ICO_FACES = np.array([
    [0, 11, 5], [0, 5, 1], [0, 1, 7], [0, 7, 10], [0, 10, 11], [1, 5, 9], [5, 11, 4], [11, 10, 2],
    [10, 7, 6], [7, 1, 8], [3, 9, 4], [3, 4, 2], [3, 2, 6], [3, 6, 8], [3, 8, 9], [4, 9, 5],
    [2, 4, 11], [6, 2, 10], [8, 6, 7], [9, 8, 1]], dtype=np.int64)


def icosphere(radius: float = 1.0, center=(0.0, 0.0, 0.0), subdivisions: int = 3
              ) -> tuple[np.ndarray, np.ndarray]:
    """(vertices, normals), each (3 * 20 * 4**subdivisions, 3) float64, three per triangle,
    outward normals (exact sphere normals at the vertices: smooth shading)."""
    vertices = _ICO_VERTICES / np.linalg.norm(_ICO_VERTICES, axis=1, keepdims=True)
    triangles = vertices[_ICO_FACES]  # (F, 3, 3)
    for _ in range(subdivisions):
        a, b, c = triangles[:, 0], triangles[:, 1], triangles[:, 2]
        ab, bc, ca = ((a + b) / 2, (b + c) / 2, (c + a) / 2)
        ab, bc, ca = (v / np.linalg.norm(v, axis=1, keepdims=True) for v in (ab, bc, ca))
        triangles = np.concatenate([np.stack(t, axis=1) for t in
                                    ((a, ab, ca), (ab, b, bc), (ca, bc, c), (ab, bc, ca))])
    normals = triangles.reshape(-1, 3)
    return normals * radius + np.asarray(center, dtype=np.float64), normals.copy()
