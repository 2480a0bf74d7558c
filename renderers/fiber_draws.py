"""Which streamlines a renderer draws, as indirect draw commands: shared by every renderer.

Why here: the shaded and the illustrative renderer both upload a tractogram once and draw the
selection of the two boxes (``FrameState.selected``) by rewriting only a small list of
``(count, 1, first, 0, 0)`` commands (one line strip per drawn streamline, ``glMultiDraw*Indirect``
layout) when the mask changes, never the points. And both draw the same things of a set: its
lines unless the scene's ``fibers`` mode is ``endpoints`` (``wants_lines``), its end dots in
``endpoints`` and ``both`` (``wants_dots``) where ``FiberSet.ends`` places them (``end_dots``),
and in partial selection the frame's pieces instead of the whole lines (``clipped_pieces``):
one rule here, so the two pictures of a scene show the same fibers and the same dots.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from renderers.base import FiberSet, RendererError
from touchframe.fibers.ends import PlacedEnds, end_points, end_rows
from touchframe.fibers.tractogram import Tractogram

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


def wants_lines(fiber_set: FiberSet) -> bool:
    """The set draws its streamlines (the scene's ``fibers`` mode is ``lines`` or ``both``)."""
    return fiber_set.mode != "endpoints"


def wants_dots(fiber_set: FiberSet) -> bool:
    """The set draws the scene's end dots (``fibers`` mode ``endpoints`` or ``both``)."""
    return fiber_set.mode in ("endpoints", "both")


def end_dots(fiber_set: FiberSet, drawn: Tractogram | None = None,
             indices: np.ndarray | None = None) -> Tractogram:
    """The end dots of the streamlines a frame draws, as two-point streamlines (first end, last
    end; one draw command each, so ``selection_mask`` and a prefix select dots as they select
    lines): where ``FiberSet.ends`` places them (snapped onto the context surface), else at the
    end points of ``drawn``.

    ``drawn``: the set's tractogram (default), or a big set's display prefix or selection, its
    streamlines ``indices`` of the set. Why the indices: ``FiberSet.ends`` places the ends of
    every streamline of the set (rows ``2 i`` and ``2 i + 1``), so a subset's dots are snapped
    exactly as the whole set's by an index; a ``PlacedEnds`` snaps each streamline's ends the
    first time a frame draws them and keeps them (snapping costs ~60 us a streamline, a minute
    for 10^6, so the whole set is never snapped up front)."""
    tractogram = fiber_set.tractogram if drawn is None else drawn
    placed = fiber_set.ends
    if placed is None:
        points = end_points(tractogram.points, tractogram.offsets)
    elif isinstance(placed, PlacedEnds):  # placed as they are first drawn
        points = placed.rows(indices)
    else:
        points = np.asarray(placed, dtype=np.float64).reshape(-1, 3)
        if indices is not None:
            points = points[end_rows(indices)]
    return Tractogram(points, np.arange(0, 2 * tractogram.n_streamlines + 1, 2))


def clipped_pieces(view: View, fiber_set: FiberSet) -> Tractogram | None:
    """The pieces of the set's selected streamlines this frame draws as its lines
    (``FrameState.clipped``, partial selection: possibly none), or None: the whole streamlines.
    Only in selection mode: outside it nothing is clipped, whatever a stale state holds."""
    state = view.state
    if not state.selection_mode or state.clipped is None:
        return None
    return state.clipped.get(fiber_set.name)
