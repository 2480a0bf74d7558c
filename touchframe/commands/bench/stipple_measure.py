"""Measurements of the stipples: density on paper under zoom, blue-noise quality, walk time.

Blue-noise quality by nearest-neighbour (NN) distances of the dots on the screen:

- ``nn_ratio``: mean NN distance over its expectation for uniform random points of the same
  density, 1 / (2 sqrt(rho)) (the Clark-Evans ratio): 1.0 for random points, higher when dots
  keep their distance (a hexagonal grid is 2.15);
- ``nn_cv``: standard deviation over mean of the NN distances: 0.52 for random points, small
  when every dot has its neighbours at about the same distance (no clumps, no holes).

Only dots at least ``margin`` from the window's edge are measured (their true nearest
neighbour may lie outside), against all dots.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from renderers.stipple.tiles import TileSet
from renderers.stipple.walk import DEFAULT_DEPTH, Face, WalkStats, walk_face
from renderers.view import View
from touchframe.camera import Camera, Projection

HALF_MM = 100.0
"""The test scene: bounds +-100 mm, a z slice through 0 that covers the window at zoom 1."""


@dataclass(frozen=True)
class NNStats:
    count: int
    nn_ratio: float
    nn_cv: float


def nn_stats(points: np.ndarray, window: tuple[float, float], margin: float) -> NNStats:
    """NN statistics of (M, 2) screen points in [0, w) x [0, h) (see the module docstring)."""
    p = np.asarray(points, np.float64)
    w, h = window
    inner = np.flatnonzero((p[:, 0] > margin) & (p[:, 0] < w - margin)
                           & (p[:, 1] > margin) & (p[:, 1] < h - margin))
    if len(inner) < 2 or len(p) < 2:
        return NNStats(len(inner), float("nan"), float("nan"))
    nearest = np.empty(len(inner))
    for start in range(0, len(inner), 512):
        rows = inner[start:start + 512]
        d2 = ((p[rows, None, :] - p[None, :, :]) ** 2).sum(axis=2)
        d2[np.arange(len(rows)), rows] = np.inf
        nearest[start:start + len(rows)] = np.sqrt(d2.min(axis=1))
    rho = len(p) / (w * h)
    mean = float(nearest.mean())
    return NNStats(len(inner), mean * 2.0 * float(np.sqrt(rho)), float(nearest.std()) / mean)


def frontal(zoom: float, size: tuple[int, int], tilt: float = 0.0) -> tuple[View, Face]:
    """A view from +z at ``zoom`` and the z = 0 slice face (2 x ``HALF_MM`` a side) it sees;
    ``tilt``: the camera turned that many radians about x (the slice seen at a slant)."""
    from touchframe import quaternion as qt
    from touchframe.scene import Bounds

    b = Bounds(((-HALF_MM, HALF_MM),) * 3)
    cam = Camera(zoom=zoom) if tilt == 0.0 else Camera(rotation=qt.from_axis_angle((1.0, 0.0, 0.0), tilt),
                                                       zoom=zoom)
    proj = Projection(cam, b.center, b.radius, size[0] / size[1], 30.0)
    view = View.from_projection(proj, size[0], size[1])
    half = 4.0 * HALF_MM  # wider than the window at zoom 1
    face = Face((0.0, 0.0, 0.0), (1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (-half, half), (-half, half), 3, 2)
    return view, face


def screen_points(tiles: TileSet, zoom: float, size: tuple[int, int], density: float,
                  depth: int = DEFAULT_DEPTH, stats: WalkStats | None = None) -> np.ndarray:
    """(M, 2) pixel positions of the dots inside the window of the frontal view at ``zoom``."""
    view, face = frontal(zoom, size)
    world = walk_face(tiles, face, view.mvp, size, density, depth, stats)
    px = view.world_to_pixel(world)
    ok = (px[:, 0] >= 0) & (px[:, 0] < size[0]) & (px[:, 1] >= 0) & (px[:, 1] < size[1])
    return px[ok]


def count_deviation(tiles: TileSet, density: float, depth: int = DEFAULT_DEPTH,
                    zooms: tuple[float, ...] = (1.0, 1.5, 2.0, 3.0, 4.0, 5.7, 8.0),
                    size: tuple[int, int] = (320, 240)) -> tuple[float, list[float]]:
    """(max |count per px^2 / density - 1| in %, the ratios per zoom) over ``zooms``."""
    area = size[0] * size[1]
    ratios = [len(screen_points(tiles, z, size, density, depth)) / (area * density) for z in zooms]
    return 100.0 * max(abs(r - 1.0) for r in ratios), ratios


def zoom_sweep(tiles: TileSet, density: float, zooms: np.ndarray | tuple[float, ...], half_mm: float,
               size: tuple[int, int] = (240, 180), depth: int = DEFAULT_DEPTH,
               tilt: float = 0.0) -> tuple[list[int], list[int]]:
    """Zooming in must only add dots. Per zoom (ascending): the dots of the z = 0 slice inside
    the world square ``|x|, |y| < half_mm`` (keep it well inside the view at the largest zoom:
    then the frustum decides nothing), and how many dots of the zoom before are not among them
    (none further than 1e-6 mm). Returns (counts, lost)."""
    counts, lost = [], []
    before = np.zeros((0, 2))
    for z in zooms:
        view, face = frontal(float(z), size, tilt)
        p = walk_face(tiles, face, view.mvp, size, density, depth)[:, :2]
        p = p[np.all(np.abs(p) < half_mm, axis=1)]
        if len(before):
            if len(p) == 0:
                lost.append(len(before))
            else:
                d2 = ((before[:, None, :] - p[None, :, :]) ** 2).sum(axis=2).min(axis=1)
                lost.append(int(np.count_nonzero(d2 > 1e-12)))
        counts.append(len(p))
        before = p
    return counts, lost


def random_nn(density: float, size: tuple[int, int], seed: int = 1) -> NNStats:
    """The same statistics for uniform random points: the baseline blue noise must beat."""
    rng = np.random.default_rng(seed)
    m = rng.poisson(density * size[0] * size[1])
    return nn_stats(rng.random((m, 2)) * size, size, 3.0 / np.sqrt(density))


def walk_ms(tiles: TileSet, density: float, depth: int = DEFAULT_DEPTH, size: tuple[int, int] = (880, 720),
            repeat: int = 15, zoom: float = 4.0) -> tuple[float, WalkStats]:
    """Median CPU ms of one frame's walk: three slice faces of a brain-sized cut (100 mm
    squares through the centre) seen at 45 degrees and ``zoom``, at ``size`` render px."""
    from touchframe import quaternion as qt
    from touchframe.scene import Bounds

    b = Bounds(((-HALF_MM, HALF_MM),) * 3)
    q = qt.normalize(qt.multiply(qt.from_axis_angle((1.0, 0.0, 0.0), -0.9),
                                 qt.from_axis_angle((0.0, 0.0, 1.0), 0.8)))
    proj = Projection(Camera(rotation=q, zoom=zoom), b.center, b.radius, size[0] / size[1], 30.0)
    view = View.from_projection(proj, *size)
    r = HALF_MM
    faces = [Face((0.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0), (0.0, r), (0.0, r), 1, 0),
             Face((0.0, 0.0, 0.0), (1.0, 0.0, 0.0), (0.0, 0.0, 1.0), (0.0, r), (0.0, r), 2, 1),
             Face((0.0, 0.0, 0.0), (1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, r), (0.0, r), 3, 2)]
    times = []
    stats = WalkStats()
    for i in range(repeat):
        s = WalkStats()
        t0 = time.perf_counter()
        for f in faces:
            walk_face(tiles, f, view.mvp, size, density, depth, s)
        times.append(time.perf_counter() - t0)
        if i == 0:
            stats = s
    return 1000.0 * float(np.median(times)), stats
