"""Synthetic whole-brain-like tractograms for benchmarks and tests.

Why synthetic: the embedded sample has 750 streamlines; the selection goals are stated at
10^5-10^6, and no such tractogram can be committed. What matters for the index is the
spatial statistics, which these curves copy from real whole-brain tractography: smooth
curves of 50-150 points at ~1 mm steps that fill a brain-sized volume densely, so a 20 mm
box meets tens of thousands of segments.

How: a random walk with momentum, run for all streamlines at once (a loop over the ≤150
steps, vectorized across streamlines), inside an ellipsoid that fits the MNI box
(x −90…90, y −126…90, z −72…108); a step that would leave it is reflected off the wall.
Deterministic per seed, and independent of the chunk size used to bound memory (each block
of ``_BLOCK`` streamlines has its own spawned random stream).
"""

from __future__ import annotations

from collections.abc import Iterator

import numpy as np

from touchframe.fibers.tractogram import Tractogram

MNI_BOUNDS = ((-90.0, 90.0), (-126.0, 90.0), (-72.0, 108.0))
_BLOCK = 65_536


def _ellipsoid(bounds: tuple[tuple[float, float], ...]) -> tuple[np.ndarray, np.ndarray]:
    lo = np.array([b[0] for b in bounds])
    hi = np.array([b[1] for b in bounds])
    return 0.5 * (lo + hi), 0.47 * (hi - lo)


def _block(rng: np.random.Generator, n: int, min_points: int, max_points: int, step_mm: float,
           bend: float, bounds: tuple[tuple[float, float], ...]) -> tuple[np.ndarray, np.ndarray]:
    centre, radii = _ellipsoid(bounds)
    lengths = rng.integers(min_points, max_points + 1, size=n)
    # seeds uniformly inside the ellipsoid (rejection-free: direction × r^(1/3))
    u = rng.normal(size=(n, 3))
    u /= np.linalg.norm(u, axis=1, keepdims=True)
    p = centre + radii * u * rng.random((n, 1)) ** (1.0 / 3.0)
    d = rng.normal(size=(n, 3))
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    out = np.empty((n, max_points, 3), dtype=np.float32)
    out[:, 0] = p
    for k in range(1, max_points):
        d += bend * rng.normal(size=(n, 3))
        d /= np.linalg.norm(d, axis=1, keepdims=True)
        q = p + step_mm * d
        e = (q - centre) / radii
        outside = np.einsum("ij,ij->i", e, e) > 1.0
        if outside.any():
            normal = e[outside] / radii
            normal /= np.linalg.norm(normal, axis=1, keepdims=True)
            do = d[outside]
            do -= 2.0 * np.einsum("ij,ij->i", do, normal)[:, None] * normal
            d[outside] = do
            q[outside] = p[outside] + step_mm * do
        p = q
        out[:, k] = p
    lo = np.array([b[0] for b in bounds], dtype=np.float32)
    hi = np.array([b[1] for b in bounds], dtype=np.float32)
    np.clip(out, lo, hi, out=out)
    keep = np.arange(max_points) < lengths[:, None]
    return out[keep], lengths


def synthetic_tractogram(n_streamlines: int, seed: int = 0, min_points: int = 50,
                         max_points: int = 150, step_mm: float = 1.0, bend: float = 0.12,
                         bounds: tuple[tuple[float, float], ...] = MNI_BOUNDS) -> Tractogram:
    """``n_streamlines`` smooth curves of ``min_points``-``max_points`` points, ``step_mm`` apart.

    ``bend`` is the per-step direction noise (radians, roughly): 0.12 gives curves that turn
    through ~90° over 100 mm, like long association and projection tracts.
    """
    parts, lengths = [], []
    for pts, lens in synthetic_blocks(n_streamlines, seed, min_points, max_points, step_mm, bend,
                                      bounds):
        parts.append(pts)
        lengths.append(lens)
    if not parts:
        return Tractogram(np.zeros((0, 3), np.float32), np.zeros(1, np.int64))
    lens = np.concatenate(lengths)
    return Tractogram(np.concatenate(parts), np.concatenate(([0], np.cumsum(lens))))


def synthetic_blocks(n_streamlines: int, seed: int = 0, min_points: int = 50,
                     max_points: int = 150, step_mm: float = 1.0, bend: float = 0.12,
                     bounds: tuple[tuple[float, float], ...] = MNI_BOUNDS
                     ) -> Iterator[tuple[np.ndarray, np.ndarray]]:
    """``synthetic_tractogram``'s streamlines as (points, lengths) blocks of ``_BLOCK``, the same
    curves: a tractogram bigger than memory can be written to a file block by block."""
    if n_streamlines < 0:
        raise ValueError(f"n_streamlines must be >= 0, got {n_streamlines}")
    if not 1 <= min_points <= max_points:
        raise ValueError(f"need 1 <= min_points <= max_points, got {min_points}, {max_points}")
    n_blocks = -(-n_streamlines // _BLOCK)
    seqs = np.random.SeedSequence(seed).spawn(max(n_blocks, 1))
    for b in range(n_blocks):
        n = min(_BLOCK, n_streamlines - b * _BLOCK)
        yield _block(np.random.default_rng(seqs[b]), n, min_points, max_points, step_mm, bend,
                     bounds)


def decimate(tractogram: Tractogram, every: int) -> Tractogram:
    """The same curves with every ``every``-th point (and the last): k mm steps from 1 mm ones.

    Used to measure what vertex-only selection misses at coarser step sizes on the same
    underlying curves.
    """
    if every < 1:
        raise ValueError(f"every must be >= 1, got {every}")
    offsets = tractogram.offsets
    lengths = np.diff(offsets)
    local = np.arange(tractogram.n_points) - np.repeat(offsets[:-1], lengths)
    last = np.zeros(tractogram.n_points, dtype=bool)
    last[offsets[1:] - 1] = True
    keep = (local % every == 0) | last
    new_lengths = np.add.reduceat(keep, offsets[:-1]) if lengths.size else lengths
    return Tractogram(tractogram.points[keep], np.concatenate(([0], np.cumsum(new_lengths))))
