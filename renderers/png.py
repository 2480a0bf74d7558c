"""PNG writing without Pillow: zlib + struct, 8-bit gray/RGB, 1-bit for print, DPI in pHYs.

Why no Pillow: the format needs four chunks and a deflate stream, which the standard library
has; one dependency less on every render machine. Why atomic (temp file, fsync, rename): a
paper's figure script that reads the PNG while a render is being rewritten must see the old
image or the new one, never half of one.

``read_png`` reads back what ``write_png`` writes (filter type 0, no interlace): for tests.
"""

from __future__ import annotations

import os
import struct
import zlib
from pathlib import Path

import numpy as np

from touchframe.atomic import atomic_write

_SIGNATURE = b"\x89PNG\r\n\x1a\n"
_COLOR_TYPE = {1: 0, 3: 2}  # channels -> PNG colour type (gray, RGB)
_INCH_M = 0.0254


def _chunk(kind: bytes, data: bytes) -> bytes:
    return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data))


def encode_png(image: np.ndarray, dpi: float | None = None, level: int = 6) -> bytes:
    """PNG bytes of ``image``: (H, W) or (H, W, 3) uint8, or (H, W) bool (1-bit, True = white)."""
    image = np.asarray(image)
    if image.ndim not in (2, 3) or min(image.shape[:2]) < 1:
        raise ValueError(f"image must be (H, W) or (H, W, 3), got shape {image.shape}")
    height, width = image.shape[:2]
    if image.dtype == np.bool_:
        if image.ndim != 2:
            raise ValueError("a 1-bit image must be (H, W)")
        depth, color_type = 1, 0
        rows = np.packbits(image, axis=1)  # MSB first, rows padded to a byte, as PNG wants
    else:
        if image.dtype != np.uint8:
            raise ValueError(f"image must be uint8 or bool, got {image.dtype}")
        channels = 1 if image.ndim == 2 else image.shape[2]
        if channels not in _COLOR_TYPE:
            raise ValueError(f"image must have 1 or 3 channels, got {channels}")
        depth, color_type = 8, _COLOR_TYPE[channels]
        rows = image.reshape(height, -1)
    raw = np.empty((height, rows.shape[1] + 1), dtype=np.uint8)
    raw[:, 0] = 0  # filter type 0 (None) on every row
    raw[:, 1:] = rows
    out = [_SIGNATURE, _chunk(b"IHDR", struct.pack(">IIBBBBB", width, height, depth, color_type, 0, 0, 0))]
    if dpi is not None:
        if not dpi > 0:
            raise ValueError(f"dpi must be positive, got {dpi}")
        ppm = round(dpi / _INCH_M)
        out.append(_chunk(b"pHYs", struct.pack(">IIB", ppm, ppm, 1)))  # unit 1 = metre
    out.append(_chunk(b"IDAT", zlib.compress(raw.tobytes(), level)))
    out.append(_chunk(b"IEND", b""))
    return b"".join(out)


def write_png(path: str | os.PathLike[str], image: np.ndarray, dpi: float | None = None) -> Path:
    """Write ``image`` to ``path`` atomically (temp file in the same folder, then rename)."""
    path = Path(path)
    data = encode_png(image, dpi)
    atomic_write(path, data)
    return path


def read_png(data: bytes) -> tuple[np.ndarray, float | None]:
    """(image, dpi) from PNG bytes as ``encode_png`` writes them (1-bit -> bool array)."""
    if data[:8] != _SIGNATURE:
        raise ValueError("not a PNG file")
    pos, idat, dpi, header = 8, [], None, None
    while pos < len(data):
        (length,) = struct.unpack(">I", data[pos:pos + 4])
        kind, body = data[pos + 4:pos + 8], data[pos + 8:pos + 8 + length]
        (crc,) = struct.unpack(">I", data[pos + 8 + length:pos + 12 + length])
        if crc != zlib.crc32(kind + body):
            raise ValueError(f"bad CRC in chunk {kind!r}")
        if kind == b"IHDR":
            header = struct.unpack(">IIBBBBB", body)
        elif kind == b"pHYs":
            ppm_x, _, unit = struct.unpack(">IIB", body)
            dpi = ppm_x * _INCH_M if unit == 1 else None
        elif kind == b"IDAT":
            idat.append(body)
        pos += 12 + length
    if header is None:
        raise ValueError("PNG without IHDR")
    width, height, depth, color_type = header[:4]
    raw = np.frombuffer(zlib.decompress(b"".join(idat)), dtype=np.uint8).reshape(height, -1)
    if np.any(raw[:, 0] != 0):
        raise ValueError("read_png reads filter type 0 only")
    rows = raw[:, 1:]
    if depth == 1:
        return np.unpackbits(rows, axis=1)[:, :width].astype(bool), dpi
    channels = {0: 1, 2: 3}[color_type]
    image = rows.reshape(height, width, channels)
    return (image[:, :, 0] if channels == 1 else image).copy(), dpi


def to_bw(rgb: np.ndarray, threshold: int = 128) -> np.ndarray:
    """1-bit print image: luminance (Rec. 709 weights on the stored values) >= threshold -> white."""
    rgb = np.asarray(rgb, dtype=np.float32)
    luma = rgb[..., 0] * 0.2126 + rgb[..., 1] * 0.7152 + rgb[..., 2] * 0.0722
    return luma >= threshold
