"""Which streamlines a renderer draws, as indirect draw commands: shared by every renderer.

Why here: the shaded and the illustrative renderer both upload a tractogram once and draw the
selection of the two boxes (``FrameState.selected``) by rewriting only a small list of
``(count, 1, first, 0, 0)`` commands (one line strip per drawn streamline, ``glMultiDraw*Indirect``
layout) when the mask changes, never the points.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from renderers.base import FiberSet, RendererError

if TYPE_CHECKING:
    from renderers.view import View

INDIRECT_WORDS = 5
"""uint32 words per command: count, instances, first, base instance, padding."""


def draw_commands(offsets: np.ndarray, mask: np.ndarray | None) -> np.ndarray:
    """(k, 5) uint32 commands (count, 1, first, 0, 0): one line strip per drawn streamline."""
    index = np.arange(len(offsets) - 1) if mask is None else np.flatnonzero(mask)
    commands = np.zeros((len(index), INDIRECT_WORDS), dtype=np.uint32)
    commands[:, 0] = offsets[index + 1] - offsets[index]
    commands[:, 1] = 1
    commands[:, 2] = offsets[index]
    return commands


@dataclass
class DrawList:
    """A tractogram's indirect buffer of ``draw_commands``, rewritten only when the mask changes
    (leaving selection mode rewrites it to every streamline); ``count`` commands are valid."""

    buffer: Any = None
    count: int = 0
    mask: np.ndarray | None = None
    built: bool = False
    n_offsets: int = 0

    def update(self, ctx: Any, offsets: np.ndarray, mask: np.ndarray | None) -> None:
        same = (mask is None and self.mask is None) or (
            mask is not None and self.mask is not None and np.array_equal(mask, self.mask))
        if self.built and same and len(offsets) == self.n_offsets:
            return
        self.n_offsets = len(offsets)  # a prefix of a display order draws other streamlines
        data = draw_commands(offsets, mask).tobytes()
        self.count = len(data) // (4 * INDIRECT_WORDS)
        size = max(len(data), 4 * INDIRECT_WORDS)  # GL refuses an empty buffer
        if self.buffer is None or self.buffer.size != size:
            if self.buffer is not None:
                self.buffer.release()
            self.buffer = ctx.buffer(reserve=size)
        if data:
            self.buffer.write(data)
        self.mask = None if mask is None else mask.copy()
        self.built = True

    def release(self) -> None:
        if self.buffer is not None:
            self.buffer.release()
        self.buffer, self.count, self.mask, self.built, self.n_offsets = None, 0, None, False, 0


def selection_mask(view: View, fiber_set: FiberSet) -> np.ndarray | None:
    """The streamlines to draw: None (all), or a bool mask in selection mode. A set the
    selection does not name is drawn whole (the filter said nothing about it)."""
    state = view.state
    if not state.selection_mode or state.selected is None or fiber_set.name not in state.selected:
        return None
    mask = np.asarray(state.selected[fiber_set.name], dtype=bool).reshape(-1)
    n = fiber_set.tractogram.n_streamlines
    if mask.size != n:
        raise RendererError(f"selection mask for fiber set {fiber_set.name!r} has {mask.size} "
                            f"entries, the set has {n} streamlines")
    return mask
