"""The G-buffer on the CPU: the numpy twins of ``gbuffer_pack.glsl`` and ``gbuffer_world.glsl``.

Why one texel: with two targets (view depth, normal and id) every neighbour the hatching
visits and every SSAO sample would cost two fetches; one RG32UI (``gb_texel``, 8 B per render
pixel) costs one. Layout (``gbuffer_pack.glsl``):
r = the view depth's float32 bits (mm; 0 background; ``position_bits=16``: rounded to float16 first),
g = octahedral x in bits 0..11 and y in bits 12..23 (0..4095 for -1..1), the object id as a
signed byte in bits 24..31 (0 background, 1.. surfaces, -1..-3 the slice faces). An integer
target because a float one need not keep every bit pattern.

Why no positions: an RGBA32F position target would be 16 B more per render pixel (over 100 MB
for a print at 2x supersampling); the depth and the pixel give the position back
(``world_positions``). Tests, the AO reference and the trade tables read the G-buffer through
this module only, so each layout lives in two places: here and its shader include.
"""

from __future__ import annotations

from typing import Any

import numpy as np

OCT_STEPS = 4095
"""12 bits per octahedral coordinate."""


def _octahedral(n: np.ndarray) -> np.ndarray:
    n = n / np.maximum(np.abs(n).sum(axis=-1, keepdims=True), 1e-300)
    e = n[..., :2].copy()
    sign = np.where(e >= 0.0, 1.0, -1.0)
    folded = (1.0 - np.abs(e[..., ::-1])) * sign
    return np.where(n[..., 2:3] < 0.0, folded, e)


def pack_normals(normals: np.ndarray, ids: np.ndarray) -> np.ndarray:
    """(..., 3) unit normals and (...) integer ids -> (...) uint32 g words, as the shader writes."""
    q = np.rint(np.clip(_octahedral(np.asarray(normals, np.float64)) * 0.5 + 0.5, 0.0, 1.0)
                * OCT_STEPS).astype(np.int64)
    code = np.asarray(ids, np.int64) & 255
    return (q[..., 0] | (q[..., 1] << 12) | (code << 24)).astype(np.uint32)


def unpack_normals(words: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(...) uint32 g words -> ((..., 3) unit normals float64, (...) ids int64)."""
    g = np.asarray(words, np.int64)
    e = np.stack([g & OCT_STEPS, (g >> 12) & OCT_STEPS], axis=-1) * (2.0 / OCT_STEPS) - 1.0
    z = 1.0 - np.abs(e).sum(axis=-1)
    fold = np.maximum(-z, 0.0)[..., None]
    xy = e + np.where(e >= 0.0, -fold, fold)
    n = np.concatenate([xy, z[..., None]], axis=-1)
    n /= np.linalg.norm(n, axis=-1, keepdims=True)
    ids = (g >> 24) & 255
    return n, np.where(ids > 127, ids - 256, ids)


def read_texels(gl: Any, width: int, height: int) -> np.ndarray:
    """The G-buffer of the last frame as (h, w, 2) uint32 texels (r: depth bits, g: normal + id),
    rows in GL order (bottom first)."""
    raw = np.frombuffer(gl.targets.get("gb_texel").read(alignment=1), np.uint32)
    return raw.reshape(height, width, 2)


SSAO_DOT = 255
"""The ``ao`` byte of a stipple dot (``stipple_surface.glsl``): a surface's AO is stored at most 254."""


def read_ao(gl: Any, width: int, height: int) -> tuple[np.ndarray, np.ndarray]:
    """The ``ao`` target of the last frame as ((h, w) AO in 0..1, (h, w) stipple dots), rows in
    GL order (bottom first). A dot pixel carries no AO of its own: it gets its nearest non-dot
    pixel's, so the AO reads as the SSAO pass computed it around the dots."""
    raw = np.frombuffer(gl.targets.get("ao").read(alignment=1), np.uint8).reshape(height, width)
    dots = raw == SSAO_DOT
    # grow the known AO into the dots, a ring a step; a border of unknowns that is never filled
    # keeps np.roll from wrapping one image edge into the other
    ao, unknown = np.pad(raw.astype(np.float64), 1), np.pad(dots, 1, constant_values=True)
    inside = np.pad(np.ones_like(dots), 1, constant_values=False)
    while (unknown & inside).any() and not unknown[inside].all():
        for axis, step in ((0, 1), (0, -1), (1, 1), (1, -1)):
            src, known = np.roll(ao, step, axis), ~np.roll(unknown, step, axis)
            take = unknown & known & inside
            ao[take] = src[take]
            unknown &= ~take
    return ao[1:-1, 1:-1] / 255.0, dots


def read_normals(gl: Any, width: int, height: int) -> tuple[np.ndarray, np.ndarray]:
    """The G-buffer's ((h, w, 3) view normals, (h, w) object ids) of the last frame, rows in GL
    order (bottom first)."""
    return unpack_normals(read_texels(gl, width, height)[..., 1])


# -- positions: the G-buffer keeps only the view depth (gbuffer_world.glsl) ----------------------


def _ray(view: Any) -> tuple[np.ndarray, np.ndarray]:
    """(scale, offset): the view-space ray at pixel centre c is (c * scale + offset, -1) for this
    view's own projection (a tile's cropped one too)."""
    p = np.asarray(view.proj_matrix, np.float64)
    if p[0, 1] or p[0, 3] or p[1, 0] or p[1, 3] or not np.array_equal(p[3], [0.0, 0.0, -1.0, 0.0]):
        raise ValueError("G-buffer positions need a perspective projection without shear")
    size = np.array([view.width, view.height], np.float64)
    diag = np.array([p[0, 0], p[1, 1]])
    return 2.0 / (size * diag), (np.array([p[0, 2], p[1, 2]]) - 1.0) / diag


def eye_minus_origin(view: Any, origin: Any) -> np.ndarray:
    """The eye in world mm minus the G-buffer origin, float64."""
    return np.linalg.inv(np.asarray(view.view_matrix, np.float64))[:3, 3] - np.asarray(origin, np.float64)


def world_uniforms(view: Any, origin: Any) -> dict[str, Any]:
    """``u_gb_ray`` and ``u_gb_eye`` of ``gbuffer_world.glsl`` (``u_view_to_world`` is the hatching's)."""
    scale, offset = _ray(view)
    return {"u_gb_ray": (*(float(x) for x in scale), *(float(x) for x in offset)),
            "u_gb_eye": tuple(float(x) for x in eye_minus_origin(view, origin))}


def origin_view_matrix(view: Any, origin: Any) -> np.ndarray:
    """The view matrix of the world shifted by -origin (what ``gbuffer.glsl``'s ``u_view`` is):
    float64 here, so the shader never subtracts two 1e5 mm numbers in float32."""
    shift = np.eye(4)
    shift[:3, 3] = np.asarray(origin, np.float64)
    return np.asarray(view.view_matrix, np.float64) @ shift


def read_depth(gl: Any, width: int, height: int) -> np.ndarray:
    """The G-buffer's view depth (h, w) in mm (0: background), GL row order, float64 (float16
    steps when the renderer ran with ``position_bits=16``: the shader rounded it so)."""
    bits = np.ascontiguousarray(read_texels(gl, width, height)[..., 0])
    return bits.view(np.float32).astype(np.float64)


def world_positions(depth: np.ndarray, view: Any, origin: Any = (0.0, 0.0, 0.0)) -> np.ndarray:
    """(h, w) view depths (GL row order) -> (h, w, 3) world mm (float64), as the shader rebuilds
    them (plus the origin back); background pixels (depth 0) get the eye."""
    h, w = depth.shape
    scale, offset = _ray(view)
    cx, cy = np.meshgrid(np.arange(w) + 0.5, np.arange(h) + 0.5)
    v = np.stack([cx * scale[0] + offset[0], cy * scale[1] + offset[1], -np.ones_like(cx)], axis=-1)
    v *= depth[..., None]
    rotation = np.asarray(view.view_matrix, np.float64)[:3, :3]
    eye = np.linalg.inv(np.asarray(view.view_matrix, np.float64))[:3, 3]
    return v @ rotation + eye        # rows: R^T v
