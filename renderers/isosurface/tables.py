"""The marching-cubes case table, generated here rather than copied (no GL needed).

Why generated: the classic Lorensen–Cline table resolves an ambiguous face (two diagonal
corners above the iso-value, two below) differently in a case and in its complement, so
neighbouring cells can disagree and leave cracks. Here every face is cut by one fixed rule
that looks at that face only — *the corners above the iso-value are kept apart* (each above
arc of the face boundary is cut off by its own segment) — so two cells sharing a face always
cut it the same way and the surface is watertight by construction (tests weld the soup and
check every edge has two triangles). The result differs from the classic table only in
ambiguous cases, which is why triangle counts match scikit-image's to within a few per cent,
not exactly.

Layout, chosen for the geometry shader: one row per case (256 rows, case bit ``c`` set when
corner ``c`` is above the iso-value); column 0 is the number of triangles, then three entries
per triangle, each naming the cube edge that carries the vertex by its two corners
``a + 8 * b``. The shader needs no edge table: corner ``c`` sits at offset
``(c & 1, c >> 1 & 1, c >> 2 & 1)`` (x fastest), which is all the geometry it needs.

Winding: triangles are counter-clockwise seen from *below* the iso-value side (the outside of
an object whose voxels are above it), i.e. the right-hand normal points down the gradient,
the same way as the gradient normals the shader writes.
"""

from __future__ import annotations

from functools import cache

import numpy as np

CORNER_OFFSETS: np.ndarray = np.array([[c & 1, (c >> 1) & 1, (c >> 2) & 1] for c in range(8)], dtype=np.int64)
"""Corner ``c`` of a cell at offset (x, y, z) = bits 0, 1, 2 of ``c``."""


def edge_code(a: int, b: int) -> int:
    """The table entry for the cube edge between corners ``a`` and ``b`` (order-free)."""
    lo, hi = min(a, b), max(a, b)
    return lo + 8 * hi


def edge_corners(code: int) -> tuple[int, int]:
    """Inverse of ``edge_code``: the two corners, lower first."""
    return code & 7, code >> 3


def _faces() -> list[list[int]]:
    """The 6 cube faces, each as its 4 corners counter-clockwise seen from outside the cube."""
    faces = []
    for axis in range(3):
        u, w = (axis + 1) % 3, (axis + 2) % 3  # e_u x e_w = e_axis
        for side in (0, 1):
            ring = []
            for du, dw in ((0, 0), (1, 0), (1, 1), (0, 1)):  # ccw around +e_axis
                ring.append((side << axis) | (du << u) | (dw << w))
            faces.append(ring if side == 1 else ring[::-1])
    return faces


FACES: list[list[int]] = _faces()


def _case_loops(case: int) -> list[list[int]]:
    """Closed, consistently oriented loops of edge codes for one case.

    On each face, walking its corners counter-clockwise seen from outside, every run of
    corners above the iso-value starts at an *entry* edge and ends at an *exit* edge; the
    segment entry → exit cuts that run off (above corners kept apart). A cube edge is the exit
    of one face's segment and the entry of the other face's, so the segments chain into loops.
    """
    above = [(case >> c) & 1 for c in range(8)]
    successor: dict[int, int] = {}
    for ring in FACES:
        crossings = []  # (position along the ring, edge code, entering the above run?)
        for k in range(4):
            p, q = ring[k], ring[(k + 1) % 4]
            if above[p] != above[q]:
                crossings.append((k, edge_code(p, q), bool(above[q])))
        if not crossings:
            continue
        # pair each entry with the next exit going ccw: that run of above corners is cut off
        for n, (_, code, entering) in enumerate(crossings):
            if entering:
                exit_code = crossings[(n + 1) % len(crossings)][1]
                successor[code] = exit_code
    loops = []
    seen: set[int] = set()
    for start in sorted(successor):
        if start in seen:
            continue
        loop = [start]
        seen.add(start)
        nxt = successor[start]
        while nxt != start:
            loop.append(nxt)
            seen.add(nxt)
            nxt = successor[nxt]
        loops.append(loop)
    return loops


def _edge_point(code: int) -> np.ndarray:
    a, b = edge_corners(code)
    return (CORNER_OFFSETS[a] + CORNER_OFFSETS[b]) / 2.0


@cache
def triangle_table() -> np.ndarray:
    """The case table: ``uint8`` array (256, 1 + 3 * max_triangles); see the module docstring."""
    rows: list[list[int]] = []
    for case in range(256):
        triangles: list[tuple[int, int, int]] = []
        for loop in _case_loops(case):
            # a fan from the first vertex (loops have 3..7 vertices; at most 5 triangles a case)
            triangles.extend((loop[0], loop[i], loop[i + 1]) for i in range(1, len(loop) - 1))
        rows.append([len(triangles)] + [code for tri in triangles for code in tri])
    width = max(len(row) for row in rows)
    table = np.zeros((256, width), dtype=np.uint8)
    for case, row in enumerate(rows):
        table[case, : len(row)] = row
    # orientation: the loop walk gives one winding for every loop; make it the documented one
    # (right-hand normal pointing away from the above corner of the one-corner case)
    tri = table[1, 1:4]
    p0, p1, p2 = (_edge_point(int(code)) for code in tri)
    normal = np.cross(p1 - p0, p2 - p0)
    if np.dot(normal, np.ones(3)) < 0:  # corner 0 above: the outside lies toward +x+y+z
        for case in range(256):
            count = int(table[case, 0])
            for t in range(count):
                j = 1 + 3 * t
                table[case, j + 1], table[case, j + 2] = table[case, j + 2], table[case, j + 1]
    table.setflags(write=False)
    return table


def max_triangles() -> int:
    """Most triangles any case emits (sizes the geometry shader's ``max_vertices``)."""
    return int(triangle_table()[:, 0].max())
