"""Extracted iso-surface meshes on disk, so a second launch starts from them.

Where: ``meshes/`` under the project's one cache root (``touchframe.cache_dir``:
``$TOUCHFRAME_CACHE_DIR``, else ``$XDG_CACHE_HOME/touchframe``, else the platform default).
Tests point the variable at a temporary folder.

Key: a BLAKE2 digest of what decides the mesh: the voxel array's content (the same digest as
``extract.volume_key``: a label mask's content is its label set, a re-saved file with the same
voxels shares the entry), its shape and dtype, the affine, the iso-value as float32, the stride
and ``cpu.VERSION``; for a ``SourcedVolumeSurface`` (a scene's label mask or volume file) its
``source_key`` (the file's bytes, labels, smoothing, crop) stands for the voxel digest, so a
cached start finds its meshes before any voxel is read.
One file per mesh: a 32-byte header (magic, version, vertex count, bounds)
then the vbo bytes as drawn (``MESH_LAYOUT``, 16 B a vertex); written to a temporary name in
the same folder and renamed (``touchframe.atomic``), so a crash or a second process never
leaves a half mesh under a key. A file that does not parse is ignored (and overwritten).
"""

from __future__ import annotations

import hashlib
import struct
from pathlib import Path

import numpy as np

from renderers.mesh_normal import VERTEX_BYTES
from touchframe import cache_dir as cache_root

ENV = cache_root.ENV
MAGIC = b"TFMESH01"
_HEADER = struct.Struct("<8sQ6f")  # magic, vertex count, lo xyz, hi xyz (float32)


def cache_dir() -> Path:
    """The folder meshes are kept in (not created here)."""
    return cache_root.cache_dir("meshes")


def mesh_key(volume_digest: tuple[bytes, ...], iso: float, stride: int, version: int) -> str:
    """Hex key of one mesh (``volume_digest``: ``extract.volume_key`` of the voxel array)."""
    h = hashlib.blake2b(digest_size=20)
    for part in volume_digest:
        h.update(len(part).to_bytes(4, "little"))
        h.update(part)
    h.update(np.float32(iso).tobytes())
    h.update(struct.pack("<ii", int(stride), int(version)))
    return h.hexdigest()


def read(key: str) -> tuple[bytes, int, tuple[np.ndarray, np.ndarray]] | None:
    """(vbo bytes, vertex count, bounds) of a cached mesh, or None (absent or unreadable)."""
    path = cache_dir() / f"{key}.mesh"
    try:
        blob = path.read_bytes()
    except OSError:
        return None
    if len(blob) < _HEADER.size:
        return None
    magic, count, *box = _HEADER.unpack_from(blob)
    data = blob[_HEADER.size:]
    if magic != MAGIC or len(data) != count * VERTEX_BYTES:
        return None
    bounds = (np.array(box[:3], np.float64), np.array(box[3:], np.float64))
    return data, int(count), bounds


def write(key: str, data: bytes, count: int, bounds: tuple[np.ndarray, np.ndarray]) -> Path | None:
    """Store a mesh; None when the folder cannot be written (a cache is never an error)."""
    from touchframe.atomic import atomic_write

    folder = cache_dir()
    header = _HEADER.pack(MAGIC, int(count), *np.asarray(bounds[0], np.float32).tolist(),
                          *np.asarray(bounds[1], np.float32).tolist())
    try:
        folder.mkdir(parents=True, exist_ok=True)
        return atomic_write(folder / f"{key}.mesh", header + data)
    except OSError:
        return None
