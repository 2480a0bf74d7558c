"""The overlay of the newest snapshot, for the window to draw at input rate on top of the frame.

Why here and not in the frame: the renderer drew the hints (touch marks, plane lines, boxes,
spheres, icons) into each rendered frame, so during a 2-D preview they moved with the old frame
and reached the finger only with the next real frame (a few hundred ms on llvmpipe). The window
draws them itself in every tick, of the snapshot it just took, and the window's frames skip the
overlay pass (``FrameMaker.overlay_in_frames``). ``explore --headless``, prints and every other
use of a renderer keep drawing it into the image as before.

The geometry is the renderer's own (``renderers.overlay.shapes``: ``overlay_shapes`` and
``tessellate``, float64 numpy) for a ``View`` of the window's size, so the window's overlay is
the frame's pixel for pixel up to rasterization; ``vertices`` answers None while nothing
changed, so the window re-uploads only when the shapes change.

Kivy-free: ``overlay_canvas`` holds the kivy instructions, the tests check the vertices here.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from renderers.base import FrameState
from renderers.overlay.shapes import FLOATS_PER_VERTEX, overlay_shapes, tessellate
from renderers.view import View
from touchframe.camera import Projection
from touchframe.scene import Bounds


def overlay_state(snap: Any, approximate: bool = False) -> FrameState:
    """What the overlay of ``snap`` (a ``loop.Snapshot``) reads: the hints, the regions and the
    selection mode; ``approximate``: the frame on screen selected on a display prefix."""
    return FrameState.from_scene(snap.scene, overlay=snap.overlay, approximate=approximate)


def overlay_view(snap: Any, size: tuple[int, int], bounds: Bounds, fov_deg: float,
                 approximate: bool = False) -> View:
    """The ``View`` of a frame of ``snap`` at ``size`` (W, H), as ``FrameMaker._frame`` makes it."""
    w, h = size
    projection = Projection(snap.scene.camera, bounds.center, bounds.radius, w / h, fov_deg)
    return View.from_projection(projection, w, h, 1.0, overlay_state(snap, approximate))


def key_of(snap: Any, size: tuple[int, int], approximate: bool) -> tuple[Any, ...]:
    """Everything the overlay's shapes depend on: equal keys, equal shapes."""
    s = snap.scene
    return (snap.overlay, s.camera, s.boxes, s.spheres, s.selection_mode, s.selection, s.aspect,
            tuple(size), approximate)


@dataclass
class WindowOverlay:
    """The vertices of the newest snapshot's overlay, rebuilt only when its shapes change."""

    bounds: Bounds
    fov_deg: float
    _key: tuple[Any, ...] | None = None

    def vertices(self, snap: Any, size: tuple[int, int], approximate: bool = False) -> np.ndarray | None:
        """(V, 8) float64 (``shapes.VERTEX_LAYOUT``, window px, y down) when the overlay changed
        since the last call (an empty array: nothing to draw), None when it is the same."""
        key = key_of(snap, size, approximate)
        if key == self._key:
            return None
        self._key = key
        shapes = overlay_shapes(overlay_view(snap, size, self.bounds, self.fov_deg, approximate))
        return tessellate(shapes) if shapes else np.empty((0, FLOATS_PER_VERTEX))
