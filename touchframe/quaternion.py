"""Unit quaternions (w, x, y, z) in plain float64 tuples.

Plain Python floats are IEEE float64 and, for 4-tuples, several times faster than numpy's
small-array overhead; the gesture machine applies one of these per touch event.  Every
producer of a rotation renormalizes, so |q| stays 1 to ~1e-15 over millions of updates.
"""

from __future__ import annotations

import math

Quat = tuple[float, float, float, float]
Vec3 = tuple[float, float, float]

IDENTITY: Quat = (1.0, 0.0, 0.0, 0.0)


def normalize(q: Quat) -> Quat:
    """Unit quaternion.  Scaled inputs (even 1e-200 or 1e200, whose squared norm under- or
    overflows) normalize like the unit one; a zero or non-finite input gives identity."""
    w, x, y, z = q
    n2 = w * w + x * x + y * y + z * z
    if 1e-150 < n2 < 1e150:
        n = math.sqrt(n2)
        return (w / n, x / n, y / n, z / n)
    m = max(abs(w), abs(x), abs(y), abs(z))
    if not (m > 0.0 and math.isfinite(m)):
        return IDENTITY
    w, x, y, z = w / m, x / m, y / m, z / m
    n = math.sqrt(w * w + x * x + y * y + z * z)
    return (w / n, x / n, y / n, z / n)


def multiply(a: Quat, b: Quat) -> Quat:
    """Hamilton product a*b: rotate by b, then by a."""
    aw, ax, ay, az = a
    bw, bx, by, bz = b
    return (
        aw * bw - ax * bx - ay * by - az * bz,
        aw * bx + ax * bw + ay * bz - az * by,
        aw * by - ax * bz + ay * bw + az * bx,
        aw * bz + ax * by - ay * bx + az * bw,
    )


def compose(a: Quat, b: Quat) -> Quat:
    """normalize(a*b): the only way rotations are accumulated."""
    return normalize(multiply(a, b))


def from_axis_angle(axis: Vec3, angle: float) -> Quat:
    ax, ay, az = axis
    n = math.sqrt(ax * ax + ay * ay + az * az)
    if not (n > 0.0 and math.isfinite(n) and math.isfinite(angle)):
        return IDENTITY
    s = math.sin(0.5 * angle) / n
    return normalize((math.cos(0.5 * angle), ax * s, ay * s, az * s))


def between(a: Vec3, b: Vec3) -> Quat:
    """Shortest rotation taking direction a to direction b.

    Uses the half-angle form (|a||b| + a.b, a x b), which needs no division by a possibly
    zero cross-product length; for (anti)parallel or zero vectors it returns identity.
    """
    ax, ay, az = a
    bx, by, bz = b
    cx = ay * bz - az * by
    cy = az * bx - ax * bz
    cz = ax * by - ay * bx
    w = math.sqrt((ax * ax + ay * ay + az * az) * (bx * bx + by * by + bz * bz))
    w += ax * bx + ay * by + az * bz
    if w <= 1e-300 * (1.0 + abs(cx) + abs(cy) + abs(cz)):
        return IDENTITY
    return normalize((w, cx, cy, cz))


def conjugate(q: Quat) -> Quat:
    w, x, y, z = q
    return (w, -x, -y, -z)


def rotate(q: Quat, v: Vec3) -> Vec3:
    """Rotate vector v by unit quaternion q (v' = q v q*)."""
    w, x, y, z = q
    vx, vy, vz = v
    # t = 2 * cross(q.xyz, v)
    tx = 2.0 * (y * vz - z * vy)
    ty = 2.0 * (z * vx - x * vz)
    tz = 2.0 * (x * vy - y * vx)
    return (
        vx + w * tx + (y * tz - z * ty),
        vy + w * ty + (z * tx - x * tz),
        vz + w * tz + (x * ty - y * tx),
    )


def norm(q: Quat) -> float:
    w, x, y, z = q
    return math.sqrt(w * w + x * x + y * y + z * z)
