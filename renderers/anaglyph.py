"""Red/cyan anaglyph stereo: two eye views of one projection, composed into one image.

The eyes (``Stereo.eye_offsets``) sit ``separation`` times the viewing distance D apart, half
each side of the mono eye; ``renderers.view`` shifts each eye's frustum (off-axis) so the
plane through the scene centre, at depth D, has zero parallax: the brain floats around the
screen plane, and the overlays (drawn once, on the composed image) lie on it.

Default separation 1/30 of D: at the sample's framing a point one bounding radius behind the
centre is shifted ~9 px at 880x720 (1 % of the width), inside the usual comfort limit of 1-3 %
of the image width for red/cyan glasses; zooming (a magnification) scales the parallax with it.

Composition (``anaglyph.glsl``): red = the left eye's luminance, green and blue = the right
eye's. The pen-and-ink style is already black and white, so both channels carry the full
drawing and nothing is lost to colour rivalry; a coloured renderer is reduced to gray.
Cost: two renders of the scene plus two full-screen passes over the image (``touchframe
render --anaglyph``; ``OffscreenFrame.render(anaglyph=...)``).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from renderers.gl import SAMPLER_UNITS, GLContext
from renderers.shaders import DEFAULT as SHADERS

if TYPE_CHECKING:
    from touchframe.camera import Projection

TARGET = "anaglyph"
"""The ``renderers.gl.TARGETS`` row that keeps the left eye and receives the right one."""


@dataclass(frozen=True)
class Stereo:
    """How far apart the eyes are."""

    separation: float = 1.0 / 30.0
    """Eye distance as a fraction of the viewing distance (``Projection.distance``)."""

    def __post_init__(self) -> None:
        if not 0.0 < self.separation < 1.0:
            raise ValueError(f"eye separation must lie in (0, 1) of the viewing distance, "
                             f"got {self.separation}")

    def eye_offsets(self, projection: Projection) -> tuple[float, float]:
        """(left, right) ``View.eye_offset_mm``: -/+ half the separation in mm."""
        half = 0.5 * self.separation * projection.distance
        return -half, half


class AnaglyphComposer:
    """Builds the anaglyph in the frame's ``anaglyph`` target, one eye at a time."""

    def __init__(self, gl: GLContext) -> None:
        self.gl = gl
        self._program: Any = None
        self._vao: Any = None

    def add_eye(self, eye: int, image: Any, size: tuple[int, int]) -> Any:
        """Write eye 0 (left: red) or 1 (right: green, blue) from the texture ``image`` (the eye's
        finished image, ``size`` px); returns the anaglyph framebuffer. ``image`` is always RGB
        (``renderers.frame.resolved``: ``resolve``, or ``color`` at ssaa 1), so a renderer drawing
        one-channel ``ink`` needs nothing here."""
        import moderngl

        ctx = self.gl.ctx
        if self._program is None:
            self._program = SHADERS.program(ctx, "anaglyph.glsl")
            self._vao = ctx.vertex_array(self._program, [])
        fbo = self.gl.targets.framebuffer((TARGET,))
        # moderngl applies a framebuffer's colour mask when it is bound: set it before use()
        fbo.color_mask = (True, False, False, True) if eye == 0 else (False, True, True, False)
        fbo.use()
        fbo.viewport = (0, 0, *size)
        ctx.disable(moderngl.DEPTH_TEST | moderngl.BLEND)
        unit = SAMPLER_UNITS["color"]
        image.use(location=unit)
        self._program["u_image"].value = unit
        self._vao.render(moderngl.TRIANGLES, vertices=3)
        fbo.color_mask = (True, True, True, True)
        fbo.use()  # the full mask back on, for whatever draws on the anaglyph next (overlays)
        return fbo

    def release(self) -> None:
        if self._program is not None:
            self._vao.release()
            self._program.release()
            self._program = self._vao = None
