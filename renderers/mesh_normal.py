"""A mesh vertex's unit normal in one uint32: octahedral code, 2 x 16-bit snorm (Cigolle et al.
2014, "A Survey of Efficient Representations for Independent Unit Vectors").

Why: every triangle-mesh vertex the renderers draw (iso-surfaces from transform feedback,
uploaded ``TriangleMesh``es) needs a normal, and three float32 (12 B) carry far more precision
than anything reads (the G-buffer keeps 12 bits per octahedral coordinate); position float32 x 3
+ this code is 16 B a vertex, not 24. Why octahedral: a unit vector has two degrees of freedom,
and the octahedron spreads the codes almost evenly over the sphere (max error < 0.005 degrees at
16 bits, see the test), with a decode of a few ALU operations and no trigonometry. Why snorm
(-32767..32767) and not unorm: 0 is a code, so the axes and the octahedron's folds (x = 0, y = 0,
z = 0) are exact.

Layout of the code: bits 0..15 = round(e.x * 32767), bits 16..31 = round(e.y * 32767), each
two's complement, where ``e`` is the normal on the octahedron (the lower half folded out). A
zero vector (a degenerate triangle with no gradient) encodes as e = 0, which decodes to +z:
the decode always gives a unit vector.

The GLSL twin is ``renderers/glsl/mesh_normal.glsl`` (decode in every mesh vertex shader,
encode in the marching-cubes extraction): keep the two in step.
"""

from __future__ import annotations

import numpy as np

MESH_LAYOUT = "3f 1u"
"""moderngl buffer format of a mesh vertex: position float32 x 3, normal code uint32."""
POSITION_ONLY_LAYOUT = "3f 4x"
"""The same vertices, position only (a depth-only draw skips the normal)."""
VERTEX_BYTES = 16
LAYOUT_DESCRIPTION = "position float32 x3 + octahedral normal 2x16-bit"
"""What a mesh vertex holds, for memory reports."""
SCALE = 32767.0

VERTEX_DTYPE = np.dtype([("position", "<f4", (3,)), ("normal", "<u4")])
"""One vertex as a numpy record (16 B, no padding): what the vbo holds."""


def _octahedral(n: np.ndarray) -> np.ndarray:
    """(N, 3) vectors -> (N, 2) points on the unfolded octahedron, in [-1, 1]^2."""
    l1 = np.abs(n).sum(axis=1, keepdims=True)
    p = np.divide(n, l1, out=np.zeros_like(n), where=l1 > 0)
    e = p[:, :2].copy()
    lower = p[:, 2] < 0
    signs = np.where(e[lower] >= 0, 1.0, -1.0)
    e[lower] = (1.0 - np.abs(e[lower][:, ::-1])) * signs
    return e


def encode_normals(normals: np.ndarray) -> np.ndarray:
    """(N, 3) normals (any length; normalised here) -> (N,) uint32 codes."""
    n = np.asarray(normals, dtype=np.float64).reshape(-1, 3)
    q = np.rint(np.clip(_octahedral(n), -1.0, 1.0) * SCALE).astype(np.int64)
    return ((q[:, 0] & 0xFFFF) | ((q[:, 1] & 0xFFFF) << 16)).astype(np.uint32)


def decode_normals(codes: np.ndarray) -> np.ndarray:
    """(N,) uint32 codes -> (N, 3) unit normals, float64 (as the GLSL decode)."""
    c = np.asarray(codes, dtype=np.uint32).reshape(-1).astype(np.int64)
    lo, hi = c & 0xFFFF, c >> 16
    e = np.stack([lo - ((lo & 0x8000) << 1), hi - ((hi & 0x8000) << 1)], axis=1) / SCALE
    n = np.column_stack([e, 1.0 - np.abs(e).sum(axis=1)])
    fold = np.maximum(-n[:, 2], 0.0)
    n[:, :2] += np.where(n[:, :2] >= 0, -fold[:, None], fold[:, None])
    return n / np.linalg.norm(n, axis=1, keepdims=True)


def pack_vertices(vertices: np.ndarray, normals: np.ndarray) -> bytes:
    """(N, 3) positions and normals -> the vbo bytes in ``MESH_LAYOUT``."""
    v = np.asarray(vertices, dtype=np.float64).reshape(-1, 3)
    out = np.empty(len(v), VERTEX_DTYPE)
    out["position"] = v
    out["normal"] = encode_normals(normals)
    return out.tobytes()


def unpack_vertices(data: bytes) -> tuple[np.ndarray, np.ndarray]:
    """Vbo bytes in ``MESH_LAYOUT`` -> ``(positions, unit normals)``, each (N, 3) float64."""
    records = np.frombuffer(data, VERTEX_DTYPE)
    return records["position"].astype(np.float64), decode_normals(records["normal"])


def distinct_vertices(data: bytes) -> tuple[bytes, np.ndarray]:
    """Vbo bytes in ``MESH_LAYOUT``, three vertices a triangle (a marching-cubes mesh repeats each
    vertex for every triangle around it, ~6 times) -> (the distinct vertices in the order they
    first occur, the (N,) uint32 index of each original vertex among them). Drawn through the
    index, every triangle has the same three vertices in the same order: the same pixels."""
    rows = np.frombuffer(data, np.uint64).reshape(-1, VERTEX_BYTES // 8)  # a vertex: two 8-byte words
    if not len(rows):
        return b"", np.zeros(0, np.uint32)
    # a stable sort on the second word (z and the normal's code; not x, y: a marching-cubes grid
    # column shares them): equal vertices end up in one run, in their order; a vertex whose word
    # another one shares may be split into two runs, so a few vertices are kept twice (never two
    # different ones merged). ~2x faster than np.unique on the 16-byte records.
    order = np.argsort(rows[:, 1], kind="stable")
    ordered = rows[order]
    starts = np.ones(len(rows), bool)
    starts[1:] = (ordered[1:] != ordered[:-1]).any(axis=1)
    first = order[starts]  # each distinct vertex's first occurrence, in sorted order
    by_occurrence = np.argsort(first)  # first occurrence: the vertex order, so the cache locality, kept
    rank = np.empty(len(first), np.int64)
    rank[by_occurrence] = np.arange(len(first))
    index = np.empty(len(rows), np.uint32)
    index[order] = rank[np.cumsum(starts) - 1]
    return rows[first[by_occurrence]].tobytes(), index
