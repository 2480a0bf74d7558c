"""The volume as a 3-D texture: which texel format, and the bytes in GL's order.

Why these formats (one channel; the extraction reads texels with ``texelFetch``, never filtered):

- ``R8UI`` — integer values 0..255 (masks, label maps, 8-bit scans such as the sample's T1):
  1 byte a voxel, a quarter of ``R32F``, and exact. An *integer* texture rather than normalised
  ``R8``: a normalised texel is ``n / 255`` rounded by the driver, so a voxel equal to an
  integer iso-value could fall on either side of it; ``float(uint)`` cannot.
- ``R16UI`` — integer values 0..65535 (16-bit scans, big label maps): exact, 2 bytes.
- ``R16F`` — every value exactly representable in half precision (e.g. small signed integers,
  binary fractions): 2 bytes and still exact.
- ``R32F`` — everything else (probability maps, scaled scans, negative or fractional data):
  half precision keeps 11 bits, which moves a vertex by up to ``|value| / 2048 / gradient``
  voxels — visible on a gently sloping field — so such data stays float32.

Every choice is lossless, so the GPU classifies voxels exactly as the CPU reference does.
The sample's brain mask (197 x 233 x 189) is 8.7 MB as ``R8UI`` instead of 34.7 MB as ``R32F``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class TexelFormat:
    """A texel format and what it costs."""

    name: str
    moderngl_dtype: str
    numpy_dtype: np.dtype
    integer: bool
    why: str

    @property
    def bytes_per_voxel(self) -> int:
        return self.numpy_dtype.itemsize


FORMATS: dict[str, TexelFormat] = {
    "R8UI": TexelFormat("R8UI", "u1", np.dtype(np.uint8), True, "integer values 0..255: exact in 1 byte"),
    "R16UI": TexelFormat("R16UI", "u2", np.dtype(np.uint16), True,
                         "integer values 0..65535: exact in 2 bytes"),
    "R16F": TexelFormat("R16F", "f2", np.dtype(np.float16), False, "every value exact in half precision"),
    "R32F": TexelFormat("R32F", "f4", np.dtype(np.float32), False,
                        "fractional or wide-range values: half precision would move vertices"),
}


def choose_format(data: np.ndarray) -> TexelFormat:
    """The smallest lossless format for ``data`` (see the module docstring)."""
    values = np.asarray(data)
    if values.size == 0:
        return FORMATS["R8UI"]
    if not np.all(np.isfinite(values)):
        return FORMATS["R32F"]
    lo, hi = float(values.min()), float(values.max())
    if np.issubdtype(values.dtype, np.integer) or np.array_equal(values, np.round(values)):
        if lo >= 0 and hi <= 255:
            return FORMATS["R8UI"]
        if lo >= 0 and hi <= 65535:
            return FORMATS["R16UI"]
    with np.errstate(over="ignore"):  # too big for half: inf, caught below
        as_half = values.astype(np.float16)
    if np.all(np.isfinite(as_half)) and np.array_equal(as_half.astype(values.dtype), values):
        return FORMATS["R16F"]
    return FORMATS["R32F"]


def texel_bytes(data: np.ndarray, fmt: TexelFormat) -> bytes:
    """The voxels in ``fmt`` with x fastest (GL's texel order for a (X, Y, Z) texture)."""
    return np.asarray(data).astype(fmt.numpy_dtype, copy=False).tobytes(order="F")
