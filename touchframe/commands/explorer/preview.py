"""The last finished frame, moved in 2-D to the newest camera: feedback before the real frame.

Why: on a software rasterizer a frame takes longer than a finger waits for, but a pan, a zoom
or a turn about the view axis changes the picture by a 2-D similarity (scale, rotation,
shift) that the window can apply to the frame it already has, in the tick the sample arrives.
The real frame replaces the preview when it is ready.

The similarity, from ``touchframe.camera``'s model (``view = R (p - c) + pan``,
``u = f view.xy / depth``, ``f = zoom / tan(fov/2)``): when the new rotation is the old one
turned by ``Rz`` about the view axis, a point's depth is unchanged and

    u1 = (f1 / f0) Rz u0 + f1 (pan1 - Rz pan0) / depth

The scale and the rotation are exact at every depth; the shift is exact in the plane through the
scene's centre (depth ``D``, where pans are measured and a finger stays on its point) and for
every point when ``pan1 = Rz pan0`` (a zoom, a turn of an unpanned scene). Off that plane a pan
is off by the parallax of perspective, ``f1 |dpan| (1/depth - 1/D)`` view units. A trackball
turn has no such similarity: it waits for the real frame (``similarity`` returns None), as does
any change of the planes, boxes or spheres.

The trackball's approximate map is ``trackball``'s; the window draws both as an ``Affine``.

Kivy-free: the window turns the similarity into its canvas matrix, the tests check it here.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from touchframe import quaternion as qt
from touchframe.camera import Projection
from touchframe.scene import Scene

AXIS_TOLERANCE = 1e-9
"""How far from a turn about the view axis a rotation change may be (quaternion x, y)."""


@dataclass(frozen=True)
class Similarity:
    """``u1 = scale * rot(angle) u0 + (tx, ty)``, in view units (v: -1 bottom .. 1 top)."""

    scale: float = 1.0
    angle: float = 0.0
    """Radians, counter-clockwise (u right, v up)."""
    tx: float = 0.0
    ty: float = 0.0

    @property
    def identity(self) -> bool:
        return self == Similarity()

    def apply(self, u: float, v: float) -> tuple[float, float]:
        c, s = math.cos(self.angle), math.sin(self.angle)
        return (self.scale * (c * u - s * v) + self.tx, self.scale * (s * u + c * v) + self.ty)

    def pixels(self, width: int, height: int) -> tuple[float, float, float, float]:
        """The same map in window pixels (origin bottom-left, y up: kivy's), about the window's
        centre: ``(scale, angle_deg, shift_x_px, shift_y_px)``; a view unit is ``height / 2`` px."""
        return self.scale, math.degrees(self.angle), self.tx * height / 2, self.ty * height / 2

    def affine(self) -> Affine:
        """The same map as an ``Affine`` (what the window's canvas matrix is made of)."""
        c, s = self.scale * math.cos(self.angle), self.scale * math.sin(self.angle)
        return Affine(((c, -s), (s, c)), (self.tx, self.ty))


@dataclass(frozen=True)
class Affine:
    """``u1 = m u0 + t`` in view units (u right, v up, a unit is half the image height)."""

    m: tuple[tuple[float, float], tuple[float, float]] = ((1.0, 0.0), (0.0, 1.0))
    t: tuple[float, float] = (0.0, 0.0)

    def pixels(self, width: int, height: int) -> np.ndarray:
        """(3, 3) the same map in window pixels (origin bottom-left, y up: kivy's): a pixel ``p``
        of the frame goes to ``M @ (p, 1)``; the view's origin is the window's centre."""
        c = np.array([width / 2.0, height / 2.0])
        m = np.array(self.m, dtype=np.float64)
        out = np.eye(3)
        out[:2, :2] = m
        out[:2, 2] = c - m @ c + np.array(self.t) * height / 2.0
        return out


def same_but_camera(a: Scene, b: Scene) -> bool:
    """The two scenes differ in their camera at most (planes, regions, mode are the same)."""
    return (a.planes, a.boxes, a.spheres, a.selection_mode, a.bounds, a.aspect) == \
        (b.planes, b.boxes, b.spheres, b.selection_mode, b.bounds, b.aspect)


def similarity(old: Projection, new: Projection) -> Similarity | None:
    """The 2-D map from a frame of ``old`` to one of ``new`` (module docstring), or None when
    the rotation changed other than about the view axis."""
    turn = qt.multiply(new.camera.rotation, qt.conjugate(old.camera.rotation))  # new = turn * old
    w, x, y, z = turn
    if abs(x) > AXIS_TOLERANCE or abs(y) > AXIS_TOLERANCE:
        return None
    angle = 2.0 * math.atan2(z, w)
    c, s = math.cos(angle), math.sin(angle)
    (p0x, p0y), (p1x, p1y) = old.camera.pan, new.camera.pan
    f1 = new.camera.zoom / new.tan_half
    tx = f1 * (p1x - (c * p0x - s * p0y)) / new.distance
    ty = f1 * (p1y - (s * p0x + c * p0y)) / new.distance
    angle = math.remainder(angle, 2.0 * math.pi)
    return Similarity(new.camera.zoom / old.camera.zoom, angle, tx, ty)


def scene_similarity(shown: Scene, target: Scene, fov_deg: float) -> Similarity | None:
    """The map from a frame of ``shown`` to ``target``'s picture, or None when no 2-D map makes
    it (not only the camera changed, or the camera turned off the view axis)."""
    if not same_but_camera(shown, target):
        return None
    if shown.camera == target.camera:
        return Similarity()
    b = target.bounds
    return similarity(Projection(shown.camera, b.center, b.radius, shown.aspect, fov_deg),
                      Projection(target.camera, b.center, b.radius, target.aspect, fov_deg))
