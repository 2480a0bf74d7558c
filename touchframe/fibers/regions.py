"""Selection regions, boxes or spheres, behind one interface for the index and the reference.

A region is given as a ``touchframe.scene.Box`` or a (lo, hi) corner pair, or as a
``touchframe.scene.Sphere`` or a ``spheres.SphereBounds``; ``region_key`` turns it into its
validated float values (hashable: the index caches answers by them). Each kind keeps its own
exact segment test (``boxes.segments_hit``, ``spheres.segments_hit_sphere``); both start with
the same bounding-box overlap with ``candidate_box``, which is what makes the grid filter
conservative for either.
"""

from __future__ import annotations

from collections.abc import Iterable

import numpy as np

from touchframe.fibers.boxes import BoxBounds, box_bounds, points_in, segment_interval, segments_hit
from touchframe.fibers.spheres import (
    SphereBounds,
    points_in_sphere,
    segment_interval_sphere,
    segments_hit_sphere,
    sphere_bounds,
)
from touchframe.scene import Box, Sphere

Region = Box | BoxBounds | Sphere | SphereBounds
RegionKey = BoxBounds | SphereBounds


def region_key(region: Region) -> RegionKey:
    """The validated float values of a box or a sphere (``ValueError`` on a bad one)."""
    if isinstance(region, Sphere | SphereBounds):
        return sphere_bounds(region)
    return box_bounds(region)  # type: ignore[arg-type]


def region_keys(regions: Iterable[Region]) -> list[RegionKey]:
    return [region_key(r) for r in regions]


def candidate_box(key: RegionKey) -> BoxBounds:
    """The axis-aligned box a segment's bounding box must overlap to hit the region."""
    if isinstance(key, SphereBounds):
        return key.box()
    return key  # type: ignore[return-value]


def segments_hit_region(key: RegionKey, a: np.ndarray, b: np.ndarray, vertex_only: bool = False
                        ) -> np.ndarray:
    """(K,) bool: which float64 segments a[k]→b[k] meet the region (or, ``vertex_only``, have
    a vertex in it)."""
    if isinstance(key, SphereBounds):
        c, r = np.array(key.center), key.radius
        if vertex_only:
            return points_in_sphere(a, c, r) | points_in_sphere(b, c, r)
        return segments_hit_sphere(a, b, c, r)
    lo, hi = np.array(key[0]), np.array(key[1])
    if vertex_only:
        return points_in(a, lo, hi) | points_in(b, lo, hi)
    return segments_hit(a, b, lo, hi)


def segment_interval_region(key: RegionKey, a: np.ndarray, b: np.ndarray
                            ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(hit, t_enter, t_exit) per segment: the part of a + t (b − a) inside the (convex) region."""
    if isinstance(key, SphereBounds):
        return segment_interval_sphere(a, b, np.array(key.center), key.radius)
    return segment_interval(a, b, np.array(key[0]), np.array(key[1]))
