"""The rendered image into the kivy window: a kivy ``Texture`` updated with ``blit_buffer``.

Two ways were measured to get moderngl's picture into kivy's window (880x720, Mesa llvmpipe,
2 cores, SDL offscreen window; ``touchframe bench app`` re-measures both, ``blit_*`` keys):

    shared context: moderngl.create_context() on kivy's context, render into an FBO,
                    ctx.copy_framebuffer(screen, fbo)                       4.7 ms / frame
    offscreen EGL:  render on the render thread's own EGL context, fb.read   2.6 ms
                    + Texture.blit_buffer on kivy's side                     1.1 ms
                                                                             3.7 ms / frame

The offscreen path is the cheaper one here, and it is the one that keeps input alive: all GL
work (the ~1.1 s marching cubes included) runs on the render thread's own context, and kivy's
GL state is never touched by moderngl, so there is nothing of kivy's (bound framebuffer,
viewport, blend, depth) to restore. The price: one frame's read-back and upload (above).

Rows arrive bottom row first (GL order): the texture takes them as they are, no flip copy.
"""

from __future__ import annotations

import time

import numpy as np


class FrameTexture:
    """One kivy texture the size of the last frame; ``rectangle`` draws it over the window."""

    def __init__(self) -> None:
        self.texture = None
        self.size: tuple[int, int] = (0, 0)

    def blit(self, image_bottom_first: np.ndarray) -> float:
        """Upload an (H, W, 3) uint8 image (GL row order); returns the seconds it took."""
        from kivy.graphics.texture import Texture

        started = time.perf_counter()
        h, w = image_bottom_first.shape[:2]
        if self.texture is None or self.size != (w, h):
            self.texture = Texture.create(size=(w, h), colorfmt="rgb")
            self.texture.mag_filter = "nearest"  # a smaller frame while moving: crisp ink, no gray
            self.size = (w, h)
        self.texture.blit_buffer(np.ascontiguousarray(image_bottom_first).reshape(-1), colorfmt="rgb",
                                 bufferfmt="ubyte")
        return time.perf_counter() - started
