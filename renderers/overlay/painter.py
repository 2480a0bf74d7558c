"""Draws the overlay (``shapes.overlay_shapes``) on top of a finished image: one small program.

Why one program and a CPU tessellation: the overlay is a hundred-odd segments; projecting the
boxes and building the quads in numpy (float64) costs a millisecond or two per frame and keeps
every number testable, while the GPU side stays one vertex format and one blend state. Nothing is
allocated until there is something to draw: a frame without hints builds no program, no buffer.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from renderers.base import MemoryEntry
from renderers.overlay.shapes import VERTEX_LAYOUT, overlay_shapes, tessellate
from renderers.shaders import GLSL_DIR, ShaderSource

if TYPE_CHECKING:
    from renderers.gl import GLContext
    from renderers.view import View

SHADERS = ShaderSource((Path(__file__).resolve().parent / "glsl", GLSL_DIR))
ES2_SOURCE = Path(__file__).resolve().parent / "glsl" / "overlay_es2.glsl"
"""``overlay.glsl`` for kivy's shaders (GLSL ES 2): the explorer window draws the same vertices."""


class OverlayPainter:
    """``draw(view, framebuffer)``: the hints of ``view.state`` into ``framebuffer``, which has
    ``view``'s size (a crop of a bigger image is shifted by ``view.origin_px``)."""

    def __init__(self, gl: GLContext) -> None:
        self.gl = gl
        self._program: Any = None
        self._vbo: Any = None
        self._vao: Any = None
        self.last_vertices = 0
        """Vertices drawn by the last ``draw`` (0: nothing to draw)."""

    def draw(self, view: View, framebuffer: Any) -> None:
        shapes = overlay_shapes(view)
        vertices = tessellate(shapes) if shapes else np.empty((0, 8))
        self.last_vertices = len(vertices)
        if not len(vertices):
            return
        import moderngl

        data = np.ascontiguousarray(vertices, dtype=np.float32).tobytes()
        self._ensure(len(data))
        self._vbo.write(data)
        ctx = self.gl.ctx
        framebuffer.use()
        framebuffer.viewport = view.gl_viewport
        ctx.disable(moderngl.DEPTH_TEST | moderngl.CULL_FACE)
        ctx.enable(moderngl.BLEND)
        ctx.blend_func = moderngl.SRC_ALPHA, moderngl.ONE_MINUS_SRC_ALPHA
        self._program["u_origin"].value = tuple(float(o) for o in view.origin_px)
        self._program["u_size"].value = (float(view.width), float(view.height))
        self._vao.render(moderngl.TRIANGLES, vertices=len(vertices))
        ctx.disable(moderngl.BLEND)

    def _ensure(self, nbytes: int) -> None:
        """The program on first use; the buffer grown to the next power of two when too small."""
        ctx = self.gl.ctx
        if self._program is None:
            self._program = SHADERS.program(ctx, "overlay.glsl")
        if self._vbo is None or self._vbo.size < nbytes:
            if self._vbo is not None:
                self._vao.release()
                self._vbo.release()
            self._vbo = ctx.buffer(reserve=1 << max(12, (nbytes - 1).bit_length()))
            self._vao = ctx.vertex_array(self._program, [(self._vbo, VERTEX_LAYOUT, "in_position",
                                                          "in_color", "in_edge")])

    def memory(self) -> list[MemoryEntry]:
        if self._vbo is None:
            return []
        return [MemoryEntry("overlay:vertices", "buffer", self._vbo.size,
                            "overlay lines and icons, 8 float32 per vertex (grown by powers of two)")]

    def release(self) -> None:
        for obj in (self._vao, self._vbo, self._program):
            if obj is not None:
                obj.release()
        self._program = self._vbo = self._vao = None
