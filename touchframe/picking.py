"""Ray casting against the scene: which box face a touch hits, where it meets a cutting plane.

Pure geometry on world-space rays from ``Projection.ray``.  Parallel rays are detected by a
tolerance on the direction component, never by dividing by it first.
"""

from __future__ import annotations

from typing import NamedTuple

from touchframe.quaternion import Vec3
from touchframe.scene import Bounds, Box

_PARALLEL = 1e-12


class FaceHit(NamedTuple):
    box: int
    axis: int
    """0, 1, 2 for the x, y, z faces."""
    sign: int
    """+1 for the face on the box's max side, -1 for the min side."""
    distance: float


def ray_box(origin: Vec3, direction: Vec3, box: Box) -> tuple[float, int, int] | None:
    """Slab test: (distance, axis, sign) of the face where the ray enters the box."""
    t_near, t_far = -float("inf"), float("inf")
    axis, sign = -1, 0
    half = box.half()
    for i in range(3):
        o, d, c, h = origin[i], direction[i], box.center[i], half[i]
        lo, hi = c - h, c + h
        if abs(d) < _PARALLEL:
            if o < lo or o > hi:
                return None
            continue
        t0, t1 = (lo - o) / d, (hi - o) / d
        face = -1
        if t0 > t1:
            t0, t1 = t1, t0
            face = 1
        if t0 > t_near:
            t_near, axis, sign = t0, i, face
        t_far = min(t_far, t1)
        if t_near > t_far:
            return None
    if t_far < 0 or axis < 0:
        return None  # behind the eye, or the eye is inside the box (no face to grab)
    if t_near < 0:
        return None
    return t_near, axis, sign


def pick_box(origin: Vec3, direction: Vec3, boxes: tuple[Box, ...]) -> FaceHit | None:
    best: FaceHit | None = None
    for index, box in enumerate(boxes):
        hit = ray_box(origin, direction, box)
        if hit is not None and (best is None or hit[0] < best.distance):
            best = FaceHit(index, hit[1], hit[2], hit[0])
    return best


def ray_planes(origin: Vec3, direction: Vec3, planes: Vec3, bounds: Bounds) -> Vec3 | None:
    """Nearest point in front of the eye where the ray meets a cutting plane inside the
    bounds (each plane is a rectangle spanning the bounds), or None."""
    best_t, best_p = float("inf"), None
    for i in range(3):
        d = direction[i]
        if abs(d) < _PARALLEL:
            continue
        t = (planes[i] - origin[i]) / d
        if not 0.0 < t < best_t:
            continue
        p = (origin[0] + t * direction[0], origin[1] + t * direction[1],
             origin[2] + t * direction[2])
        p = tuple(planes[i] if k == i else p[k] for k in range(3))  # exact on the plane
        if bounds.contains(p, tol=1e-6):  # type: ignore[arg-type]
            best_t, best_p = t, p
    return best_p  # type: ignore[return-value]
