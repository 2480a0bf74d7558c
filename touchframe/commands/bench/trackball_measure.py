"""How close ``bench app``'s trackball previews come to the real frame, against the stale frame.

Why measured on the run's own frames: a trackball preview is the frame on screen moved by an
approximate map (``explorer.trackball``), so its worth is how much nearer the real picture it
gets than showing the old frame unmoved. Each pair of consecutive frames the run put on screen
that differ by a trackball turn only (the camera turned off the view axis, nothing else) is that
question with its answer: the older frame is what the window had, the newer one is the real
frame of the turned state. The older one moved by the map the window would draw towards that
state (``trackball.scene_map``, the same points and fit; ``trackball.warp`` moves pixels as the
window's texture does) is the preview; the older one as it is, stretched to the newer one's
size, is the stale frame. Both are compared with the real frame by ``moving_trade.compare``
(ink IoU, mean abs difference in 8-bit levels) and by ``tone_mae``: the mean abs difference of
``TONE_PX`` blocks' mean grey, where the shapes are rather than each stroke (the hatching's
strokes are laid in screen space, so no moved frame keeps them where the real one draws them).

The pairs are kept while the run goes (their images are referenced, not copied: ``MAX_PAIRS``
bounds the memory) and measured after the window has closed, so the measuring costs the run
nothing.
"""

from __future__ import annotations

import statistics
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from touchframe.commands.bench.moving_trade import compare
from touchframe.commands.explorer.preview import Affine, same_but_camera, scene_similarity
from touchframe.commands.explorer.trackball import scene_map, warp

MAX_PAIRS = 40
"""Trackball pairs kept at most (two half-size frames each, ~1 MB)."""
TONE_PX = 8
"""Block side (px) over which ``tone_mae`` averages the grey: a few hatching strokes."""


def tone_mae(image: np.ndarray, reference: np.ndarray, block: int = TONE_PX) -> float:
    """Mean abs difference (8-bit levels) of the two images' mean grey per ``block`` px square."""
    def tone(a: np.ndarray) -> np.ndarray:
        h, w = (a.shape[0] // block) * block, (a.shape[1] // block) * block
        grey = a[:h, :w].astype(np.float64).mean(axis=2)
        return grey.reshape(h // block, block, w // block, block).mean(axis=(1, 3))
    return round(float(np.abs(tone(image) - tone(reference)).mean()), 3)


def _compare(image: np.ndarray, reference: np.ndarray) -> dict[str, float]:
    return {**compare(image, reference), "tone_mae": tone_mae(image, reference)}


@dataclass
class TrackballPairs:
    """Consecutive frames on screen that differ by a trackball turn only (see the module)."""

    fov_deg: float
    pairs: list[tuple[Any, Any]] = field(default_factory=list)
    _last: Any = None

    def add(self, rendered: Any) -> None:
        """A frame went on screen (``worker.Rendered``)."""
        last, self._last = self._last, rendered
        if last is None or len(self.pairs) >= MAX_PAIRS:
            return
        a, b = last.snapshot.scene, rendered.snapshot.scene
        if a.camera != b.camera and same_but_camera(a, b) and scene_similarity(a, b, self.fov_deg) is None:
            self.pairs.append((last, rendered))

    def measure(self, points: np.ndarray | None) -> dict[str, Any]:
        """``trackball_preview_iou`` / ``_mae`` / ``_tone_mae`` (the preview against the real
        frame), ``trackball_stale_*`` (the old frame as it is), medians over the pairs."""
        preview: list[dict[str, float]] = []
        stale: list[dict[str, float]] = []
        for old, new in self.pairs:
            h, w = new.image.shape[:2]
            mapping = scene_map(old.snapshot.scene, new.snapshot.scene, self.fov_deg, points)
            if mapping is None:
                continue
            preview.append(_compare(warp(old.image, mapping.pixels(w, h), (w, h)), new.image))
            stale.append(_compare(warp(old.image, Affine().pixels(w, h), (w, h)), new.image))

        def median(rows: list[dict[str, float]], key: str) -> float | None:
            return round(statistics.median(r[key] for r in rows), 4) if rows else None

        return {"trackball_preview_iou": median(preview, "ink_iou"),
                "trackball_stale_iou": median(stale, "ink_iou"),
                "trackball_preview_mae": median(preview, "mae"),
                "trackball_stale_mae": median(stale, "mae"),
                "trackball_preview_tone_mae": median(preview, "tone_mae"),
                "trackball_stale_tone_mae": median(stale, "tone_mae"),
                "trackball_pairs": len(preview)}
