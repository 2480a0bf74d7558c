"""Ray casting against the scene: which box face or sphere a touch hits, where it meets a
cutting plane, where it meets the plane parallel to the view through a point (sphere drags).

Pure geometry on world-space rays from ``Projection.ray``.  Parallel rays are detected by a
tolerance on the direction component, never by dividing by it first.
"""

from __future__ import annotations

import math
from typing import NamedTuple

from touchframe.quaternion import Vec3
from touchframe.scene import Bounds, Box, Sphere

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


def ray_sphere(origin: Vec3, direction: Vec3, sphere: Sphere) -> float | None:
    """Distance along the (unit) ray to where it enters the sphere; None if it misses, if the
    sphere is behind the eye, or if the eye is inside it (as for boxes: nothing to grab)."""
    ox, oy, oz = origin
    cx, cy, cz = sphere.center
    wx, wy, wz = cx - ox, cy - oy, cz - oz
    dx, dy, dz = direction
    b = wx * dx + wy * dy + wz * dz  # distance to the point of the ray nearest the centre
    c = wx * wx + wy * wy + wz * wz - sphere.radius * sphere.radius
    disc = b * b - c
    if disc < 0.0:
        return None
    t = b - math.sqrt(disc)
    return t if t >= 0.0 else None


class SphereHit(NamedTuple):
    sphere: int
    distance: float


def pick_sphere(origin: Vec3, direction: Vec3, spheres: tuple[Sphere, ...]) -> SphereHit | None:
    """The nearest sphere the ray enters, or None."""
    best: SphereHit | None = None
    for index, sphere in enumerate(spheres):
        t = ray_sphere(origin, direction, sphere)
        if t is not None and (best is None or t < best.distance):
            best = SphereHit(index, t)
    return best


def ray_view_plane(origin: Vec3, direction: Vec3, normal: Vec3, point: Vec3) -> Vec3 | None:
    """Where the ray meets the plane through ``point`` with unit ``normal`` (the view axis:
    the plane parallel to the view at the point's depth); None if the ray runs along it."""
    denom = direction[0] * normal[0] + direction[1] * normal[1] + direction[2] * normal[2]
    if abs(denom) < _PARALLEL:
        return None
    t = ((point[0] - origin[0]) * normal[0] + (point[1] - origin[1]) * normal[1]
         + (point[2] - origin[2]) * normal[2]) / denom
    return (origin[0] + t * direction[0], origin[1] + t * direction[1], origin[2] + t * direction[2])
