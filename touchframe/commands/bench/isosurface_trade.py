"""The stride trade: ms per extraction and distance to the true surface at grid stride 1, 2, 3, 4.

``bench_isosurface()`` runs the four GPU passes (``extract.Extractor.run``, bypassing the
cache) on ``touchframe.commands.bench.phantoms.IsoCase`` volumes (by default the sample's brain mask and a
128^3
``phantoms.sphere_case``), ``repeats`` times after one warm-up
(llvmpipe compiles a shader variant at its first draw), and gives one row per (volume,
stride): median ms of the whole extraction and of each pass, triangles, bytes, the volume
upload (``upload_ms``: paid again by every re-extraction, since extraction drops the texture),
and the error:

- sphere (a signed distance field, iso 0): distance of every vertex to the analytic sphere, mm;
- brain mask (no analytic surface): distance of every vertex to the stride-1 surface, mm
  (``touchframe.commands.bench.distances.distance_to_soup``: exact point-to-triangle distance over the
  triangles
  of the 24 nearest stride-1 vertices; needs SciPy's KD-tree, ``None`` without it), and the
  area against stride 1, which shows what coarse grids lose (thin parts, folds).

When scikit-image is importable, its CPU marching cubes on the same data (``step_size`` =
stride) is timed in the same run, for scale. ``format_table`` prints the rows (``touchframe bench
render`` shows them; ``touchframe bench tradeoffs`` reports the stride trade).
"""

from __future__ import annotations

import statistics
import time
from typing import Any

import numpy as np

from renderers.isosurface.extract import IsoVolume
from renderers.isosurface.reference import triangle_areas
from touchframe.commands.bench.distances import distance_to_soup
from touchframe.commands.bench.phantoms import IsoCase, sphere_case


def brain_case() -> IsoCase:
    """The embedded sample's brain mask (197 x 233 x 189, 1 mm), iso 0.5."""
    from touchframe.data.from_toml import sample_path
    from touchframe.data.volumes import Volume

    vol = Volume.from_path(sample_path().parent / "brain_mask.nii.gz")
    return IsoCase("brain_mask", vol.data, vol.affine, 0.5)


def bench_isosurface(ctx: Any = None, cases: list[IsoCase] | None = None,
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


def _errors(case: IsoCase, vertices: np.ndarray, fine: np.ndarray | None, finest: bool) -> dict[str, Any]:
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


def _skimage_ms(case: IsoCase, stride: int, repeats: int) -> float | None:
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
