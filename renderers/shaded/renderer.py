"""The plain shaded renderer: headlight-lit iso-surfaces, fibers as coloured lines, end dots as lit spheres.

Why it exists: it is the second implementation of ``renderers.base.Renderer``, so swapping
renderers is proven by a test, not promised; and it is a quick, readable picture of a scene
(what is where) when the illustrative style is not wanted.

What it allocates, and only when the scene has it:
- per surface, one vbo (``3f 1u`` interleaved position float32 + octahedral normal code,
  16 B a vertex, ``renderers.mesh_normal``; from the iso-surface extractor for volumes,
  uploaded here for ``TriangleMesh``);
- per tractogram, a vbo of its points (12 B/point) and an indirect draw buffer
  (``renderers.fiber_draws.DrawList``) of
  (count, 1, first, 0, pad) uint32 per streamline (20 B/streamline): one
  ``glMultiDrawArraysIndirect`` draws every streamline as its own line strip, cheaper than a
  GL_LINES index buffer (8 B per segment, ~19 segments per sample streamline) and than one
  draw call per streamline. The pad word: moderngl 5.13 passes a stride of 20 bytes (the
  elements command's size) for array draws too; measured, see tests/test_render_shaded.py;
  in selection mode (``FrameState.selected``) it lists only the selected streamlines,
  rewritten when the mask changes (the points stay uploaded once); none of this for a set whose
  ``fibers`` mode is ``endpoints``;
- per tractogram in ``endpoints`` or ``both`` mode, the end dots: 2 points per drawn streamline
  (24 B) where ``FiberSet.ends`` places them, on the context surface, and a draw command per
  streamline's pair (so the selection and a big set's prefix pick dots as they pick lines), drawn
  as lit spheres of ``[style] endpoint_mm`` radius (``shaded_ends.glsl``); the same dots as the
  illustrative renderer's (``renderers.fiber_draws``: one rule for both);
- in partial selection (``FrameState.clipped``, ``[style] clip``), the frame's pieces of the
  selected streamlines, drawn as the set's lines instead of the whole ones (uploaded when the
  pieces change, dropped when the state has none); the dots stay the selected streamlines' own;
- the frame's ``color`` + ``depth`` targets (it draws geometry straight into the output).

Order: opaque surfaces, fibers and end dots with depth writes, then translucent surfaces back to
front (by the distance of their bounds' centre) with blending and without depth writes, so fibers
inside a translucent brain stay visible. Each is one pass of ``PASSES``, drawn inside a span of
its ``observer`` (``touchframe.instrument``: timed by ``touchframe bench render``, free
otherwise); the first fiber pass's span also holds the frame's choice of streamlines (a big
set's prefix or selection, uploaded when it changes).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from renderers.base import (
    FiberSet,
    MemoryEntry,
    RendererError,
    RenderScene,
    SimpleMeshBuffer,
    TriangleMesh,
    VolumeSurface,
    reuse_uploads,
)
from renderers.fiber_draws import (
    DrawList,
    clipped_pieces,
    end_dots,
    selection_mask,
    wants_dots,
    wants_lines,
)
from renderers.gl import GLContext
from renderers.mesh_normal import LAYOUT_DESCRIPTION
from renderers.passes import PassSpec, plan
from renderers.shaders import DEFAULT as SHADERS
from renderers.surfaces import surface_buffer
from renderers.view import View
from touchframe.fibers.display_subset import (
    MIN_BUDGET_SEGMENTS,
    MOVING_FRACTION,
    DisplaySubset,
    budget_segments,
    drawn_whole,
)
from touchframe.fibers.tractogram import Tractogram
from touchframe.instrument import NULL, Observer, pass_stage


def _opaque(scene: RenderScene) -> bool:
    return any(s.color[3] >= 1.0 for s in scene.surfaces)


def _translucent(scene: RenderScene) -> bool:
    return any(s.color[3] < 1.0 for s in scene.surfaces)


def _lines(scene: RenderScene) -> bool:
    return any(wants_lines(f) for f in scene.fibers)


def _dots(scene: RenderScene) -> bool:
    return any(wants_dots(f) for f in scene.fibers)


PASSES = (
    PassSpec("surfaces", "shaded_mesh.glsl", _opaque, writes=("color", "depth"),
             uniforms=("u_view", "u_proj", "u_color"), why="opaque lit surfaces"),
    PassSpec("fibers", "shaded_lines.glsl", _lines, writes=("color", "depth"),
             uniforms=("u_view", "u_proj", "u_color"), why="streamlines as line strips"),
    PassSpec("fiber_ends", "shaded_ends.glsl", _dots, writes=("color", "depth"),
             uniforms=("u_view", "u_proj", "u_color", "u_radius_mm"), why="end dots as lit spheres"),
    PassSpec("translucent", "shaded_mesh.glsl", _translucent, reads=("depth",), writes=("color",),
             uniforms=("u_view", "u_proj", "u_color"), why="translucent surfaces over the rest"),
)


@dataclass(frozen=True)
class Lighting:
    ambient: float = 0.15
    diffuse: float = 0.75
    specular: float = 0.12
    shininess: float = 24.0


@dataclass
class _Mesh:
    source: VolumeSurface | TriangleMesh
    buffer: SimpleMeshBuffer
    vao: Any


@dataclass
class _Strips:
    """A tractogram's points in a vbo, drawn through ``draws`` (one strip, or one dot pair, per
    command): a set's lines, its clipped pieces or its end dots."""

    tractogram: Tractogram
    vbo: Any
    vao: Any
    draws: DrawList = field(default_factory=DrawList)

    def release(self) -> None:
        self.vao.release()
        self.vbo.release()
        self.draws.release()


@dataclass
class _Fibers:
    source: FiberSet
    drawn: Tractogram
    """What the set draws: its tractogram, or for a big set (``display``) a prefix of its display
    order (``prefix`` streamlines) or exactly its selection (``mask``), as the illustrative one."""
    lines: _Strips | None = None
    """``drawn``'s points, when the set draws lines."""
    dots: _Strips | None = None
    """``drawn``'s end dots, when the set draws them."""
    pieces: _Strips | None = None
    """The frame's clipped pieces (``FrameState.clipped``), while it has some for this set."""
    display: Any = None
    prefix: int = 0
    mask: np.ndarray | None = None

    def release(self) -> None:
        for strips in (self.lines, self.dots, self.pieces):
            if strips is not None:
                strips.release()


@dataclass
class ShadedRenderer:
    """``renderers.base.Renderer`` with plain lighting; see the module docstring."""

    name: str = "shaded"
    output_targets: tuple[str, ...] = ("color", "depth")
    overlap_px: int = 0
    """No screen-space kernel: tiles need no overlap."""
    lighting: Lighting = field(default_factory=Lighting)
    line_width_px: float = 1.0
    warnings: list[str] = field(default_factory=list)
    gl: GLContext | None = None
    scene: RenderScene | None = None
    _meshes: list[_Mesh] = field(default_factory=list)
    _fibers: list[_Fibers] = field(default_factory=list)
    _programs: dict[str, Any] = field(default_factory=dict)
    size: tuple[int, int] = (0, 0)
    passes: list[PassSpec] = field(default_factory=list)
    """The passes this scene needs (``PASSES`` filtered by ``renderers.passes.plan``)."""
    observer: Observer = NULL
    """Told each of ``PASSES`` as a span ``pass:NAME`` (``touchframe.instrument``); the default
    costs nothing."""

    # -- contract ---------------------------------------------------------------------------

    def prepare(self, gl: GLContext, scene: RenderScene) -> None:
        """Upload the scene; objects already uploaded for the same input are kept."""
        if self.gl is not None and self.gl is not gl:
            self.release()
        self.gl, self.scene = gl, scene
        gl.make_current()  # uploads go to this context, not to one another GLContext left current
        self.passes = plan(PASSES, scene, given=self.output_targets)
        self._meshes = reuse_uploads(self._meshes, scene.surfaces, self._make_mesh, self._release_item)
        self._fibers = reuse_uploads(self._fibers, scene.fibers, self._make_fibers, self._release_item)

    def resize(self, width: int, height: int) -> None:
        self.size = (width, height)  # no targets of its own: color/depth are the frame's

    def render(self, view: View, framebuffer: Any) -> None:
        import moderngl

        if self.gl is None or self.scene is None:
            raise RendererError("render() before prepare()")
        self.gl.make_current()  # a frame drawn without OffscreenFrame too (renderers.gl)
        ctx = self.gl.ctx
        framebuffer.use()
        framebuffer.viewport = view.gl_viewport
        r, g, b = self.scene.background
        framebuffer.clear(r, g, b, 1.0, depth=1.0)
        ctx.enable(moderngl.DEPTH_TEST)
        ctx.disable(moderngl.CULL_FACE | moderngl.BLEND)
        ctx.depth_mask = True
        opaque = [m for m in self._meshes if m.source.color[3] >= 1.0]
        translucent = [m for m in self._meshes if m.source.color[3] < 1.0]
        if opaque:
            with self.observer.span(pass_stage("surfaces")):
                for mesh in opaque:
                    self._draw_mesh(mesh, view)
        chosen = False
        for spec, draw in (("fibers", self._draw_lines), ("fiber_ends", self._draw_dots)):
            if self._fibers and any(p.name == spec for p in self.passes):
                with self.observer.span(pass_stage(spec)):
                    if not chosen:
                        self._choose_streamlines(view)
                        chosen = True
                    draw(view)
        if translucent:
            eye = np.linalg.inv(view.cyclopean.view_matrix)[:3, 3]  # one order for both stereo eyes
            translucent.sort(key=lambda m: -float(np.linalg.norm(0.5 * (m.buffer.bounds[0]
                                                                        + m.buffer.bounds[1]) - eye)))
            ctx.enable(moderngl.BLEND)
            ctx.blend_func = moderngl.SRC_ALPHA, moderngl.ONE_MINUS_SRC_ALPHA
            ctx.depth_mask = False
            with self.observer.span(pass_stage("translucent")):
                for mesh in translucent:
                    self._draw_mesh(mesh, view)
            ctx.depth_mask = True
            ctx.disable(moderngl.BLEND)

    def memory(self) -> list[MemoryEntry]:
        entries = []
        for m in self._meshes:
            owner = "own" if m.buffer.owned else "extractor's cache"
            entries.append(MemoryEntry(f"mesh:{m.source.name}", "buffer", m.buffer.nbytes,
                                       f"{m.buffer.vertex_count // 3} triangles, {LAYOUT_DESCRIPTION} "
                                       f"({owner})"))
        for f in self._fibers:
            of = "" if f.display is None else (
                f" of {f.drawn.n_streamlines} of {f.source.tractogram.n_streamlines} streamlines "
                f"({'the selection' if f.mask is not None else 'display subset'})")
            for key, strips, what in (("", f.lines, f"points float32{of}"),
                                      (":pieces", f.pieces, "points float32 of the clipped pieces"),
                                      (":ends", f.dots, f"end dots float32{of}")):
                if strips is None:
                    continue
                entries.append(MemoryEntry(f"fibers:{f.source.name}{key}", "buffer", strips.vbo.size,
                                           f"{strips.tractogram.n_points} {what}"))
                if strips.draws.buffer is not None:
                    entries.append(MemoryEntry(f"fibers:{f.source.name}{key}:draws", "buffer",
                                               strips.draws.buffer.size, f"{strips.draws.count} indirect "
                                               "draws (count, 1, first, 0, pad) uint32"))
        if self.gl is not None and any(not m.buffer.owned for m in self._meshes):
            from renderers.isosurface import cache_memory

            # the extractor's own allocations (volume textures, case table); its meshes are
            # listed above, once, as the buffers this renderer draws
            entries += [e for e in cache_memory(self.gl.ctx) if ":mesh(" not in e.name]
        return entries

    def release(self) -> None:
        for item in [*self._meshes, *self._fibers]:
            self._release_item(item)
        for program in self._programs.values():
            program.release()
        self._meshes, self._fibers, self._programs = [], [], {}
        self.gl = self.scene = None

    # -- building ---------------------------------------------------------------------------

    def _program(self, name: str) -> Any:
        if name not in self._programs:
            assert self.gl is not None
            self._programs[name] = SHADERS.program(self.gl.ctx, name)
        return self._programs[name]

    def _make_mesh(self, surface: VolumeSurface | TriangleMesh) -> _Mesh | None:
        assert self.gl is not None
        buffer = surface_buffer(self.gl, surface, self.warnings)
        if buffer is None:
            return None
        program = self._program("shaded_mesh.glsl")
        vao = self.gl.ctx.vertex_array(program, [(buffer.vbo, buffer.layout, "in_position", "in_normal")])
        return _Mesh(surface, buffer, vao)

    def _make_fibers(self, fiber_set: FiberSet) -> _Fibers | None:
        tractogram = fiber_set.tractogram
        if tractogram.n_streamlines == 0:
            return None
        display = None if drawn_whole(tractogram) else DisplaySubset(tractogram)  # a big set: a subset
        if display is None:
            f = _Fibers(fiber_set, tractogram)
            self._upload_drawn(f, tractogram, None)
            return f
        f = _Fibers(fiber_set, tractogram, display=display)
        first = display.count(MIN_BUDGET_SEGMENTS)
        self._upload_drawn(f, display.subset(first), display.order[:first])
        f.prefix = first
        return f

    def _strips(self, tractogram: Tractogram, program: str) -> _Strips:
        assert self.gl is not None
        ctx = self.gl.ctx
        vbo = ctx.buffer(np.ascontiguousarray(tractogram.points, dtype=np.float32).tobytes()
                         if tractogram.n_points else b"\0" * 12)  # GL refuses an empty buffer
        vao = ctx.vertex_array(self._program(program), [(vbo, "3f", "in_position")])
        strips = _Strips(tractogram, vbo, vao)
        strips.draws.update(ctx, tractogram.offsets, None)  # every streamline until a frame chooses
        return strips

    def _upload_drawn(self, f: _Fibers, drawn: Tractogram, indices: np.ndarray | None) -> None:
        """Make ``drawn`` (the set's streamlines ``indices``; None: all) what ``f`` draws: its
        points when the set draws lines, its end dots when it draws dots, nothing else."""
        for old in (f.lines, f.dots):
            if old is not None:
                old.release()
        f.drawn = drawn
        f.lines = self._strips(drawn, "shaded_lines.glsl") if wants_lines(f.source) else None
        f.dots = self._strips(end_dots(f.source, drawn, indices), "shaded_ends.glsl") \
            if wants_dots(f.source) else None

    def _big_count(self, f: _Fibers, view: View, mask: np.ndarray | None) -> int:
        """Streamlines of ``f.drawn`` a big set draws this frame: exactly the selection, or the
        prefix of the display order the image's budget allows (``touchframe.fibers.display_subset``),
        uploading what that needs."""
        if mask is not None:
            if f.mask is None or not np.array_equal(mask, f.mask):
                chosen = np.flatnonzero(mask)
                self._upload_drawn(f, f.source.tractogram.subset(chosen), chosen)
                f.mask, f.prefix = mask.copy(), 0
            return f.drawn.n_streamlines
        assert f.display is not None
        w, h = view.cyclopean.image_size
        scale = max(view.pixel_scale, 1e-9)
        still = f.display.count(budget_segments(int(w / scale), int(h / scale)))
        if f.mask is not None or still > f.prefix:
            self._upload_drawn(f, f.display.subset(still), f.display.order[:still])
            f.mask, f.prefix = None, still
        count = max(1, int(still * MOVING_FRACTION)) if view.state.moving else still
        return min(count, f.prefix)

    def _choose_streamlines(self, view: View) -> None:
        """This frame's draw commands of every set: its lines (or its clipped pieces) and its end
        dots, for the selection (``FrameState.selected``) and, of a big set, the prefix."""
        assert self.gl is not None
        ctx = self.gl.ctx
        for f in self._fibers:
            mask = selection_mask(view, f.source)
            if f.display is not None:
                count, mask = self._big_count(f, view, mask), None  # f.drawn is the selection itself
            else:
                count = f.drawn.n_streamlines
            for strips in (f.lines, f.dots):
                if strips is not None:
                    strips.draws.update(ctx, strips.tractogram.offsets[: count + 1], mask)
            pieces = clipped_pieces(view, f.source) if f.lines is not None else None
            if f.pieces is not None and (pieces is None or f.pieces.tractogram is not pieces):
                f.pieces.release()
                f.pieces = None
            if pieces is not None and f.pieces is None:
                f.pieces = self._strips(pieces, "shaded_lines.glsl")
            if f.pieces is not None:  # now the frame's pieces
                f.pieces.draws.update(ctx, f.pieces.tractogram.offsets, None)

    @staticmethod
    def _release_item(item: _Mesh | _Fibers) -> None:
        if isinstance(item, _Fibers):
            item.release()
            return
        item.vao.release()
        if item.buffer.owned:
            item.buffer.vbo.release()

    # -- drawing ----------------------------------------------------------------------------

    def _set_camera(self, program: Any, view: View) -> None:
        matrices = view.uniform_bytes()
        for key in ("u_view", "u_proj"):
            if key in program:
                program[key].write(matrices[key])

    def _set_lighting(self, program: Any) -> None:
        light = self.lighting
        for key, value in (("u_ambient", light.ambient), ("u_diffuse", light.diffuse),
                           ("u_specular", light.specular), ("u_shininess", light.shininess)):
            program[key].value = value

    def _draw_mesh(self, mesh: _Mesh, view: View) -> None:
        import moderngl

        program = self._program("shaded_mesh.glsl")
        self._set_camera(program, view)
        self._set_lighting(program)
        program["u_color"].value = tuple(mesh.source.color)
        mesh.vao.render(moderngl.TRIANGLES, vertices=mesh.buffer.vertex_count)

    def _draw_lines(self, view: View) -> None:
        """Each set's line strips: its clipped pieces while the frame has them, else the chosen
        streamlines of its tractogram."""
        import moderngl

        assert self.gl is not None
        ctx = self.gl.ctx
        low, high = (float(v) for v in ctx.info["GL_ALIASED_LINE_WIDTH_RANGE"])
        ctx.line_width = min(max(self.line_width_px * view.pixel_scale, low), high)
        program = self._program("shaded_lines.glsl")
        self._set_camera(program, view)
        for f in self._fibers:
            strips = f.pieces if clipped_pieces(view, f.source) is not None else f.lines
            if strips is None or not strips.draws.count:
                continue
            program["u_color"].value = tuple(f.source.color)
            strips.vao.render_indirect(strips.draws.buffer, moderngl.LINE_STRIP, count=strips.draws.count)
        ctx.line_width = 1.0

    def _draw_dots(self, view: View) -> None:
        """Each set's end dots as lit spheres of the scene's ``endpoint_mm`` radius (world mm: a
        dot keeps its size to the brain as the view zooms)."""
        import moderngl

        assert self.scene is not None
        program = self._program("shaded_ends.glsl")
        self._set_camera(program, view)
        self._set_lighting(program)  # the surfaces' headlight: a dot reads as part of the scene
        program["u_radius_mm"].value = float(self.scene.style.endpoint_mm)
        for f in self._fibers:
            if f.dots is None or not f.dots.draws.count:
                continue
            program["u_color"].value = tuple(f.source.color)
            f.dots.vao.render_indirect(f.dots.draws.buffer, moderngl.POINTS, count=f.dots.draws.count)
