"""The overlay's kivy instructions: one ``RenderContext`` with the overlay's shader and a ``Mesh``.

Why a ``RenderContext`` and not kivy's ``Line``: the overlay's look is ``shapes.tessellate``'s
quads with the one-pixel coverage ramp of ``overlay.glsl``; drawing those same vertices with the
same ramp (``overlay_es2.glsl``, kivy's GLSL ES 2 dialect) gives the window the renderer's
overlay, where kivy's own lines would be a second look to keep equal. The mesh is replaced only
when ``window_overlay.WindowOverlay`` says the shapes changed.

kivy is imported inside the methods, as in ``gl_bridge``: only ``kivy_app`` makes one, after the
window is configured.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from renderers.overlay.painter import ES2_SOURCE

MAX_VERTICES = 65535
"""kivy's mesh indices are 16-bit: a bigger overlay is split into meshes of at most this many
(a multiple of 3, so no triangle is split)."""
VERTEX_FORMAT = [(b"in_position", 2, "float"), (b"in_color", 4, "float"), (b"in_edge", 2, "float")]
"""``shapes.VERTEX_LAYOUT`` as kivy's vertex format (names of ``overlay_es2.glsl``)."""


class OverlayCanvas:
    """``context``: the instruction to add to a canvas; ``show(vertices, size)`` replaces what it draws."""

    def __init__(self) -> None:
        from kivy.graphics import RenderContext

        self.context = RenderContext(use_parent_projection=True)
        self.context.shader.source = str(ES2_SOURCE)
        if not self.context.shader.success:
            raise RuntimeError(f"the overlay's shader {ES2_SOURCE.name} did not compile")
        self.meshes: list[Any] = []
        self.vertices = 0
        """Vertices drawn now."""

    def show(self, vertices: np.ndarray, size: tuple[int, int]) -> None:
        """Draw ``vertices`` ((V, 8) window px, ``shapes.VERTEX_LAYOUT``) from now on, instead of
        what was drawn; ``size``: the window's (W, H)."""
        from kivy.graphics import Mesh

        self.context["u_size"] = (float(size[0]), float(size[1]))
        for mesh in self.meshes:
            self.context.remove(mesh)
        self.meshes = []
        step = MAX_VERTICES - MAX_VERTICES % 3
        for start in range(0, len(vertices), step):
            part = vertices[start:start + step]
            mesh = Mesh(vertices=np.ascontiguousarray(part, dtype=np.float32).ravel().tolist(),
                        indices=list(range(len(part))), fmt=VERTEX_FORMAT, mode="triangles")
            self.context.add(mesh)
            self.meshes.append(mesh)
        self.vertices = len(vertices)
