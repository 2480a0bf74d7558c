"""A region query over the grid's runs as one compiled loop (numba): candidates never materialize.

Why: a numpy query would expand the covered cells' runs into arrays of candidate segments and
gather their points as float64; a 20 mm box at 10^7 streamlines meets ~10^7 candidate segments,
temporaries too big for a drag step. Here each run is walked in place: a streamline already
found (or outside ``restrict``) is skipped before any point is read, and its remaining segments
are skipped after its first hit.

The segment tests are ``boxes.segments_hit`` and ``spheres.segments_hit_sphere`` written per
segment, with the same float64 operations in the same order (exact comparisons; the slab test
with ``(lo - a) / d`` per non-flat axis and ``max(near, 0) <= min(far, 1)``; the nearest point
``a + clip(w·d / d·d, 0, 1) d``, sums left to right, no fused multiply-add since ``fastmath``
is off), so the answers are the reference's bit for bit; the brute-force tests check that.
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
    near, far = slab(a0, a1, a2, b0, b1, b2, lo, hi)
    return max(near, 0.0) <= min(far, 1.0)


@njit(cache=True, nogil=True, inline="always")
def slab(a0, a1, a2, b0, b1, b2, lo, hi):
    """(near, far): the slab test's parameters of the line a + t (b − a) and the box [lo, hi],
    with ``(lo - a) / d`` per non-flat axis (``boxes.segments_hit``'s operations)."""
    near, far = -np.inf, np.inf
    for axis, (a, b) in enumerate(((a0, b0), (a1, b1), (a2, b2))):
        d = b - a
        if d != 0.0:
            t1 = (lo[axis] - a) / d
            t2 = (hi[axis] - a) / d
            near = max(near, min(t1, t2))
            far = min(far, max(t1, t2))
    return near, far


@njit(cache=True, nogil=True, inline="always")
def _in_ball(x0, x1, x2, c, r):
    """``spheres.points_in_sphere`` for one point: its box test, then |p - c|² <= r²."""
    if not ((c[0] - r <= x0 <= c[0] + r) and (c[1] - r <= x1 <= c[1] + r)
            and (c[2] - r <= x2 <= c[2] + r)):
        return False
    w0, w1, w2 = x0 - c[0], x1 - c[1], x2 - c[2]
    return w0 * w0 + w1 * w1 + w2 * w2 <= r * r


@njit(cache=True, nogil=True)
def _segment_hits_sphere(pts, p, q, c, r, vertex_only):
    """``spheres.segments_hit_sphere`` (or, ``vertex_only``, a vertex in the ball) for one
    segment pts[p]→pts[q]."""
    a0, a1, a2 = np.float64(pts[p, 0]), np.float64(pts[p, 1]), np.float64(pts[p, 2])
    b0, b1, b2 = np.float64(pts[q, 0]), np.float64(pts[q, 1]), np.float64(pts[q, 2])
    if vertex_only:
        return _in_ball(a0, a1, a2, c, r) or _in_ball(b0, b1, b2, c, r)
    if (max(a0, b0) < c[0] - r or min(a0, b0) > c[0] + r or max(a1, b1) < c[1] - r
            or min(a1, b1) > c[1] + r or max(a2, b2) < c[2] - r or min(a2, b2) > c[2] + r):
        return False
    if _in_ball(a0, a1, a2, c, r) or _in_ball(b0, b1, b2, c, r):
        return True
    d0, d1, d2 = b0 - a0, b1 - a1, b2 - a2
    w0, w1, w2 = c[0] - a0, c[1] - a1, c[2] - a2
    dd = d0 * d0 + d1 * d1 + d2 * d2
    if dd == 0.0:  # a zero-length segment is its vertex, already outside
        return False
    t = min(max((w0 * d0 + w1 * d1 + w2 * d2) / dd, 0.0), 1.0)
    n0, n1, n2 = a0 + t * d0 - c[0], a1 + t * d1 - c[1], a2 + t * d2 - c[2]
    return n0 * n0 + n1 * n1 + n2 * n2 <= r * r


@njit(cache=True, nogil=True)
def region_hits(starts: np.ndarray, stops: np.ndarray, point: np.ndarray, count: np.ndarray,
                streamline: np.ndarray, pts: np.ndarray, offsets: np.ndarray, sphere: bool,
                lo: np.ndarray, hi: np.ndarray, center: np.ndarray, radius: float,
                vertex_only: bool, restrict: np.ndarray, out: np.ndarray) -> None:
    """``out[s] = True`` for every streamline s with a segment in the runs of entry ranges
    [starts[i], stops[i]) that meets the box [lo, hi] or, ``sphere``, the ball (center,
    radius) (float64); with a non-empty ``restrict`` (S,) bool, only streamlines True there.
    A segment is named by its first point; its end is the next point, or the point itself at
    a streamline's last point."""
    restricted = restrict.shape[0] > 0
    for r in range(starts.shape[0]):
        for e in range(starts[r], stops[r]):
            sid = streamline[e]
            if out[sid] or (restricted and not restrict[sid]):
                continue
            last = offsets[sid + 1] - 1
            p = np.int64(point[e])
            for _ in range(count[e]):
                q = min(p + 1, last)
                if sphere:
                    hit = _segment_hits_sphere(pts, p, q, center, radius, vertex_only)
                else:
                    hit = _segment_hits(pts, p, q, lo, hi, vertex_only)
                if hit:
                    out[sid] = True
                    break
                p += 1
