"""The GL view of ``touchframe.camera.Projection``: 4x4 matrices and a viewport.

Why derive, not re-invent: the gestures, picking and the boxes all use ``Projection``; if the
image were drawn with another camera model, a finger would not stay on the point it touched.
So the matrices below are ``Projection``'s formulas written as matrices, in float64 (a test
checks them against ``Projection.world_to_view`` to 1e-9 view units), and handed to GL as
float32 only at the end.

    view  = T(pan_x, pan_y, -D) . R(q) . T(-c)                  world mm -> view (eye at 0)
    clip  = P . view,  P = perspective(f / aspect, f, near, far),  f = zoom / tan(fov/2)
    ndc.x = u / aspect,  ndc.y = v                              (view units u, v)

Near and far enclose the bounding sphere with margin (``DEPTH_MARGIN`` radii), which stays in
front of the eye since D = R / sin(fov/2) > 3.8 R at fov 30 deg.

Stereo (``eye_offset_mm`` = e, anaglyph): the eye moves e mm along the view's x axis and the
frustum shifts the other way (off-axis, asymmetric frustum, no toe-in), so the plane at the
eye distance D through the scene centre has zero parallax and vertical parallax is zero:

    view_e = T(-e, 0, 0) . view,   P_e = P with P[0][2] = -(f / aspect) e / D
    ndc.x(eye) - ndc.x(mono) = (f / aspect) e (1 / D - 1 / depth)

so a point behind the centre (depth > D) lies further right for the right eye (e > 0): it is
seen behind the screen; one in front, in front of it (``stereo_parallax_px``).

The cyclopean view (``cyclopean``): an eye view carries the mono view of the same image (the
camera between the eyes, ``center``), and every decision a renderer takes from the camera —
which octant the cut removes, how deep the stipple walk goes and which dots it keeps, the
hatching planes' spacing — reads that one, never the eye's own matrices, which only draw. Why:
the brain fuses two images only if they show one object; a choice made per eye (the cut's
octant flips where an eye crosses a plane, which the default view's centred planes do) shows
each eye another object. The eye views then differ by the horizontal disparity of the same
geometry alone; what is per eye by nature (silhouettes, the screen-space AO) stays per eye.
For a mono view (no ``center``) the cyclopean view is the view itself, so mono frames are
unchanged.

Tiles (``crop``): a pixel rectangle of the image gets its own projection C . P, where C maps
that rectangle's NDC to [-1, 1]^2; rasterising each tile and pasting gives the whole image.
float32 rounding moves a vertex by ~1e-4 px between the tiled and the untiled frame, which
flips the coverage of the odd edge pixel (measured: 0.1 % of the pixels of the 1755x1068 sample
at 2x with 1024-px tiles). A whole-image viewport placed at minus the tile origin was tried
and is no better: the viewport transform's float32 sum rounds differently at other offsets.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from renderers.base import FrameState
from touchframe import quaternion as qt
from touchframe.camera import Projection

DEPTH_MARGIN = 2.0
"""Near/far planes at D -/+ this many bounding radii: room for fibers just outside the bounds."""


def rotation_matrix(q: qt.Quat) -> np.ndarray:
    """3x3 matrix of the unit quaternion ``q`` (the same rotation as ``quaternion.rotate``)."""
    w, x, y, z = qt.normalize(q)
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
        [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
        [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
    ], dtype=np.float64)


def perspective(fx: float, fy: float, near: float, far: float) -> np.ndarray:
    return np.array([
        [fx, 0.0, 0.0, 0.0],
        [0.0, fy, 0.0, 0.0],
        [0.0, 0.0, (far + near) / (near - far), 2.0 * far * near / (near - far)],
        [0.0, 0.0, -1.0, 0.0],
    ], dtype=np.float64)


def _gl(matrix: np.ndarray) -> bytes:
    """float32 column-major bytes, what ``uniform.write`` expects for a ``mat4``."""
    return np.ascontiguousarray(matrix.T, dtype=np.float32).tobytes()


@dataclass(frozen=True, eq=False)
class View:
    """Matrices (float64, row-major maths convention) and the pixel size they render at."""

    projection: Projection
    width: int
    height: int
    view_matrix: np.ndarray
    proj_matrix: np.ndarray
    near: float
    far: float
    pixel_scale: float = 1.0
    """Render pixels per image pixel (the supersampling factor): a 1-px line is this wide."""
    state: FrameState = field(default_factory=FrameState)
    """Planes, boxes, selection and overlay of this frame (``renderers.base.FrameState``)."""
    eye_offset_mm: float = 0.0
    """Stereo: the eye sits this far right (+) or left (-) of the mono eye (anaglyph); the
    matrices already include it (``from_projection``)."""
    origin_px: tuple[int, int] = (0, 0)
    """Where this view's pixel (0, 0) lies in the whole image (``crop``; overlays drawn in
    whole-image pixels are shifted by it)."""
    image_px: tuple[int, int] | None = None
    """Size of the whole image this view is a crop of; None: this view is the whole image."""
    center: View | None = None
    """Stereo: the mono (centre-eye) view of the same image, or of the same crop
    (``from_projection``, ``crop``); None: this view is mono, its own cyclopean view."""

    @classmethod
    def from_projection(cls, projection: Projection, width: int, height: int,
                        pixel_scale: float = 1.0, state: FrameState | None = None,
                        eye_offset_mm: float = 0.0) -> View:
        if width < 1 or height < 1:
            raise ValueError(f"view size must be positive, got {width}x{height}")
        aspect = width / height
        if not math.isclose(projection.aspect, aspect, rel_tol=1e-9):
            raise ValueError(f"projection aspect {projection.aspect:.6f} does not match the "
                             f"{width}x{height} viewport ({aspect:.6f})")
        cam = projection.camera
        d = projection.distance
        translate_center = np.eye(4)
        translate_center[:3, 3] = -np.asarray(projection.center, dtype=np.float64)
        rotate = np.eye(4)
        rotate[:3, :3] = rotation_matrix(cam.rotation)
        eye = np.eye(4)
        eye[:3, 3] = (cam.pan[0], cam.pan[1], -d)
        eye[0, 3] -= eye_offset_mm
        view = eye @ rotate @ translate_center
        f = cam.zoom / projection.tan_half
        near = d - DEPTH_MARGIN * projection.radius
        far = d + DEPTH_MARGIN * projection.radius
        proj = perspective(f / aspect, f, near, far)
        proj[0, 2] = -(f / aspect) * eye_offset_mm / d  # off-axis: zero parallax at depth d
        state = state if state is not None else FrameState()
        center = cls.from_projection(projection, width, height, pixel_scale, state) if eye_offset_mm else None
        return cls(projection, width, height, view, proj, near, far,
                   pixel_scale, state, float(eye_offset_mm), center=center)

    # -- tiles --------------------------------------------------------------------------------

    def crop(self, x0: int, y0: int, width: int, height: int) -> View:
        """The view of pixels [x0, x0+width) x [y0, y0+height) (y down) of this view's image."""
        sx, sy = self.width / width, self.height / height
        crop = np.eye(4)
        crop[0, 0], crop[0, 3] = sx, (self.width - 2.0 * x0) / width - 1.0
        crop[1, 1], crop[1, 3] = sy, 1.0 - sy + 2.0 * y0 / height
        center = self.center.crop(x0, y0, width, height) if self.center is not None else None
        return View(self.projection, width, height, self.view_matrix, crop @ self.proj_matrix,
                    self.near, self.far, self.pixel_scale, self.state, self.eye_offset_mm,
                    (self.origin_px[0] + x0, self.origin_px[1] + y0), self.image_size, center)

    @property
    def cyclopean(self) -> View:
        """The view every camera-dependent decision is taken from (see the module docstring):
        the centre eye's of the same pixels for a stereo eye, else this view itself."""
        return self.center if self.center is not None else self

    @property
    def image_size(self) -> tuple[int, int]:
        """(W, H) of the whole image in this view's pixels (this view's size unless cropped)."""
        return self.image_px if self.image_px is not None else (self.width, self.height)

    def stereo_parallax_px(self, depth_mm: np.ndarray | float) -> np.ndarray:
        """Horizontal shift (px, + right) of a point at ``depth_mm`` in front of the eye, this
        eye's image minus the mono image: (f / aspect) e (1 / D - 1 / depth) W / 2."""
        f_over_aspect = self.proj_matrix[0, 0] * self.width / self.image_size[0]  # undo a crop's scale
        d = self.projection.distance
        return (f_over_aspect * self.eye_offset_mm * (1.0 / d - 1.0 / np.asarray(depth_mm, dtype=np.float64))
                * 0.5 * self.image_size[0])

    @property
    def gl_viewport(self) -> tuple[int, int, int, int]:
        """What ``framebuffer.viewport`` must be set to before drawing this view."""
        return (0, 0, self.width, self.height)

    # -- to GL and back -----------------------------------------------------------------------

    @property
    def mvp(self) -> np.ndarray:
        return self.proj_matrix @ self.view_matrix

    def uniform_bytes(self) -> dict[str, bytes]:
        """The matrices every program reads (``u_view``, ``u_proj``, ``u_mvp``), float32."""
        return {"u_view": _gl(self.view_matrix), "u_proj": _gl(self.proj_matrix), "u_mvp": _gl(self.mvp)}

    def world_to_ndc(self, points: np.ndarray) -> np.ndarray:
        """(N, 3) world mm -> (N, 3) normalised device coordinates (float64)."""
        p = np.asarray(points, dtype=np.float64).reshape(-1, 3)
        clip = np.hstack([p, np.ones((len(p), 1))]) @ self.mvp.T
        return clip[:, :3] / clip[:, 3:4]

    def world_to_view_units(self, points: np.ndarray) -> np.ndarray:
        """(N, 2) view units (u, v) as ``Projection.world_to_view`` defines them (whole views)."""
        ndc = self.world_to_ndc(points)
        return np.stack([ndc[:, 0] * self.width / self.height, ndc[:, 1]], axis=1)

    def world_to_pixel(self, points: np.ndarray) -> np.ndarray:
        """(N, 2) continuous pixel coordinates, x right, y down; pixel (i, j) has centre i+.5, j+.5."""
        ndc = self.world_to_ndc(points)
        return np.stack([(ndc[:, 0] + 1.0) * 0.5 * self.width, (1.0 - ndc[:, 1]) * 0.5 * self.height], axis=1)
