"""Smoothed label masks on disk, next to the meshes, so a second launch cuts them open at once.

Why: the slice pass samples the context volume on the first frame that has planes (the
explorer's first frame, with the default cut), and making that volume from a label file means
reading the .nii.gz and a full-resolution Gaussian (``touchframe.data.smooth``): ~0.7 s of a
cached start on 2 llvmpipe cores, where the meshes themselves come from the disk cache in
milliseconds. The smoothed values are integers 0..255 (quantised by ``smooth_mask``), so one
byte a voxel holds them exactly; reading one back is a few ms.

Key: ``SourcedVolumeSurface.source_key`` (the file's bytes, the labels, the smoothing and crop
constants, their version). One file per volume in ``mesh_cache.cache_dir()``: a header (magic,
shape, affine as float64) then the voxels, C order; written atomically like a mesh. A file that
does not parse is ignored (and overwritten); a folder that cannot be written is no error.
"""

from __future__ import annotations

import hashlib
import struct
from pathlib import Path

import numpy as np

from renderers.isosurface.mesh_cache import cache_dir

MAGIC = b"TFVOX001"
_HEADER = struct.Struct("<8s3I16d")  # magic, shape, affine (row major)


def voxel_key(source_key: tuple[bytes, ...]) -> str:
    """Hex name of one smoothed volume."""
    h = hashlib.blake2b(digest_size=20, person=b"tf-voxels")
    for part in source_key:
        h.update(len(part).to_bytes(4, "little"))
        h.update(part)
    return h.hexdigest()


def read(source_key: tuple[bytes, ...]) -> tuple[np.ndarray, np.ndarray] | None:
    """(float32 volume 0..255, affine) stored under ``source_key``, or None."""
    try:
        blob = (cache_dir() / f"{voxel_key(source_key)}.vox").read_bytes()
    except OSError:
        return None
    if len(blob) < _HEADER.size:
        return None
    magic, *rest = _HEADER.unpack_from(blob)
    shape, affine = tuple(int(n) for n in rest[:3]), np.array(rest[3:], np.float64).reshape(4, 4)
    if magic != MAGIC or len(blob) - _HEADER.size != int(np.prod(shape)):
        return None
    data = np.frombuffer(blob, np.uint8, offset=_HEADER.size).reshape(shape).astype(np.float32)
    return data, affine


def write(source_key: tuple[bytes, ...], data: np.ndarray, affine: np.ndarray) -> Path | None:
    """Store a smoothed volume (values must be integers 0..255); None when it cannot be written."""
    from touchframe.atomic import atomic_write

    voxels = np.ascontiguousarray(data).astype(np.uint8)
    if not np.array_equal(voxels, data):
        raise ValueError("voxel_cache holds integer values 0..255 only")
    header = _HEADER.pack(MAGIC, *voxels.shape, *np.asarray(affine, np.float64).ravel().tolist())
    folder = cache_dir()
    try:
        folder.mkdir(parents=True, exist_ok=True)
        return atomic_write(folder / f"{voxel_key(source_key)}.vox", header + voxels.tobytes())
    except OSError:
        return None
