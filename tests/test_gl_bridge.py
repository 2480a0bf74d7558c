"""The window's frame textures: each upload goes to a texture no queued draw still reads."""

from __future__ import annotations

import sys
import types
from typing import ClassVar

import numpy as np

from touchframe.commands.explorer.gl_bridge import RING, FrameTexture


class FakeTexture:
    made: ClassVar[list[FakeTexture]] = []

    def __init__(self, size: tuple[int, int]) -> None:
        self.size = size
        self.uploads: list[bytes] = []

    @classmethod
    def create(cls, size: tuple[int, int], colorfmt: str) -> FakeTexture:
        assert colorfmt == "rgb"
        tex = cls(size)
        cls.made.append(tex)
        return tex

    def blit_buffer(self, data: np.ndarray, colorfmt: str, bufferfmt: str) -> None:
        self.uploads.append(bytes(data))


def _fake_kivy(monkeypatch) -> None:
    FakeTexture.made = []
    module = types.ModuleType("kivy.graphics.texture")
    module.Texture = FakeTexture  # type: ignore[attr-defined]
    monkeypatch.setitem(sys.modules, "kivy.graphics.texture", module)


def _image(w: int, h: int, value: int) -> np.ndarray:
    return np.full((h, w, 3), value, np.uint8)


def test_consecutive_frames_go_to_different_textures_in_turn(monkeypatch):
    _fake_kivy(monkeypatch)
    frames = FrameTexture()
    assert frames.texture is None and frames.size == (0, 0)
    shown = []
    for i in range(2 * RING):
        frames.blit(_image(44, 36, i))
        shown.append(frames.texture)
        assert frames.texture.uploads[-1] == bytes(_image(44, 36, i))  # the one shown has the frame
    assert len(FakeTexture.made) == RING  # made once, then reused
    assert all(shown[i] is not shown[i + 1] for i in range(len(shown) - 1))
    assert all(shown[i] is shown[i + RING] for i in range(RING))
    assert frames.size == (44, 36)


def test_a_new_size_makes_a_new_texture_in_that_slot_only(monkeypatch):
    _fake_kivy(monkeypatch)
    frames = FrameTexture(ring=2)
    frames.blit(_image(44, 36, 1))
    frames.blit(_image(44, 36, 2))
    frames.blit(_image(88, 72, 3))  # the still frame after a gesture: full size
    assert frames.size == (88, 72)
    assert [t.size for t in FakeTexture.made] == [(44, 36), (44, 36), (88, 72)]
    assert frames.slots[1].size == (44, 36)  # the other slot keeps its texture
