"""The rendered image into the kivy window: a kivy ``Texture`` updated with ``blit_buffer``.

Two ways get moderngl's picture into kivy's window: a shared context (moderngl on kivy's
context, render into an FBO, ``copy_framebuffer`` to the screen), or an offscreen EGL context
on the render thread (``fb.read``, then ``Texture.blit_buffer`` on kivy's side);
``touchframe bench app`` measures the blit (``blit_*`` keys).

The offscreen path is no dearer on llvmpipe, and it is the one that keeps input alive: all GL
work (the marching cubes included, about a second) runs on the render thread's own context, and kivy's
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
