"""Named views and a camera that frames what is shown: ``--view left|right|front|back|top|bottom|oblique``.

Why a module of its own: ``touchframe.camera`` is the one projection every stage agrees on
(and is tuned for the gesture path); framing is a start-up question, answered once per
render with the camera's public API: a ``Camera`` (rotation, pan, zoom) that ``Projection``
maps the given points with, so what this module fits is exactly what the renderer draws.

The fit: the points (the convex hull of what is shown: surface vertices, iso-surface voxels,
fiber points; ``scipy.spatial.ConvexHull`` keeps every silhouette extreme) are projected with
the view's rotation; the pan centres their extent and the zoom (a magnification, see
``touchframe.camera``) scales it to ``FILL`` of the frame, limited by the shorter side in the
usual case, by the longer one for data wider than the frame. Perspective makes the pan's
effect depend on depth, so pan and zoom are refined a few times (``ROUNDS``); the extent
then matches ``FILL`` to well under 1 %.

Views (world RAS+: x right, y anterior, z superior; the camera looks at the scene's centre):
``top`` looks down (the start view of ``Camera()``: anterior up), ``bottom`` up from below,
``left``/``right`` at that hemisphere (superior up), ``front``/``back`` at the face/occiput,
``oblique`` from left-anterior-superior, so the cut's open octant (the one facing the eye)
shows the left hemisphere's fibers.
"""

from __future__ import annotations

import math

import numpy as np

from touchframe import quaternion as qt
from touchframe.camera import Camera, Projection
from touchframe.quaternion import Quat, Vec3
from touchframe.view_names import FILES_VIEW

FILL = 0.9
"""Share of the frame's shorter side the framed scene fills."""
ROUNDS = 4
HULL_MIN_POINTS = 16
"""Fewer points than this are used as they are (a hull needs four non-coplanar points)."""

_EYE_UP: dict[str, tuple[Vec3, Vec3]] = {
    "top": ((0.0, 0.0, 1.0), (0.0, 1.0, 0.0)),
    "bottom": ((0.0, 0.0, -1.0), (0.0, 1.0, 0.0)),
    "left": ((-1.0, 0.0, 0.0), (0.0, 0.0, 1.0)),
    "right": ((1.0, 0.0, 0.0), (0.0, 0.0, 1.0)),
    "front": ((0.0, 1.0, 0.0), (0.0, 0.0, 1.0)),
    "back": ((0.0, -1.0, 0.0), (0.0, 0.0, 1.0)),
    "oblique": ((-0.62, 0.5, 0.6), (0.0, 0.0, 1.0)),
}
"""Per view: the direction from the scene to the eye, and the world direction shown up."""
VIEWS = tuple(_EYE_UP)


def view_rotation(name: str) -> Quat:
    """The world-to-view rotation of a named view (``VIEWS``); ``top`` is the identity."""
    if name not in _EYE_UP:
        raise ValueError(f"unknown view {name!r} (known: {', '.join(VIEWS)})")
    eye, up = (np.asarray(v, dtype=np.float64) for v in _EYE_UP[name])
    back = eye / np.linalg.norm(eye)
    up = up - back * float(up @ back)
    up /= np.linalg.norm(up)
    right = np.cross(up, back)
    return _matrix_to_quat(np.array([right, up, back]))


def _matrix_to_quat(m: np.ndarray) -> Quat:
    """Unit quaternion (w, x, y, z) of a proper rotation matrix (Shepperd's method)."""
    trace = float(np.trace(m))
    if trace > 0:
        s = 2.0 * math.sqrt(trace + 1.0)
        q = (0.25 * s, (m[2, 1] - m[1, 2]) / s, (m[0, 2] - m[2, 0]) / s, (m[1, 0] - m[0, 1]) / s)
    else:
        i = int(np.argmax(np.diag(m)))
        j, k = (i + 1) % 3, (i + 2) % 3
        s = 2.0 * math.sqrt(1.0 + m[i, i] - m[j, j] - m[k, k])
        v = [0.0, 0.0, 0.0]
        v[i] = 0.25 * s
        v[j] = (m[j, i] + m[i, j]) / s
        v[k] = (m[k, i] + m[i, k]) / s
        q = ((m[k, j] - m[j, k]) / s, v[0], v[1], v[2])
    return qt.normalize(tuple(float(c) for c in q))  # type: ignore[arg-type]


def hull_points(points: np.ndarray) -> np.ndarray:
    """The points that can be on a silhouette: the convex hull's vertices (all, if few or flat)."""
    pts = np.asarray(points, dtype=np.float64).reshape(-1, 3)
    pts = pts[np.all(np.isfinite(pts), axis=1)]
    if len(pts) < HULL_MIN_POINTS:
        return pts
    from scipy.spatial import ConvexHull, QhullError

    try:
        return pts[ConvexHull(pts).vertices]
    except (QhullError, ValueError):  # flat or degenerate: every point may be on the outline
        return pts


def extent(projection: Projection, points: np.ndarray) -> tuple[float, float, float, float] | None:
    """(u_min, u_max, v_min, v_max) of the points in view units; None if none is in front."""
    uv = [projection.world_to_view((float(p[0]), float(p[1]), float(p[2])))[:2] for p in points]
    arr = np.asarray(uv, dtype=np.float64).reshape(-1, 2)
    arr = arr[np.all(np.isfinite(arr), axis=1)]
    if not len(arr):
        return None
    return float(arr[:, 0].min()), float(arr[:, 0].max()), float(arr[:, 1].min()), float(arr[:, 1].max())


def frame(points: np.ndarray, center: Vec3, radius: float, aspect: float, fov_deg: float,
          view: str = "oblique", fill: float = FILL,
          zoom_range: tuple[float, float] = (0.05, 50.0)) -> Camera:
    """The camera of ``view`` whose image of ``points`` fills ``fill`` of the frame (centred)."""
    rotation = view_rotation(view)
    pts = hull_points(points)
    camera = Camera(rotation)
    if not len(pts):
        return camera
    for _ in range(ROUNDS):
        projection = Projection(camera, center, radius, aspect, fov_deg)
        box = extent(projection, pts)
        if box is None:
            return Camera(rotation)
        u0, u1, v0, v1 = box
        mm = projection.mm_per_unit
        pan = (camera.pan[0] - 0.5 * (u0 + u1) * mm, camera.pan[1] - 0.5 * (v0 + v1) * mm)
        width, height = max(u1 - u0, 1e-9), max(v1 - v0, 1e-9)
        scale = fill * min(2.0 * aspect / width, 2.0 / height)
        zoom = min(max(camera.zoom * scale, zoom_range[0]), zoom_range[1])
        camera = Camera(rotation, pan, zoom)
    return camera


def start_camera(spec, bounds, aspect: float, settings, view: str | None = None, log=None) -> Camera:
    """The camera a session starts with. A replayed touch log (``log``, a
    ``touchframe.touchlog.TouchLog``) starts where it was recorded: the camera its header
    records, else ``Camera()``, so a log's gestures mean what they meant when it was made.
    Otherwise ``view`` (else ``spec.view``) framed to fit what ``spec`` shows; without either, a
    scene of data files is framed from ``oblique`` (with the default cut open, its fibers show)
    and a TOML scene without a ``view`` keeps ``Camera()``. The sample names ``oblique``: the
    first picture anyone sees is framed as their own files are. ``spec``:
    ``touchframe.data.spec.SceneSpec``; ``bounds``: its ``Bounds``, which centre the projection."""
    if log is not None:
        return log.start_camera or Camera()
    view = view or spec.view or (FILES_VIEW if spec.from_files else None)
    if view is None:
        return Camera()
    from touchframe.data.shown import shown_points

    return frame(shown_points(spec), bounds.center, bounds.radius, aspect, settings.fov_deg, view,
                 zoom_range=(settings.zoom_min, settings.zoom_max))
