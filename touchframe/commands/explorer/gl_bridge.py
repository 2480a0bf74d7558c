"""The rendered image into the kivy window: kivy ``Texture``\\ s updated with ``blit_buffer``.

Two ways get moderngl's picture into kivy's window: a shared context (moderngl on kivy's
context, render into an FBO, ``copy_framebuffer`` to the screen), or an offscreen EGL context
on the render thread (``fb.read``, then ``Texture.blit_buffer`` on kivy's side);
``touchframe bench app`` measures the blit (``blit`` in ``breakdown_ms``).

The offscreen path is no dearer on llvmpipe, and it is the one that keeps input alive: all GL
work (the marching cubes included, about a second) runs on the render thread's own context, and kivy's
GL state is never touched by moderngl, so there is nothing of kivy's (bound framebuffer,
viewport, blend, depth) to restore. The price: one frame's read-back and upload (above).

Rows arrive bottom row first (GL order): the texture takes them as they are, no flip copy.

Why a ring of textures and not one: an upload into the texture the window drew last waits
until that draw has been rasterized, and on llvmpipe the window's draw queues behind the
render thread's passes, so one texture made each upload wait tens of milliseconds (a median
of 54-75 ms on a loaded 2-core machine, all of it waiting: 0.6 ms of the window thread's CPU).
The next texture of the ring is not in any queued draw, and its upload takes 0.4 ms.
"""

from __future__ import annotations

import time

import numpy as np

RING = 3
"""Textures taken in turn: the one on screen, the one whose draw may still be queued, and the
one written now."""


class FrameTexture:
    """The kivy texture of the last frame (``texture``: what ``rectangle`` draws over the window),
    one of a ring of ``RING``, each the size of the last frame written into it."""

    def __init__(self, ring: int = RING) -> None:
        self.slots: list = [None] * ring
        self.turn = -1
        """Index of the slot that holds the last frame (-1: none yet)."""

    @property
    def texture(self) -> object:
        return self.slots[self.turn] if self.turn >= 0 else None

    @property
    def size(self) -> tuple[int, int]:
        tex = self.texture
        return tuple(tex.size) if tex is not None else (0, 0)  # type: ignore[attr-defined]

    def blit(self, image_bottom_first: np.ndarray) -> float:
        """Upload an (H, W, 3) uint8 image (GL row order) into the ring's next texture, which
        becomes ``texture``; returns the seconds it took."""
        from kivy.graphics.texture import Texture

        started = time.perf_counter()
        h, w = image_bottom_first.shape[:2]
        turn = (self.turn + 1) % len(self.slots)
        tex = self.slots[turn]
        if tex is None or tuple(tex.size) != (w, h):
            tex = Texture.create(size=(w, h), colorfmt="rgb")
            # Nearest both ways: a smaller frame while moving is magnified, a preview that zooms
            # out or a trackball map that shortens an axis minifies, and a linear filter there
            # would gray the 1-px ink (and make the preview differ from ``trackball.warp``'s).
            tex.mag_filter = "nearest"
            tex.min_filter = "nearest"
            self.slots[turn] = tex
        tex.blit_buffer(np.ascontiguousarray(image_bottom_first).reshape(-1), colorfmt="rgb",
                        bufferfmt="ubyte")
        self.turn = turn
        return time.perf_counter() - started
