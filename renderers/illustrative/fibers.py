"""Fibers in the illustrative renderer: strips with depth-dependent halos (Everts et al. 2009).

The passes are functions of the renderer (``IllustrativeRenderer._pass_fibers`` and
``_pass_fibers_paper`` delegate here), so the renderer's module stays the pass table plus the
context passes, and everything about fibers — GPU buffers, selection, simplification while
moving, end points, the thinning of the context's strokes — lives in this one module.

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
  6x6 image-px block, which this pass writes after drawing (``fibers_coverage.glsl``; the 25
  fetches it replaced cost the ink pass 9 ms at 880x720 on llvmpipe, the fiber target's
  mipmaps tried before it 12 ms at 3510x2136).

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
from renderers.fiber_draws import DrawList, selection_mask
from renderers.gl import SAMPLER_UNITS, TARGETS
from touchframe.fibers.simplify import simplify_tractogram
from touchframe.fibers.tractogram import Tractogram

if TYPE_CHECKING:
    from renderers.illustrative.renderer import IllustrativeRenderer
    from renderers.view import View

"""uint32 words per indirect draw command: moderngl's stride for ``render_indirect`` (20 B)."""
CONTEXT_MODES = {"none": 3, "thin": 1, "gray": 2}
"""``FiberStyle.context`` -> the shaders' ``FIBERS`` define (0: the scene has no fibers)."""


@dataclass(frozen=True)
class FiberStyle:
    """How fibers look; read every frame (replace it on the renderer to change it live)."""

    line_px: float = 1.5
    """Width of the line core in image px."""
    halo_px: float | None = None
    """Halo width on each side in image px; None: the scene's ``style.fiber_halo_px``."""
    halo_depth: float = 0.03
    """Depth offset at the halo's outer edge as a fraction of the scene's bounding radius (mm =
    halo_depth * bounds.radius; 3.5 mm for the sample brain): fibers closer than this in depth
    are not separated by a halo, farther ones are cut by it."""
    bw: bool = True
    """Black ink; False: each fiber set in its own colour."""
    context: str = "thin"
    """Around fibers the context's strokes ``thin`` (out and vanish), turn ``gray``, or ``none``."""
    vanish_count: float = 8.0
    """Fiber pixels (of the 5x5 window) at which no stroke is left; fewer thin it in proportion."""
    gray: float = 0.7
    """Gray level of the context's ink next to fibers in ``gray`` mode."""
    moving_tolerance_mm: float | None = 0.5
    """Douglas-Peucker tolerance of the level drawn while the view moves; None: no such level."""
    endpoints: bool = False
    """Streamline end points as dots on the brain surface."""
    endpoint_px: float = 2.5
    """Dot radius in image px."""
    endpoint_lift_mm: float = 6.0
    """Dots are pulled this far towards the eye: end points just under the cortex show on it."""


def needed(scene: RenderScene) -> bool:
    return any(f.tractogram.n_streamlines for f in scene.fibers)


def fibers_only(scene: RenderScene) -> bool:
    return needed(scene) and not scene.surfaces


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
    """A fiber set's levels: ``full`` (refined), ``moving`` (simplified), ``ends`` (2 per streamline)."""

    source: FiberSet
    full: _Level
    moving: _Level | None = None
    ends: _Level | None = None
    levels: dict[str, float] = field(default_factory=dict)

    def release(self) -> None:
        for level in (self.full, self.moving, self.ends):
            if level is not None:
                level.release()


def _upload(r: IllustrativeRenderer, tractogram: Tractogram, program: str, tolerance: float = 0.0) -> _Level:
    assert r.gl is not None
    ctx = r.gl.ctx
    vbo = ctx.buffer(np.ascontiguousarray(tractogram.points, dtype=np.float32).tobytes())
    vao = ctx.vertex_array(r._program(program), [(vbo, "3f", "in_position")])
    return _Level(tractogram, vbo, vao, tolerance_mm=tolerance)


def _ends(tractogram: Tractogram) -> Tractogram:
    """Each streamline's first and last point, as a two-point streamline."""
    o = tractogram.offsets
    pts = np.stack([tractogram.points[o[:-1]], tractogram.points[o[1:] - 1]], axis=1).reshape(-1, 3)
    return Tractogram(pts, np.arange(0, 2 * tractogram.n_streamlines + 1, 2))


def _make(r: IllustrativeRenderer, fiber_set: FiberSet) -> FiberBuffers | None:
    tractogram = fiber_set.tractogram
    if tractogram.n_streamlines == 0:
        return None
    buffers = FiberBuffers(fiber_set, _upload(r, tractogram, "fibers.glsl"))
    _sync_levels(r, buffers)
    return buffers


def _sync_levels(r: IllustrativeRenderer, b: FiberBuffers) -> None:
    """Upload (or drop) the simplified and end-point levels the style asks for."""
    style = r.fibers
    tol = style.moving_tolerance_mm
    if b.moving is not None and (not tol or b.moving.tolerance_mm != tol):
        b.moving.release()
        b.moving = None
    if tol and b.moving is None:
        b.moving = _upload(r, simplify_tractogram(b.source.tractogram, tol), "fibers.glsl", tol)
    if style.endpoints and b.ends is None:
        b.ends = _upload(r, _ends(b.source.tractogram), "fibers_ends.glsl")
    elif not style.endpoints and b.ends is not None:
        b.ends.release()
        b.ends = None


def prepare(r: IllustrativeRenderer) -> None:
    """Upload the scene's fiber sets; sets uploaded for the same input are kept."""
    assert r.scene is not None
    r._fiber_sets = reuse_uploads(r._fiber_sets, r.scene.fibers if needed(r.scene) else (),
                                  lambda s: _make(r, s), lambda b: b.release())
    if r._fiber_sets:  # `touchframe bench render` compares the pass with plain lines of the same fibers
        r.pass_floors.setdefault("fibers", "lines")
    if r.fibers.context not in CONTEXT_MODES:
        raise RendererError(f"fiber context mode must be one of {', '.join(CONTEXT_MODES)}, "
                            f"got {r.fibers.context!r}")


def release(r: IllustrativeRenderer) -> None:
    for b in r._fiber_sets:
        b.release()
    r._fiber_sets = []


def memory(r: IllustrativeRenderer) -> list[MemoryEntry]:
    entries = []
    for b in r._fiber_sets:
        name = b.source.name
        for key, level, what in (("", b.full, "points"), (":moving", b.moving, "simplified points"),
                                 (":ends", b.ends, "end points")):
            if level is None:
                continue
            extra = f" ({level.tolerance_mm:g} mm)" if level.tolerance_mm else ""
            entries.append(MemoryEntry(f"fibers:{name}{key}", "buffer", level.vbo.size,
                                       f"{level.tractogram.n_points} {what}{extra} float32"))
            draws = level.draws
            if draws.buffer is not None:
                entries.append(MemoryEntry(f"fibers:{name}{key}:draws", "buffer", draws.buffer.size,
                                           f"{draws.count} indirect draws (count, 1, first, 0, pad) uint32"))
    return entries


# -- per frame -----------------------------------------------------------------------------------


def program_defines(r: IllustrativeRenderer, taps: int = 1) -> dict[str, object]:
    """The ``#define``s of ``fibers*.glsl``: SURFACES 1 when a G-buffer hides the fibers,
    FIBER_RG 1 when they draw into ``fiber_ink``; ``fibers_coverage.glsl`` its TAPS."""
    defines: dict[str, object] = {"SURFACES": int(any(p.name == "gbuffer" for p in r.passes)),
                                  "FIBER_RG": int(fiber_target(r) == "fiber_ink")}
    return {**defines, "TAPS": taps} if taps > 1 else defines


def fiber_target(r: IllustrativeRenderer) -> str:
    """``fiber_ink`` (RG8) when the scene is monochrome (every fiber and the paper gray:
    ``renderers.illustrative.output.monochrome``), else ``fiber_color`` (RGBA8)."""
    from renderers.illustrative.output import monochrome

    return "fiber_ink" if r.scene is not None and monochrome(r.scene, r.fibers) else "fiber_color"


def thins(scene: RenderScene, style: FiberStyle) -> bool:
    """The ink pass reads the fiber coverage around a pixel (``thin`` and ``gray`` modes): the
    fiber pass then writes ``fiber_near``."""
    return needed(scene) and style.context in ("thin", "gray")


def thinning(r: IllustrativeRenderer) -> bool:
    """``thins`` for the renderer's prepared scene and its current fiber style."""
    return r.scene is not None and thins(r.scene, r.fibers)


def context_define(r: IllustrativeRenderer) -> int:
    """The ``FIBERS`` define of the hatching and composition programs."""
    if r.scene is None or not r._fiber_sets:
        return 0
    return CONTEXT_MODES[r.fibers.context]


def widths_px(r: IllustrativeRenderer, view: View) -> tuple[float, float]:
    """(core half width, core half width + halo) in render px."""
    assert r.scene is not None
    halo = r.fibers.halo_px if r.fibers.halo_px is not None else r.scene.style.fiber_halo_px
    core = 0.5 * r.fibers.line_px * view.pixel_scale
    return core, core + max(0.0, halo) * view.pixel_scale


def context_uniforms(r: IllustrativeRenderer, program: Any, view: View) -> None:
    """The samplers and uniforms of ``fibers_near.glsl`` in the ink pass."""
    assert r.gl is not None
    r._bind(program, {"u_fiber": fiber_target(r)})
    if thinning(r):
        r._bind(program, {"u_fiber_near": "fiber_near"})
        w, h = r.gl.targets.size_of("fiber_near")
        block = TARGETS["fiber_near"].block * r.gl.targets.supersampling  # render px a texel
        r._set(program, u_fiber_near_scale=(1.0 / (w * block), 1.0 / (h * block)))
    r._set(program, u_fiber_vanish=float(r.fibers.vanish_count), u_fiber_gray=float(r.fibers.gray))


def pass_fibers(r: IllustrativeRenderer, view: View) -> None:
    import moderngl

    assert r.gl is not None and r.scene is not None
    ctx = r.gl.ctx
    # gb_depth is free once the G-buffer and slice passes are done (the later passes read the
    # linear depth in gb_texel), so the fibers clear and reuse it: no depth target of their own
    target = fiber_target(r)
    fbo = r._target_fbo((target, "gb_depth"), view)
    fbo.clear(0.0, 0.0, 0.0, 0.0, depth=1.0)
    ctx.enable(moderngl.DEPTH_TEST)
    ctx.depth_mask = True
    style = r.fibers
    core, total = widths_px(r, view)
    matrices = view.uniform_bytes()
    p22, p32 = float(view.proj_matrix[2, 2]), float(view.proj_matrix[2, 3])
    surfaces = program_defines(r)["SURFACES"]
    program = r._program("fibers.glsl")
    for key in ("u_view", "u_proj"):
        program[key].write(matrices[key])
    if surfaces:
        r._bind(program, {"u_gbuffer": r._position_target()})
    r._set(program, u_viewport=(float(view.width), float(view.height)), u_core_px=core, u_total_px=total,
           u_depth=(p22, p32), u_push=-style.halo_depth * r.scene.bounds.radius / (2.0 * p32 * total),
           u_paper=tuple(float(c) for c in r.scene.background[:3]))
    for b in r._fiber_sets:
        if (style.moving_tolerance_mm or None) != (b.moving.tolerance_mm if b.moving else None) \
                or style.endpoints != (b.ends is not None):
            _sync_levels(r, b)
        mask = selection_mask(view, b.source)
        level = b.moving if view.state.moving and b.moving is not None else b.full
        level.draws.update(ctx, level.tractogram.offsets, mask)
        if not level.draws.count:
            continue
        r._set(program, u_color=_color(style, b.source))
        level.vao_for(ctx, program).render_indirect(level.draws.buffer, moderngl.LINE_STRIP,
                                                    count=level.draws.count)
    if style.endpoints:
        ends = r._program("fibers_ends.glsl")
        for key in ("u_view", "u_proj"):
            ends[key].write(matrices[key])
        if surfaces:
            r._bind(ends, {"u_gbuffer": r._position_target()})
        r._set(ends, u_viewport=(float(view.width), float(view.height)),
               u_dot_px=style.endpoint_px * view.pixel_scale, u_lift_mm=style.endpoint_lift_mm)
        for b in r._fiber_sets:
            if b.ends is None:
                continue
            b.ends.draws.update(ctx, b.ends.tractogram.offsets, selection_mask(view, b.source))
            if b.ends.draws.count:
                r._set(ends, u_color=_color(style, b.source))
                vao = b.ends.vao_for(ctx, ends)
                vao.render_indirect(b.ends.draws.buffer, moderngl.POINTS, count=b.ends.draws.count)
    ctx.disable(moderngl.DEPTH_TEST)
    if thinning(r):
        _coverage(r, target)


def _coverage(r: IllustrativeRenderer, target: str) -> None:
    """``fiber_near``: the covered fraction of each block of ``target`` (fibers_coverage.glsl)."""
    import moderngl

    assert r.gl is not None
    targets = r.gl.targets
    fibers = targets.get(target)
    fibers.filter = (moderngl.LINEAR, moderngl.LINEAR)  # a tap at a texel corner: the mean of 4
    fibers.repeat_x = fibers.repeat_y = False
    taps = TARGETS["fiber_near"].block * targets.supersampling // 2
    program, vao = r._fullscreen("fibers_coverage.glsl", taps=taps)
    out = targets.framebuffer(("fiber_near",))
    out.use()
    out.viewport = (0, 0, *targets.size_of("fiber_near"))
    near = targets.get("fiber_near")
    near.filter = (moderngl.LINEAR, moderngl.LINEAR)
    near.repeat_x = near.repeat_y = False
    r._bind(program, {"u_fiber": target})
    vao.render(moderngl.TRIANGLES, vertices=3)


def _color(style: FiberStyle, fiber_set: FiberSet) -> tuple[float, float, float]:
    if style.bw:
        return (0.0, 0.0, 0.0)
    return tuple(float(c) for c in fiber_set.color[:3])  # type: ignore[return-value]


def pass_fibers_paper(r: IllustrativeRenderer, view: View, framebuffer: Any) -> None:
    """Scenes with fibers and no surface: paper, cores and halos."""
    import moderngl

    assert r.gl is not None and r.scene is not None
    framebuffer.use()
    framebuffer.viewport = view.gl_viewport
    r.gl.ctx.disable(moderngl.DEPTH_TEST | moderngl.BLEND)
    program, vao = r._fullscreen("fibers_paper.glsl")
    target = fiber_target(r)
    unit = SAMPLER_UNITS[target]
    r.gl.targets.get(target).use(location=unit)
    program["u_fiber"].value = unit
    r._set(program, u_paper=tuple(r.scene.background))
    vao.render(moderngl.TRIANGLES, vertices=3)
