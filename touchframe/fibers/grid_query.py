"""A box query over the grid's runs as one compiled loop (numba): candidates never materialize.

Why (issue 14, 10^7 streamlines): the numpy query expands the covered cells' runs into arrays
of candidate segments, gathers their points as float64 and runs ``boxes.segments_hit`` on
them; a 20 mm box at 10^7 streamlines meets ~10^7 candidate segments, and those temporaries
cost 176 ms a drag step. Here each run is walked in place: a streamline already found (or
outside ``restrict``) is skipped before any point is read, and its remaining segments are
skipped after its first hit.

The segment test is ``boxes.segments_hit`` written per segment, with the same float64
operations in the same order (exact comparisons, then the slab test with ``(lo - a) / d`` per
non-flat axis, ``max(near, 0) <= min(far, 1)``), so the answers are the reference's bit for bit;
the brute-force tests check that. Spheres keep the numpy path (``FiberIndex._box_mask``).
"""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True, nogil=True, inline="always")
def _inside(x0, x1, x2, lo, hi):
    return (lo[0] <= x0 <= hi[0]) and (lo[1] <= x1 <= hi[1]) and (lo[2] <= x2 <= hi[2])


@njit(cache=True, nogil=True)
def _segment_hits(pts, p, q, lo, hi, vertex_only):
    """``boxes.segments_hit`` (or, ``vertex_only``, a vertex inside) for segment pts[p]→pts[q]."""
    a0, a1, a2 = np.float64(pts[p, 0]), np.float64(pts[p, 1]), np.float64(pts[p, 2])
    b0, b1, b2 = np.float64(pts[q, 0]), np.float64(pts[q, 1]), np.float64(pts[q, 2])
    if vertex_only:
        return _inside(a0, a1, a2, lo, hi) or _inside(b0, b1, b2, lo, hi)
    if (max(a0, b0) < lo[0] or min(a0, b0) > hi[0] or max(a1, b1) < lo[1] or min(a1, b1) > hi[1]
            or max(a2, b2) < lo[2] or min(a2, b2) > hi[2]):
        return False
    if _inside(a0, a1, a2, lo, hi) or _inside(b0, b1, b2, lo, hi):
        return True
    near, far = -np.inf, np.inf
    for axis, (a, b) in enumerate(((a0, b0), (a1, b1), (a2, b2))):
        d = b - a
        if d != 0.0:
            t1 = (lo[axis] - a) / d
            t2 = (hi[axis] - a) / d
            near = max(near, min(t1, t2))
            far = min(far, max(t1, t2))
    return max(near, 0.0) <= min(far, 1.0)


@njit(cache=True, nogil=True)
def box_hits(starts: np.ndarray, stops: np.ndarray, point: np.ndarray, count: np.ndarray,
             streamline: np.ndarray, pts: np.ndarray, offsets: np.ndarray, lo: np.ndarray,
             hi: np.ndarray, vertex_only: bool, restrict: np.ndarray, out: np.ndarray) -> None:
    """``out[s] = True`` for every streamline s with a segment in the runs of entry ranges
    [starts[i], stops[i]) that meets the box [lo, hi] (float64 (3,)); with a non-empty
    ``restrict`` (S,) bool, only streamlines True there. A segment is named by its first point;
    its end is the next point, or the point itself at a streamline's last point."""
    restricted = restrict.shape[0] > 0
    for r in range(starts.shape[0]):
        for e in range(starts[r], stops[r]):
            sid = streamline[e]
            if out[sid] or (restricted and not restrict[sid]):
                continue
            last = offsets[sid + 1] - 1
            p = np.int64(point[e])
            for _ in range(count[e]):
                if _segment_hits(pts, p, min(p + 1, last), lo, hi, vertex_only):
                    out[sid] = True
                    break
                p += 1
