"""The view-plane geometry the gestures share: the virtual trackball, turn angles, finger spread."""

from __future__ import annotations

import math

from touchframe.gestures.classify import Touch
from touchframe.quaternion import Vec3

_TINY = 1e-12


def trackball_point(u: float, v: float, r: float) -> Vec3:
    """Bell's virtual trackball: a sphere of radius r in the middle, joined smoothly to a
    hyperbolic sheet z = r^2 / (2 d) outside, so a touch anywhere (even far outside the
    sphere, in a corner of a wide wall) gives a finite point and rotations stay smooth.
    The sheet branch only runs for d >= r / sqrt(2) > 0, so it never divides by zero."""
    d2 = u * u + v * v
    r2 = r * r
    if d2 <= 0.5 * r2:
        return u, v, math.sqrt(r2 - d2)
    return u, v, r2 / (2.0 * math.sqrt(d2))


def angle_between(a: tuple[float, float], b: tuple[float, float]) -> float:
    """Signed angle (counter-clockwise, view units y up) from vector a to vector b; 0 if
    either is (nearly) zero — e.g. a touch exactly at the centre of the screen."""
    cross = a[0] * b[1] - a[1] * b[0]
    dot = a[0] * b[0] + a[1] * b[1]
    if abs(cross) < _TINY and abs(dot) < _TINY:
        return 0.0
    return math.atan2(cross, dot)


def spread(a: Touch, b: Touch) -> float:
    """How far apart two fingers are, in view units."""
    return math.hypot(b.u - a.u, b.v - a.v)
