"""The anatomy's tone mapping (``renderers.illustrative.slices.AnatomyTone``): intensity window
and gamma vs how faithfully the stipples on a cut follow a real T1, and what they cost.

The scene is what ``touchframe render T1.nii.gz`` draws of the sample's MNI T1 alone (context:
the T1 at Otsu's threshold, no gray matter; the anatomy stippled): its axial cut through the
centre, seen face-on (the planes at the grid's low x, y corner, so the whole slice is paper).
The slice is split into ``CELL_MM`` squares lying wholly inside the head; per cell, the mean T1
intensity (the voxels of the slice) and the ink (share of the cell's pixels the stipple target
inks: dots on paper). Per (window, gamma):

- ``spearman``: the rank correlation of ink with intensity over the cells (1: the order of
  brightness is the order of ink everywhere; clipping at a narrow window ties whole ranges of
  tissue at no ink or full ink, a window reaching the outliers leaves the tissue a narrow range
  of density that the dots' counting noise scrambles);
- ``wm_gm``: ink in white-matter cells over ink in gray-matter cells (the sample's tissue
  maps, > 0.5): how well the two main tissues are told apart on paper;
- ``dots``: the dots drawn; ``stipple_ms``: the stipple pass (walk, upload, draw; finish-fenced,
  ``touchframe.commands.bench.clocks``); ``window_ms``: the tone window's percentiles (CPU,
  once per scene and window).
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np

CELL_MM = 12.0
"""Cells of the cut a side: at 480 px for a 200 mm grid, ~30 px and some 40 dots at full tone."""
WINDOWS = ((0.0, 100.0), (2.0, 98.0), (10.0, 90.0))
"""(low, high) percentiles inside the head."""
GAMMAS = (0.5, 1.0, 1.5, 2.0)


def _sample_volumes() -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(T1, gray-matter map, white-matter map, affine) of the embedded sample, float32."""
    from touchframe.data.from_toml import sample_path
    from touchframe.data.volumes import Volume

    folder = sample_path().parent
    vols = [Volume.from_path(folder / f"mni_icbm152_{n}_tal_nlin_sym_09a.nii.gz") for n in ("t1", "gm", "wm")]
    return vols[0].data, vols[1].data, vols[2].data, np.asarray(vols[0].affine, np.float64)


def trade_rows(gl: Any, size: tuple[int, int] = (480, 480),
               windows: tuple[tuple[float, float], ...] = WINDOWS, gammas: tuple[float, ...] = GAMMAS,
               runs: int = 3) -> list[dict[str, Any]]:
    """One row per (window, gamma), measured on ``gl`` at ``size`` render px (see the module)."""
    from scipy.stats import spearmanr

    from renderers.base import AnatomyMap, FrameState, RenderScene, VolumeSurface
    from renderers.frame import OffscreenFrame
    from renderers.illustrative import IllustrativeRenderer
    from renderers.illustrative.slices import AnatomyTone, tone_window
    from renderers.view import View
    from touchframe.camera import Camera, Projection
    from touchframe.commands.bench.clocks import pass_medians
    from touchframe.data.iso import otsu_threshold
    from touchframe.scene import Bounds

    t1, gm, wm, affine = _sample_volumes()
    iso = float(otsu_threshold(t1))
    head = VolumeSurface("t1", t1, affine, iso, stride=2)
    anatomy = AnatomyMap("t1", t1, affine)
    n = np.array(t1.shape)
    lo = affine[:3, 3]
    hi = lo + (n - 1) * np.diag(affine)[:3]
    k = int(n[2] // 2)
    z = float(lo[2] + k * affine[2, 2])
    bounds = Bounds(tuple((float(a), float(b)) for a, b in zip(lo, hi, strict=True)))  # type: ignore[arg-type]
    scene = RenderScene(bounds, (head,), anatomy=anatomy)
    state = FrameState(planes=(float(lo[0]), float(lo[1]), z))
    projection = Projection(Camera(), bounds.center, bounds.radius, size[0] / size[1], 30.0)
    view = View.from_projection(projection, *size, state=state)
    cells = _cells(t1[:, :, k], gm[:, :, k], wm[:, :, k], t1[:, :, k] >= iso, affine, view, z)
    renderer = IllustrativeRenderer()
    renderer.prepare(gl, scene)
    frame = OffscreenFrame(gl)
    rows = []
    try:
        for low, high in windows:
            t0 = time.perf_counter()
            tone_window(anatomy, head, AnatomyTone(low, high))
            window_ms = 1000.0 * (time.perf_counter() - t0)
            for gamma in gammas:
                renderer.anatomy_tone = AnatomyTone(low, high, gamma)
                frame.render(renderer, projection, size, 1, state=state)
                target = gl.targets.get("stipple").read()
                ink = np.frombuffer(target, np.uint8).reshape(size[1], size[0])[::-1] > 127
                per_cell = np.array([float(ink[y0:y1, x0:x1].mean()) for x0, x1, y0, y1 in cells["px"]])
                rho = float(spearmanr(cells["t1"], per_cell).statistic) if per_cell.any() else float("nan")
                wm_ink, gm_ink = per_cell[cells["wm"]].mean(), per_cell[cells["gm"]].mean()
                fbo = gl.targets.framebuffer(renderer.output_targets)
                timed = pass_medians(gl.ctx, renderer, lambda f=fbo: renderer.render(view, f), runs)
                rows.append({"setting": f"p{low:g}-{high:g} g{gamma:g}", "low_pct": low, "high_pct": high,
                             "gamma": gamma, "spearman": round(rho, 4),
                             "wm_gm": round(float(wm_ink / gm_ink), 3) if gm_ink > 0 else None,
                             "dots": renderer.slice_layer.count if renderer.slice_layer else 0,
                             "stipple_ms": round(timed["stipple"], 3), "window_ms": round(window_ms, 2),
                             "cells": len(per_cell)})
    finally:
        frame.release()
        renderer.release()
        gl.targets.release()
    return rows


def _cells(t1: np.ndarray, gm: np.ndarray, wm: np.ndarray, inside: np.ndarray, affine: np.ndarray, view: Any,
           z: float) -> dict[str, Any]:
    """The ``CELL_MM`` squares of the axial slice wholly inside the head: their pixel boxes in
    ``view`` (x0, x1, y0, y1), mean T1, and whether white or gray matter fills most of them."""
    step = float(affine[0, 0])
    per = max(1, round(CELL_MM / step))
    boxes, means, white, gray = [], [], [], []
    for i in range(0, t1.shape[0] - per, per):
        for j in range(0, t1.shape[1] - per, per):
            if not inside[i:i + per, j:j + per].all():
                continue
            corners = np.array([[i - 0.5, j - 0.5], [i + per - 0.5, j + per - 0.5]]) * step + affine[:2, 3]
            px = view.world_to_pixel(np.column_stack([corners, [z, z]]))
            x0, x1 = sorted(px[:, 0])
            y0, y1 = sorted(px[:, 1])
            box = (int(np.ceil(x0)), int(np.floor(x1)), int(np.ceil(y0)), int(np.floor(y1)))
            if box[1] - box[0] < 3 or box[3] - box[2] < 3 or box[0] < 0 or box[2] < 0 \
                    or box[1] > view.width or box[3] > view.height:
                continue
            boxes.append(box)
            means.append(float(t1[i:i + per, j:j + per].mean()))
            white.append(float((wm[i:i + per, j:j + per] > 0.5).mean()) > 0.5)
            gray.append(float((gm[i:i + per, j:j + per] > 0.5).mean()) > 0.5)
    return {"px": boxes, "t1": np.array(means), "wm": np.array(white, bool), "gm": np.array(gray, bool)}
