"""The trackball preview: the last finished frame moved by the 2-D affine map that best fits the turn.

Why an approximation: a trackball turn changes which side of the brain faces the eye, so no
2-D map gives the new picture (``preview``'s similarity is exact only for pan, zoom and turns
about the view axis). But over the few degrees between two frames the picture's points move
nearly as a plane does, and a least-squares affine map (6 numbers) of where the scene's points
were to where they are now follows that motion; the window draws the frame with it in the tick
the sample arrives, and the real frame replaces it. ``touchframe bench app`` measures how close
it is (ink IoU against the real frame of the same state, and the stale frame's) and what it
costs per tick (``trackball_preview_iou``, ``trackball_stale_iou``, ``trackball_preview_ms``).

Which points: ``touchframe.data.shown.shown_points`` (on or inside everything drawn, what the
start view frames), a fixed random subset; of them only the half nearer the eye in the old view,
since the far half is hidden behind the near one and moves the other way in a turn. A
depth-buffer reprojection would need each frame's depth read back too (and each renderer keeps
its depth differently); these points cost the frames nothing.

What it can and cannot do: it moves the silhouette and the surface's features with the turn
(the mean difference and the tone drop), but the hatching's strokes are laid in screen space,
so the moved frame's strokes cross the real frame's and the ink IoU gains little.

Kivy-free and float64 like ``preview``: the window turns the map into its canvas matrix, the
bench warps images with ``warp``, the tests check the numbers here.
"""

from __future__ import annotations

import numpy as np

from renderers.view import rotation_matrix
from touchframe.camera import Projection
from touchframe.commands.explorer.preview import Affine, same_but_camera, scene_similarity
from touchframe.scene import Scene

POINTS = 2000
"""Scene points fitted at most: ~1-2 ms a fit on a loaded 2-core machine. Measured on the tour's
turns, 5000 or 20000 points (2-6x the time), all points or only the nearest one per screen cell
(a coarse depth buffer of the points) move the preview's ink IoU and mean difference by less than
the pairs differ from each other."""
MIN_POINTS = 12
"""Fewer points in front of both eyes: no fit (the preview keeps the frame as it is)."""


def sample_points(points: np.ndarray, n: int = POINTS, seed: int = 0) -> np.ndarray:
    """(<= n, 3) float64: a fixed random subset of ``points`` (the same every run)."""
    p = np.asarray(points, dtype=np.float64).reshape(-1, 3)
    if len(p) <= n:
        return p
    return p[np.random.default_rng(seed).choice(len(p), n, replace=False)]


def to_view(projection: Projection, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(N, 2) view units and (N,) depths of world points: ``Projection.world_to_view`` for many."""
    rot = rotation_matrix(projection.camera.rotation)
    v = (points - np.asarray(projection.center, dtype=np.float64)) @ rot.T
    v[:, :2] += np.asarray(projection.camera.pan, dtype=np.float64)
    depth = projection.distance - v[:, 2]
    f = projection.camera.zoom / projection.tan_half
    with np.errstate(divide="ignore", invalid="ignore"):
        return f * v[:, :2] / depth[:, None], depth


def fit(old: Projection, new: Projection, points: np.ndarray) -> Affine | None:
    """The affine map from a frame of ``old`` to the picture of ``new`` that moves the near half
    of the ``points`` inside the old frame (module docstring) least far from where ``new`` puts
    them; None when too few lie in it and in front of both eyes."""
    u0, d0 = to_view(old, points)
    u1, d1 = to_view(new, points)
    seen = (np.abs(u0[:, 0]) <= old.aspect) & (np.abs(u0[:, 1]) <= 1.0)  # in the old frame (zoomed in:
    ok = np.flatnonzero((d0 > 0) & (d1 > 0) & seen)                      # not much of the brain)
    if len(ok) < MIN_POINTS:
        return None
    near = ok[d0[ok] <= np.median(d0[ok])]
    if len(near) >= MIN_POINTS:
        ok = near
    a = np.hstack([u0[ok], np.ones((len(ok), 1))])
    sol, *_ = np.linalg.lstsq(a, u1[ok], rcond=None)  # (3, 2): u1 = [u0, 1] @ sol
    m = sol[:2].T
    return Affine(((float(m[0, 0]), float(m[0, 1])), (float(m[1, 0]), float(m[1, 1]))),
                  (float(sol[2, 0]), float(sol[2, 1])))


def scene_map(shown: Scene, target: Scene, fov_deg: float, points: np.ndarray | None) -> Affine | None:
    """The trackball preview's map from a frame of ``shown`` to ``target``'s picture: only when
    the camera alone changed and no exact similarity (``preview.scene_similarity``) makes it,
    else None (so does a fit without points)."""
    if points is None or not len(points) or not same_but_camera(shown, target) \
            or scene_similarity(shown, target, fov_deg) is not None:
        return None
    b = target.bounds
    return fit(Projection(shown.camera, b.center, b.radius, shown.aspect, fov_deg),
               Projection(target.camera, b.center, b.radius, target.aspect, fov_deg), points)


def warp(image: np.ndarray, pixels: np.ndarray, size: tuple[int, int],
         background: int = 255) -> np.ndarray:
    """The (H, W, C) image (rows bottom first, as the window's texture) drawn with the window
    map ``pixels`` (``Affine.pixels`` of the output ``size`` (W, H)), stretched to that size
    first as the window stretches a smaller frame; nearest texel, as the texture's filter;
    ``background`` where no texel lands (the window's paper-white clear colour)."""
    w, h = size
    ih, iw = image.shape[:2]
    inv = np.linalg.inv(pixels)
    ys, xs = np.mgrid[0:h, 0:w]
    p = np.stack([xs.ravel() + 0.5, ys.ravel() + 0.5, np.ones(w * h)])
    src = inv @ p  # window px of the unmoved frame
    sx = np.floor(src[0] * iw / w).astype(np.int64)
    sy = np.floor(src[1] * ih / h).astype(np.int64)
    inside = (sx >= 0) & (sx < iw) & (sy >= 0) & (sy < ih)
    out = np.full((h * w, image.shape[2]), background, dtype=image.dtype)
    out[inside] = image[sy[inside], sx[inside]]
    return out.reshape(h, w, image.shape[2])
