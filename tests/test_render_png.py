"""PNG writing without Pillow: round trips, DPI, 1-bit, atomic replacement."""

from __future__ import annotations

import struct
import zlib

import numpy as np
import pytest

from renderers import png

RNG = np.random.default_rng(3)


@pytest.mark.parametrize("shape", [(7, 5), (4, 9, 3), (1, 1), (1, 1, 3)])
def test_round_trip_8bit(shape):
    image = RNG.integers(0, 256, size=shape, dtype=np.uint8)
    back, dpi = png.read_png(png.encode_png(image, dpi=300))
    assert np.array_equal(back, image)
    assert dpi == pytest.approx(300, abs=0.02)  # pixels per metre are integers


@pytest.mark.parametrize("width", [1, 7, 8, 9, 17])
def test_round_trip_1bit(width):
    image = RNG.random((5, width)) > 0.5
    data = png.encode_png(image)
    width_, height, depth, color_type = struct.unpack(">IIBB", data[16:26])
    assert (width_, height, depth, color_type) == (width, 5, 1, 0)
    back, dpi = png.read_png(data)
    assert back.dtype == bool and np.array_equal(back, image) and dpi is None


def test_chunks_are_standard():
    data = png.encode_png(np.zeros((2, 3, 3), np.uint8), dpi=600)
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    kinds = []
    pos = 8
    while pos < len(data):
        (length,) = struct.unpack(">I", data[pos:pos + 4])
        kind = data[pos + 4:pos + 8]
        (crc,) = struct.unpack(">I", data[pos + 8 + length:pos + 12 + length])
        assert crc == zlib.crc32(data[pos + 4:pos + 8 + length])
        kinds.append(kind)
        if kind == b"pHYs":
            assert struct.unpack(">IIB", data[pos + 8:pos + 17]) == (23622, 23622, 1)  # 600 dpi
        pos += 12 + length
    assert kinds == [b"IHDR", b"pHYs", b"IDAT", b"IEND"]


def test_bad_images_are_refused():
    for bad in (np.zeros((2, 2, 4), np.uint8), np.zeros((2, 2), np.float32), np.zeros((0, 3), np.uint8),
                np.zeros((2, 2, 3), bool)):
        with pytest.raises(ValueError):
            png.encode_png(bad)
    with pytest.raises(ValueError, match="dpi"):
        png.encode_png(np.zeros((1, 1), np.uint8), dpi=0)


def test_write_is_atomic(tmp_path, monkeypatch):
    out = tmp_path / "a.png"
    png.write_png(out, np.full((3, 3), 7, np.uint8), dpi=72)
    old = out.read_bytes()

    def broken(*args, **kwargs):
        raise OSError("disk full")

    monkeypatch.setattr(png.os, "replace", broken)
    with pytest.raises(OSError, match="disk full"):
        png.write_png(out, np.zeros((3, 3), np.uint8))
    assert out.read_bytes() == old  # the old image, whole
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.png"]  # no temp file left


def test_to_bw_thresholds_luminance():
    rgb = np.array([[[255, 255, 255], [0, 0, 0], [128, 128, 128], [255, 0, 0], [0, 255, 0]]], np.uint8)
    assert png.to_bw(rgb).tolist() == [[True, False, True, False, True]]


def test_written_png_gets_the_mode_open_would_give(tmp_path):
    """mkstemp makes 0600 files; a figure must be readable like any file the user writes."""
    import os

    from renderers.png import write_png

    mask = os.umask(0o022)
    try:
        path = write_png(tmp_path / "m.png", np.zeros((2, 3, 3), np.uint8))
    finally:
        os.umask(mask)
    assert (path.stat().st_mode & 0o777) == 0o644
    assert [p.name for p in tmp_path.iterdir()] == ["m.png"]
