"""The stride trade: ms per extraction and distance to the true surface at grid stride 1, 2, 3, 4.

``bench_isosurface()`` runs the four GPU passes (``extract.Extractor.run``, bypassing the
cache) on the sample's brain mask and on a 128^3 sphere, ``repeats`` times after one warm-up
(llvmpipe compiles a shader variant at its first draw), and gives one row per (volume,
stride): median ms of the whole extraction and of each pass, triangles, bytes, the volume
upload (``upload_ms``: paid again by every re-extraction, since extraction drops the texture),
and the error:

- sphere (a signed distance field, iso 0): distance of every vertex to the analytic sphere, mm;
- brain mask (no analytic surface): distance of every vertex to the stride-1 surface, mm
  (exact point-to-triangle distance over the triangles of the 24 nearest stride-1 vertices;
  needs SciPy's KD-tree, ``None`` without it), and the area against stride 1, which shows
  what coarse grids lose (thin parts, folds).

When scikit-image is importable, its CPU marching cubes on the same data (``step_size`` =
stride) is timed in the same run, for scale. ``format_table`` prints the rows.
"""

from __future__ import annotations

import statistics
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from renderers.isosurface.extract import IsoVolume
from renderers.isosurface.reference import triangle_areas


@dataclass(frozen=True)
class BenchCase:
    name: str
    data: np.ndarray
    affine: np.ndarray
    iso: float
    distance: Callable[[np.ndarray], np.ndarray] | None = None
    """Distance (mm) of world points to the true surface, when one is known."""


def sphere_case(n: int = 128, radius: float = 50.0) -> BenchCase:
    """A signed distance field of a sphere, centre off the grid's symmetry (no ties)."""
    centre = np.array([(n - 1) / 2 + 0.31, (n - 1) / 2 - 0.17, (n - 1) / 2 + 0.07])
    grid = np.indices((n, n, n), dtype=np.float64)
    r = np.sqrt(sum((grid[i] - centre[i]) ** 2 for i in range(3)))
    data = (radius - r).astype(np.float32)
    return BenchCase(f"sphere{n}", data, np.eye(4), 0.0,
                     lambda p: np.abs(np.linalg.norm(p - centre, axis=1) - radius))


def brain_case() -> BenchCase:
    """The embedded sample's brain mask (197 x 233 x 189, 1 mm), iso 0.5."""
    from touchframe.data.scene_file import sample_path
    from touchframe.data.volumes import Volume

    vol = Volume.from_path(sample_path().parent / "brain_mask.nii.gz")
    return BenchCase("brain_mask", vol.data, vol.affine, 0.5)


def bench_isosurface(ctx: Any = None, cases: list[BenchCase] | None = None,
                     strides: tuple[int, ...] = (1, 2, 3, 4), repeats: int = 5) -> list[dict[str, Any]]:
    """One dict per (case, stride); see the module docstring. ``ctx``: a moderngl context
    (a standalone EGL one is made and released when None)."""
    own = ctx is None
    if own:
        from renderers.gl import create_context

        ctx = create_context()
    try:
        cases = cases if cases is not None else [brain_case(), sphere_case()]
        rows = []
        for case in cases:
            volume = IsoVolume(ctx, case.data, case.affine, keep_texture=True)  # one upload per case
            fine: np.ndarray | None = None
            fine_area = None
            for stride in sorted(strides):
                runs = []
                mesh = None
                for i in range(repeats + 1):
                    if mesh is not None:
                        mesh.release()
                    mesh = volume.extract_uncached(case.iso, stride)
                    if i:  # the first run compiles (llvmpipe JITs a variant at its first draw)
                        runs.append(mesh.timings)
                vertices, _ = mesh.read_back()
                area = float(triangle_areas(vertices).sum())
                if stride == min(strides):
                    fine, fine_area = vertices, area
                row: dict[str, Any] = {
                    "volume": case.name, "shape": "x".join(map(str, case.data.shape)),
                    "texel": volume.fmt.name, "stride": stride, "triangles": mesh.triangle_count,
                    "bytes": mesh.nbytes, "active_cells": mesh.active_cells,
                    "ms_median": statistics.median(sum(r.values()) for r in runs),
                    "passes": {k: statistics.median(r[k] for r in runs) for k in runs[0]},
                    "area_mm2": area, "area_vs_finest": area / fine_area if fine_area else None,
                    "upload_ms": _upload_ms(volume, repeats),
                }
                row.update(_errors(case, vertices, fine, stride == min(strides)))
                row["skimage_ms"] = _skimage_ms(case, stride, repeats)
                mesh.release()
                rows.append(row)
            volume.release()
        return rows
    finally:
        if own:
            ctx.release()


def _upload_ms(volume: IsoVolume, repeats: int) -> float:
    """Median wall ms of uploading the volume texture (what a re-extraction pays on top of the
    passes now that textures are dropped after each extraction)."""
    times = []
    for _ in range(max(1, min(repeats, 3))):
        volume.drop_texture()
        volume.upload()
        times.append(float(volume.upload_ms or 0.0))
    return statistics.median(times)


def _errors(case: BenchCase, vertices: np.ndarray, fine: np.ndarray | None, finest: bool) -> dict[str, Any]:
    if case.distance is not None:
        d = case.distance(vertices)
        return {"error": "to the analytic surface", "error_mean_mm": float(d.mean()),
                "error_max_mm": float(d.max())}
    if finest or fine is None:
        return {"error": "reference (finest stride)", "error_mean_mm": 0.0, "error_max_mm": 0.0}
    try:
        from scipy.spatial import cKDTree
    except ImportError:
        return {"error": "needs scipy", "error_mean_mm": None, "error_max_mm": None}
    d = distance_to_soup(vertices, fine, cKDTree(fine))
    return {"error": "to the finest mesh", "error_mean_mm": float(d.mean()), "error_max_mm": float(d.max())}


def distance_to_soup(points: np.ndarray, soup: np.ndarray, tree: Any, k: int = 24) -> np.ndarray:
    """Distance of each point to a triangle soup (3T, 3): the nearest of the triangles that own
    the ``k`` soup vertices nearest to it (vertex ``i`` belongs to triangle ``i // 3``)."""
    out = np.empty(len(points))
    triangles = soup.reshape(-1, 3, 3)
    for start in range(0, len(points), 16384):  # chunks: (M, k, 3, 3) stays a few MB
        chunk = points[start:start + 16384]
        _, idx = tree.query(chunk, k=min(k, len(soup)))
        tri = triangles[np.asarray(idx).reshape(len(chunk), -1) // 3]
        p = np.broadcast_to(chunk[:, None, :], (*tri.shape[:2], 3))
        out[start:start + len(chunk)] = point_triangle_distance(
            p, tri[..., 0, :], tri[..., 1, :], tri[..., 2, :]).min(axis=1)
    return out


def point_triangle_distance(p: np.ndarray, a: np.ndarray, b: np.ndarray, c: np.ndarray) -> np.ndarray:
    """Exact distance from points to triangles (broadcast over leading axes): the plane when
    the projection falls inside, else the nearest edge."""
    n = np.cross(b - a, c - a)
    n_len = np.linalg.norm(n, axis=-1)
    safe = np.where(n_len > 0, n_len, 1.0)[..., None]
    unit = n / safe
    height = np.einsum("...i,...i->...", p - a, unit)
    q = p - height[..., None] * unit
    inside = n_len > 0
    for u, v in ((a, b), (b, c), (c, a)):
        inside &= np.einsum("...i,...i->...", np.cross(v - u, q - u), n) >= 0
    best = np.where(inside, np.abs(height), np.inf)
    for u, v in ((a, b), (b, c), (c, a)):
        e = v - u
        along = np.einsum("...i,...i->...", p - u, e)
        t = np.clip(along / np.maximum(np.einsum("...i,...i->...", e, e), 1e-30), 0.0, 1.0)
        best = np.minimum(best, np.linalg.norm(p - (u + t[..., None] * e), axis=-1))
    return best


def _skimage_ms(case: BenchCase, stride: int, repeats: int) -> float | None:
    try:
        from skimage.measure import marching_cubes
    except ImportError:
        return None
    times = []
    for _ in range(max(1, min(repeats, 3))):
        start = time.perf_counter()
        marching_cubes(case.data, case.iso, step_size=stride)
        times.append(1e3 * (time.perf_counter() - start))
    return statistics.median(times)


def format_table(rows: list[dict[str, Any]]) -> str:
    """The trade table: one line per (volume, stride)."""
    head = (f"{'volume':<12} {'stride':>6} {'triangles':>10} {'MB':>7} {'ms':>8} "
            f"{'count/compact/bounds/extract ms':>32} {'err mean':>9} {'err max':>8} {'area':>6} "
            f"{'skimage ms':>10} {'upload ms':>9}")
    lines = [head]
    for r in rows:
        p = r["passes"]
        passes = "/".join(f"{p[k]:.1f}" for k in ("count", "compact", "bounds", "extract") if k in p)
        mean = "-" if r["error_mean_mm"] is None else f"{r['error_mean_mm']:.3f}"
        worst = "-" if r["error_max_mm"] is None else f"{r['error_max_mm']:.3f}"
        area = "-" if r["area_vs_finest"] is None else f"{r['area_vs_finest']:.3f}"
        sk = "-" if r["skimage_ms"] is None else f"{r['skimage_ms']:.1f}"
        up = "-" if r.get("upload_ms") is None else f"{r['upload_ms']:.1f}"
        lines.append(f"{r['volume']:<12} {r['stride']:>6} {r['triangles']:>10} {r['bytes'] / 1e6:>7.2f} "
                     f"{r['ms_median']:>8.1f} {passes:>32} {mean:>9} {worst:>8} {area:>6} {sk:>10} {up:>9}")
    return "\n".join(lines)


if __name__ == "__main__":
    print(format_table(bench_isosurface()))
