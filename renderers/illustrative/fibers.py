"""Fibers in the illustrative renderer: strips with depth-dependent halos (Everts et al. 2009).

``FiberLayer`` owns everything about fibers on the GPU — buffers, selection, simplification
while moving, end points, the thinning of the context's strokes — and draws the ``fibers`` and
``fibers_paper`` passes; the renderer holds one (``IllustrativeRenderer.fiber_layer``) and
calls it with what it needs: the shared ``PassContext`` (programs, samplers, targets) at
construction, the scene at ``prepare``, the fiber style and the view per frame. Why an object
with explicit arguments and not functions of the renderer: what fibers read and own is then
visible in one place, and the renderer's members are its own (the style is the renderer's
public ``fibers`` field, replaced between frames, so it is passed, never cached here).

What a frame does (``fibers.glsl``; the halo's depth rule is explained there):

- ``fibers``: every drawn streamline as a line strip through a geometry shader that makes each
  segment a view-facing quad ``line + 2 halo`` px wide, into ``fiber_color`` (rgb = the core's
  colour or the halo's paper, a = coverage; ``fiber_ink``, RG8, in monochrome scenes:
  ``fiber_texel.glsl``), depth-tested among fibers in ``gb_depth`` (cleared for them: nothing
  after the G-buffer and slice passes reads it); a surface hides a fiber
  fragment when the G-buffer's depth (``gb_texel``) lies in front of the fiber's centre
  line, so the brain hides the fibers inside it unless a cut opens it, while a halo still
  covers the surface behind its fiber (a depth buffer shared with the surfaces would bury the
  halo's pushed-back edge in the surface a fiber lies on). Optionally the streamline ends as
  dots on the surface (``fibers_ends.glsl``).
- the ink pass (``hatching.glsl``, its ``#if FIBERS`` blocks): a covered pixel takes the fiber
  target's colour (the core's ink or the set's colour, the halo's paper), else the slices and
  the surface as before; in a scene without surfaces ``fibers_paper.glsl`` composes instead.
- the thinning (``fibers_near.glsl``): the stroke radius shrinks with the count of fiber pixels
  in a 5x5 window and reaches 0 at ``FiberStyle.vanish_count`` (thesis 5.2): strokes thin out
  and vanish around fibers. In ``context="gray"`` mode the strokes stay and turn gray there
  instead. The count is one bilinear fetch of ``fiber_near``, the covered fraction of each
  6x6 image-px block, which this pass writes after drawing (``fibers_coverage.glsl``: one fetch
  instead of 25 in the ink pass, and cheaper than mipmapping the fiber target).

GPU memory per fiber set: the points (12 B each, float32), an indirect draw buffer of
(count, 1, first, 0, pad) uint32 per drawn streamline (as the shaded renderer), and the same
for the simplified level drawn while the view moves (``FrameState.moving``) and for the end
points when shown. Selection mode draws the selected streamlines only: the indirect buffer
lists just those and is rewritten only when the mask changes (a compare of S bools per frame).
Line and halo widths, halo depth, colours and the thinning are uniforms read every frame:
changing ``renderer.fibers`` costs no upload.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from renderers.base import FiberSet, MemoryEntry, RendererError, RenderScene, reuse_uploads
from renderers.fiber_draws import DrawList, clipped_pieces, end_dots, selection_mask, wants_dots, wants_lines
from renderers.gl import TARGETS
from renderers.illustrative.context import PassContext
from renderers.illustrative.fiber_style import CONTEXT_MODES, FiberStyle, fiber_color
from renderers.illustrative.output import monochrome
from touchframe.fibers.display_subset import (
    MIN_BUDGET_SEGMENTS,
    MOVING_FRACTION,
    DisplaySubset,
    budget_segments,
    drawn_whole,
)
from touchframe.fibers.simplify import simplify_tractogram
from touchframe.fibers.tractogram import Tractogram

if TYPE_CHECKING:
    from renderers.view import View

__all__ = ["CONTEXT_MODES", "FiberBuffers", "FiberLayer", "FiberStyle", "fiber_color", "fiber_target",
           "fibers_only", "needed", "thins"]


def needed(scene: RenderScene) -> bool:
    return any(f.tractogram.n_streamlines for f in scene.fibers)


def fibers_only(scene: RenderScene) -> bool:
    return needed(scene) and not scene.surfaces


def fiber_target(scene: RenderScene | None, style: FiberStyle) -> str:
    """``fiber_ink`` (RG8) when the scene is monochrome (every fiber and the paper gray:
    ``renderers.illustrative.output.monochrome``), else ``fiber_color`` (RGBA8)."""
    return "fiber_ink" if scene is not None and monochrome(scene, style) else "fiber_color"


def thins(scene: RenderScene, style: FiberStyle) -> bool:
    """The ink pass reads the fiber coverage around a pixel (``thin`` and ``gray`` modes): the
    fiber pass then writes ``fiber_near``."""
    return needed(scene) and style.context in ("thin", "gray")


# -- GPU objects ---------------------------------------------------------------------------------


@dataclass
class _Level:
    """One tractogram on the GPU with the draw commands of the current selection."""

    tractogram: Tractogram
    vbo: Any
    vao: Any
    draws: DrawList = field(default_factory=DrawList)
    tolerance_mm: float = 0.0

    def vao_for(self, ctx: Any, program: Any) -> Any:
        """The vertex array of this level for ``program`` (a variant compiled for another scene
        -- with or without surfaces -- gets its own)."""
        if self.vao.program is not program:
            self.vao.release()
            self.vao = ctx.vertex_array(program, [(self.vbo, "3f", "in_position")])
        return self.vao

    def release(self) -> None:
        for obj in (self.vao, self.vbo):
            if obj is not None:
                obj.release()
        self.draws.release()


@dataclass
class FiberBuffers:
    """A fiber set's levels: ``full`` (refined), ``moving`` (simplified), ``ends`` (2 per streamline).

    A big set (``display`` not None, ``touchframe.fibers.display_subset``) holds instead: ``full`` = the
    first ``uploaded`` streamlines of its display order (a prefix is drawn: the budget at rest,
    ``MOVING_FRACTION`` of it while moving), ``selection`` = exactly the selected streamlines
    (uploaded when the mask changes), and ``ends`` for whichever of the two is drawn."""

    source: FiberSet
    full: _Level
    moving: _Level | None = None
    ends: _Level | None = None
    levels: dict[str, float] = field(default_factory=dict)
    display: DisplaySubset | None = None
    uploaded: int = 0
    selection: _Level | None = None
    selection_mask: np.ndarray | None = None
    ends_of: Tractogram | None = None
    clipped: _Level | None = None
    """The frame's pieces of the selected streamlines (``FrameState.clipped``), uploaded when
    they change (a box drag: each step)."""

    def release(self) -> None:
        for level in (self.full, self.moving, self.ends, self.selection, self.clipped):
            if level is not None:
                level.release()


ENDPOINT_RIM = 0.35
"""Share of a scene's end dot's radius that is paper (a rim, as a fiber's halo), so a dot on
the hatching reads as a dot, not as a blot among the strokes."""


def wants_ends(style: FiberStyle, fiber_set: FiberSet) -> bool:
    """End dots for this set: the renderer's ``FiberStyle.endpoints``, or the scene's ``fibers``."""
    return style.endpoints or wants_dots(fiber_set)


class FiberLayer:
    """The fiber sets of one renderer on the GPU and the passes that draw them (see the module)."""

    def __init__(self, passes: PassContext) -> None:
        self.passes = passes
        self.sets: list[FiberBuffers] = []
        """``FiberBuffers`` per drawn fiber set, in scene order."""
        self.scene: RenderScene | None = None

    # -- prepare, memory, release -----------------------------------------------------------

    def prepare(self, scene: RenderScene, style: FiberStyle) -> None:
        """Upload the scene's fiber sets; sets uploaded for the same input are kept."""
        self.scene = scene
        self.sets = reuse_uploads(self.sets, scene.fibers if needed(scene) else (),
                                  lambda s: self._make(s, style), lambda b: b.release())
        if style.context not in CONTEXT_MODES:
            raise RendererError(f"fiber context mode must be one of {', '.join(CONTEXT_MODES)}, "
                                f"got {style.context!r}")

    def memory(self) -> list[MemoryEntry]:
        entries = []
        for b in self.sets:
            name = b.source.name
            full_what = "points" if b.display is None else (
                f"points of the display subset ({b.uploaded} of {b.source.tractogram.n_streamlines} "
                "streamlines)")
            selection_what = f"points of the {b.selection.tractogram.n_streamlines} selected streamlines" \
                if b.selection is not None else ""
            for key, level, what in (("", b.full, full_what), (":moving", b.moving, "simplified points"),
                                     (":selection", b.selection, selection_what),
                                     (":clipped", b.clipped, "points of the clipped pieces"),
                                     (":ends", b.ends, "end points")):
                if level is None:
                    continue
                extra = f" ({level.tolerance_mm:g} mm)" if level.tolerance_mm else ""
                entries.append(MemoryEntry(f"fibers:{name}{key}", "buffer", level.vbo.size,
                                           f"{level.tractogram.n_points} {what}{extra} float32"))
                draws = level.draws
                if draws.buffer is not None:
                    why = f"{draws.count} indirect draws (count, 1, first, 0, pad) uint32"
                    entries.append(MemoryEntry(f"fibers:{name}{key}:draws", "buffer", draws.buffer.size, why))
        return entries

    def release(self) -> None:
        for b in self.sets:
            b.release()
        self.sets = []
        self.scene = None

    def _upload(self, tractogram: Tractogram, file: str, style: FiberStyle, tolerance: float = 0.0) -> _Level:
        ctx = self.passes.ctx
        vbo = ctx.buffer(np.ascontiguousarray(tractogram.points, dtype=np.float32).tobytes())
        vao = ctx.vertex_array(self.passes.program(file, self.defines(style)), [(vbo, "3f", "in_position")])
        return _Level(tractogram, vbo, vao, tolerance_mm=tolerance)

    def _make(self, fiber_set: FiberSet, style: FiberStyle) -> FiberBuffers | None:
        tractogram = fiber_set.tractogram
        if tractogram.n_streamlines == 0:
            return None
        if style.display_density is not None and not drawn_whole(tractogram):  # a big set: a subset
            display = DisplaySubset(tractogram)
            first = display.subset(display.count(MIN_BUDGET_SEGMENTS))
            buffers = FiberBuffers(fiber_set, self._upload(first, "fibers.glsl", style), display=display,
                                   uploaded=first.n_streamlines)
            return buffers
        buffers = FiberBuffers(fiber_set, self._upload(tractogram, "fibers.glsl", style))
        self._sync_levels(buffers, style)
        return buffers

    def _big_level(self, b: FiberBuffers, view: View, style: FiberStyle,
                   mask: np.ndarray | None) -> tuple[_Level, int]:
        """(level, streamlines to draw) of a big set for this frame: the exact selection, or the
        prefix of the display order that the image's budget allows (uploading more if needed)."""
        assert b.display is not None
        if mask is not None:
            if b.selection is None or b.selection_mask is None or not np.array_equal(mask, b.selection_mask):
                if b.selection is not None:
                    b.selection.release()
                chosen = b.source.tractogram.subset(np.flatnonzero(mask))
                b.selection = self._upload(chosen, "fibers.glsl", style) if chosen.n_streamlines else None
                b.selection_mask = mask.copy()
            level = b.selection
            return (level, level.tractogram.n_streamlines) if level is not None else (b.full, 0)
        if b.selection is not None:  # selection mode left: its buffer goes
            b.selection.release()
            b.selection, b.selection_mask = None, None
        w, h = view.cyclopean.image_size
        scale = max(view.pixel_scale, 1e-9)
        budget = budget_segments(int(w / scale), int(h / scale), style.display_density)
        still = b.display.count(budget)
        if still > b.uploaded:
            b.full.release()
            b.full = self._upload(b.display.subset(still), "fibers.glsl", style)
            b.uploaded = still
        count = max(1, int(still * MOVING_FRACTION)) if view.state.moving else still
        return b.full, min(count, b.uploaded)

    def _big_ends(self, b: FiberBuffers, level: _Level, style: FiberStyle) -> _Level | None:
        """End dots of the tractogram a big set draws (rebuilt when that changes), snapped as the
        whole set's (``renderers.fiber_draws.end_dots``: the subset's rows of ``FiberSet.ends``)."""
        if not wants_ends(style, b.source):
            if b.ends is not None:
                b.ends.release()
                b.ends, b.ends_of = None, None
            return None
        if b.ends is None or b.ends_of is not level.tractogram:
            if b.ends is not None:
                b.ends.release()
            assert b.display is not None
            chosen = b.selection_mask if level is b.selection else None  # else: a display prefix
            indices = b.display.order[: b.uploaded] if chosen is None else np.flatnonzero(chosen)
            b.ends = self._upload(end_dots(b.source, level.tractogram, indices), "fibers_ends.glsl", style)
            b.ends_of = level.tractogram
        return b.ends

    def _clipped_level(self, b: FiberBuffers, view: View, style: FiberStyle) -> tuple[bool, _Level | None]:
        """(clipped, level): whether this frame draws pieces for ``b`` (``FrameState.clipped``),
        and their level (None: no piece); the buffer is replaced only when the pieces are
        another tractogram."""
        pieces = clipped_pieces(view, b.source)
        if b.clipped is not None and (pieces is None or b.clipped.tractogram is not pieces):
            b.clipped.release()
            b.clipped = None
        if pieces is not None and b.clipped is None and pieces.n_streamlines:
            b.clipped = self._upload(pieces, "fibers.glsl", style)
        return pieces is not None, b.clipped

    def _sync_levels(self, b: FiberBuffers, style: FiberStyle) -> None:
        """Upload (or drop) the simplified and end-point levels the style asks for."""
        tol = style.moving_tolerance_mm
        if b.moving is not None and (not tol or b.moving.tolerance_mm != tol):
            b.moving.release()
            b.moving = None
        if tol and b.moving is None:
            b.moving = self._upload(simplify_tractogram(b.source.tractogram, tol), "fibers.glsl", style, tol)
        ends = wants_ends(style, b.source)
        if ends and b.ends is None:
            b.ends = self._upload(end_dots(b.source), "fibers_ends.glsl", style)
        elif not ends and b.ends is not None:
            b.ends.release()
            b.ends = None

    # -- what the other passes ask ----------------------------------------------------------

    def defines(self, style: FiberStyle, taps: int = 1) -> dict[str, object]:
        """The ``#define``s of ``fibers*.glsl``: SURFACES 1 when a G-buffer hides the fibers (the
        scene has surfaces: the ``gbuffer`` pass runs), FIBER_RG 1 when they draw into
        ``fiber_ink``; ``fibers_coverage.glsl`` its TAPS."""
        scene = self.scene
        defines: dict[str, object] = {"SURFACES": int(scene is not None and bool(scene.surfaces)),
                                      "FIBER_RG": int(self.target(style) == "fiber_ink")}
        return {**defines, "TAPS": taps} if taps > 1 else defines

    def target(self, style: FiberStyle) -> str:
        """The fiber target of the prepared scene (``fiber_target``)."""
        return fiber_target(self.scene, style)

    def thinning(self, style: FiberStyle) -> bool:
        """``thins`` for the prepared scene and ``style``."""
        return self.scene is not None and thins(self.scene, style)

    def context_define(self, style: FiberStyle) -> int:
        """The ``FIBERS`` define of the hatching and composition programs (0: no fibers drawn)."""
        if self.scene is None or not self.sets:
            return 0
        return CONTEXT_MODES[style.context]

    def widths_px(self, view: View, style: FiberStyle) -> tuple[float, float]:
        """(core half width, core half width + halo) in render px."""
        assert self.scene is not None
        halo = style.halo_px if style.halo_px is not None else self.scene.style.fiber_halo_px
        core = 0.5 * style.line_px * view.pixel_scale
        return core, core + max(0.0, halo) * view.pixel_scale

    def context_uniforms(self, program: Any, style: FiberStyle) -> None:
        """The samplers and uniforms of ``fibers_near.glsl`` in the ink pass."""
        passes = self.passes
        passes.bind(program, {"u_fiber": self.target(style)})
        if self.thinning(style):
            passes.bind(program, {"u_fiber_near": "fiber_near"})
            targets = passes.gl.targets
            w, h = targets.size_of("fiber_near")
            block = TARGETS["fiber_near"].block * targets.supersampling  # render px a texel
            passes.set(program, u_fiber_near_scale=(1.0 / (w * block), 1.0 / (h * block)))
        passes.set(program, u_fiber_vanish=float(style.vanish_count), u_fiber_gray=float(style.gray))

    # -- passes -----------------------------------------------------------------------------

    def draw(self, view: View, style: FiberStyle) -> None:
        """The ``fibers`` pass: strips (and end points) into the fiber target, then its coverage.

        Which streamlines (``selection_mask``) and which level (``FrameState.moving``) are read
        from ``view.state``, the frame's: in stereo both eyes share one state object (and the
        cyclopean view's), so they draw the same subset at the same simplification."""
        import moderngl

        assert self.scene is not None
        passes, ctx = self.passes, self.passes.ctx
        # gb_depth is free once the G-buffer and slice passes are done (the later passes read the
        # linear depth in gb_texel), so the fibers clear and reuse it: no depth target of their own
        target = self.target(style)
        fbo = passes.target_fbo((target, "gb_depth"), view)
        fbo.clear(0.0, 0.0, 0.0, 0.0, depth=1.0)
        ctx.enable(moderngl.DEPTH_TEST)
        ctx.depth_mask = True
        core, total = self.widths_px(view, style)
        matrices = view.uniform_bytes()
        p22, p32 = float(view.proj_matrix[2, 2]), float(view.proj_matrix[2, 3])
        defines = self.defines(style)
        program = passes.program("fibers.glsl", defines)
        passes.set(program, u_view=matrices["u_view"], u_proj=matrices["u_proj"])
        if defines["SURFACES"]:
            passes.bind(program, {"u_gbuffer": "gb_texel"})
        passes.set(program, u_viewport=(float(view.width), float(view.height)), u_core_px=core,
                   u_total_px=total, u_depth=(p22, p32),
                   u_push=-style.halo_depth * self.scene.bounds.radius / (2.0 * p32 * total),
                   u_paper=tuple(float(c) for c in self.scene.background[:3]))
        drawn: dict[int, tuple[_Level, int]] = {}  # big sets: the level and count drawn this frame
        for b in self.sets:
            mask = selection_mask(view, b.source)
            if b.display is not None:
                level, count = self._big_level(b, view, style, mask)
                drawn[id(b)] = (level, count)
                level.draws.update(ctx, level.tractogram.offsets[: count + 1], None)
            else:
                if (style.moving_tolerance_mm or None) != (b.moving.tolerance_mm if b.moving else None) \
                        or wants_ends(style, b.source) != (b.ends is not None):
                    self._sync_levels(b, style)
                level = b.moving if view.state.moving and b.moving is not None else b.full
                level.draws.update(ctx, level.tractogram.offsets, mask)
            clipped, pieces = self._clipped_level(b, view, style)
            if clipped:
                if pieces is None:  # no selected streamline has a piece
                    continue
                pieces.draws.update(ctx, pieces.tractogram.offsets, None)
                level = pieces
            if not level.draws.count or not wants_lines(b.source):
                continue
            passes.set(program, u_color=fiber_color(style, b.source))
            level.vao_for(ctx, program).render_indirect(level.draws.buffer, moderngl.LINE_STRIP,
                                                        count=level.draws.count)
        if any(wants_ends(style, b.source) for b in self.sets):
            ends = passes.program("fibers_ends.glsl", defines)
            passes.set(ends, u_view=matrices["u_view"], u_proj=matrices["u_proj"])
            if defines["SURFACES"]:
                passes.bind(ends, {"u_gbuffer": "gb_texel"})
            passes.set(ends, u_viewport=(float(view.width), float(view.height)),
                       u_dot_px=style.endpoint_px * view.pixel_scale, u_lift_mm=style.endpoint_lift_mm,
                       u_paper=tuple(float(c) for c in self.scene.background[:3]))
            for b in self.sets:
                if b.display is not None:
                    level, count = drawn[id(b)]
                    if self._big_ends(b, level, style) is None or not count:
                        continue
                    assert b.ends is not None
                    b.ends.draws.update(ctx, b.ends.tractogram.offsets[: count + 1], None)
                elif b.ends is None:
                    continue
                else:
                    b.ends.draws.update(ctx, b.ends.tractogram.offsets, selection_mask(view, b.source))
                if b.ends.draws.count:
                    scene_dots = b.source.mode != "lines"  # the scene's dots: mm, with a rim
                    passes.set(ends, u_color=fiber_color(style, b.source),
                               u_dot_mm=float(self.scene.style.endpoint_mm) if scene_dots else 0.0,
                               u_rim=ENDPOINT_RIM if scene_dots else 0.0)
                    vao = b.ends.vao_for(ctx, ends)
                    vao.render_indirect(b.ends.draws.buffer, moderngl.POINTS, count=b.ends.draws.count)
        ctx.disable(moderngl.DEPTH_TEST)
        if self.thinning(style):
            self._coverage(target, style)

    def _coverage(self, target: str, style: FiberStyle) -> None:
        """``fiber_near``: the covered fraction of each block of ``target`` (fibers_coverage.glsl)."""
        import moderngl

        passes = self.passes
        targets = passes.gl.targets
        fibers = targets.get(target)
        fibers.filter = (moderngl.LINEAR, moderngl.LINEAR)  # a tap at a texel corner: the mean of 4
        fibers.repeat_x = fibers.repeat_y = False
        taps = TARGETS["fiber_near"].block * targets.supersampling // 2
        program, vao = passes.fullscreen("fibers_coverage.glsl", self.defines(style, taps))
        out = targets.framebuffer(("fiber_near",))
        out.use()
        out.viewport = (0, 0, *targets.size_of("fiber_near"))
        near = targets.get("fiber_near")
        near.filter = (moderngl.LINEAR, moderngl.LINEAR)
        near.repeat_x = near.repeat_y = False
        passes.bind(program, {"u_fiber": target})
        vao.render(moderngl.TRIANGLES, vertices=3)

    def draw_on_paper(self, view: View, framebuffer: Any, style: FiberStyle) -> None:
        """The ``fibers_paper`` pass, for scenes with fibers and no surface: paper, cores and halos."""
        import moderngl

        assert self.scene is not None
        framebuffer.use()
        framebuffer.viewport = view.gl_viewport
        self.passes.ctx.disable(moderngl.DEPTH_TEST | moderngl.BLEND)
        program, vao = self.passes.fullscreen("fibers_paper.glsl", self.defines(style))
        self.passes.bind(program, {"u_fiber": self.target(style)})
        self.passes.set(program, u_paper=tuple(self.scene.background))
        vao.render(moderngl.TRIANGLES, vertices=3)
