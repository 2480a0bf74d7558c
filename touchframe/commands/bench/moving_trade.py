"""What a moving frame leaves out (``renderers.illustrative.MovingStyle``) against what it costs
in the picture.

The frame is the explorer's while a hand moves: the embedded sample, cut by the three planes
through its centre (so the stipples show), its fibers, ``FrameState.moving`` (the simplified
fibers), the coarse iso-surfaces (``PREVIEW_STRIDE``), at the window's moving size. Each row
draws it with one setting and compares it with the same frame drawn with the still frame's
styles (the reference: what the still frame adds is exactly what the knob leaves out):

- ``mae``: mean |image - reference| in 8-bit levels over all pixels;
- ``ink_iou``: ink pixels (< 128) in both over ink in either (1: the same strokes and dots);
- ``ms``: the frame's passes, each timed between ``ctx.finish()`` fences
  (``touchframe.commands.bench.clocks.PassClock``), median per pass, summed; ``ssao_ms``,
  ``stipple_ms``, ``fibers_ms``: the passes the knobs change. The rounds go over every setting in
  turn, so a machine that slows down mid-run slows all rows alike.
"""

from __future__ import annotations

from dataclasses import replace
from typing import Any

import numpy as np

STILL: dict[str, Any] = {"ssao_samples": None, "stipple_density": 1.0, "halo_px": None}
"""``MovingStyle`` fields that leave nothing out: the still frame's styles, the reference."""

SETTINGS: tuple[tuple[str, dict[str, Any]], ...] = (
    ("still styles", {}),
    ("ssao 8", {"ssao_samples": 8}),
    ("ssao 4", {"ssao_samples": 4}),
    ("stipples x0.5", {"stipple_density": 0.5}),
    ("no stipples", {"stipple_density": 0.0}),
    ("no halos", {"halo_px": 0.0}),
)
"""(row name, ``MovingStyle`` fields over ``STILL``): one knob at a time; ``trade_rows`` adds the
default's row."""

KNOB_PASSES = {"ssao_samples": "ssao", "stipple_density": "stipple", "halo_px": "fibers"}
"""``MovingStyle`` field -> the one pass it changes (samples, dots, halo strips): its own ms says
what the knob saves (the frame's sum carries every other pass's noise too)."""


def compare(image: np.ndarray, reference: np.ndarray) -> dict[str, float]:
    """``mae`` and ``ink_iou`` of two (H, W, 3) uint8 images (see the module)."""
    mae = float(np.abs(image.astype(np.int16) - reference.astype(np.int16)).mean())
    ink, ref = image.min(axis=-1) < 128, reference.min(axis=-1) < 128
    either = int((ink | ref).sum())
    return {"mae": round(mae, 3), "ink_iou": round(float((ink & ref).sum()) / either, 4) if either else 1.0}


def trade_rows(gl: Any, size: tuple[int, int], runs: int, default: Any) -> list[dict[str, Any]]:
    """One row per setting of ``SETTINGS`` and one for ``default`` (a ``MovingStyle``)."""
    from renderers.base import FrameState
    from renderers.frame import OffscreenFrame
    from renderers.illustrative import IllustrativeRenderer, MovingStyle
    from touchframe.commands.bench.clocks import PassClock
    from touchframe.commands.bench.render_trades import sample_scene
    from touchframe.commands.explorer.frames import PREVIEW_STRIDE

    scene, projection = sample_scene(PREVIEW_STRIDE)  # the coarse meshes a gesture draws
    projection = replace(projection, aspect=size[0] / size[1])
    state = FrameState(planes=tuple(float(c) for c in scene.bounds.center), moving=True)  # type: ignore[arg-type]
    renderer = IllustrativeRenderer()
    renderer.prepare(gl, scene)
    frame = OffscreenFrame(gl)
    settings = [*SETTINGS, ("default", {f: getattr(default, f) for f in MovingStyle.__dataclass_fields__})]
    images: list[np.ndarray] = []
    clocks = [PassClock(gl.ctx) for _ in settings]

    def draw(fields: dict[str, Any]) -> np.ndarray:
        renderer.moving = MovingStyle(**{**STILL, **fields})
        return frame.render(renderer, projection, size, 1, state=state, overlays=False)

    try:
        for _name, fields in settings:  # each variant's shaders compiled before any clock runs
            images.append(draw(fields))
        for _ in range(runs):  # rounds over every setting: a drift of the machine hits them all alike
            for clock, (_name, fields) in zip(clocks, settings, strict=True):
                renderer.observer = clock
                clock.new_frame()
                draw(fields)
        rows = []
        for (name, _), image, clock in zip(settings, images, clocks, strict=True):
            passes = clock.medians(skip=0)
            rows.append({"setting": name, "ms": round(sum(passes.values()), 2),
                         **{f"{p}_ms": round(passes.get(p, 0.0), 2) for p in KNOB_PASSES.values()},
                         **compare(image, images[0])})
    finally:
        frame.release()
        renderer.release()
        gl.targets.release()
    return rows
