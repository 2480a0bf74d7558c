"""The plain shaded renderer: headlight-lit iso-surfaces and fibers as coloured lines.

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
  rewritten when the mask changes (the points stay uploaded once);
- the frame's ``color`` + ``depth`` targets (it draws geometry straight into the output).

Order: opaque surfaces and fibers with depth writes, then translucent surfaces back to front
(by the distance of their bounds' centre) with blending and without depth writes, so fibers
inside a translucent brain stay visible. Each of the three is one pass of ``PASSES``, drawn
inside a span of its ``observer`` (``touchframe.instrument``: timed by ``touchframe bench render``,
free otherwise).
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
from renderers.fiber_draws import DrawList, selection_mask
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
from touchframe.instrument import NULL, Observer, pass_stage


def _opaque(scene: RenderScene) -> bool:
    return any(s.color[3] >= 1.0 for s in scene.surfaces)


def _translucent(scene: RenderScene) -> bool:
    return any(s.color[3] < 1.0 for s in scene.surfaces)


PASSES = (
    PassSpec("surfaces", "shaded_mesh.glsl", _opaque, writes=("color", "depth"),
             uniforms=("u_view", "u_proj", "u_color"), why="opaque lit surfaces"),
    PassSpec("fibers", "shaded_lines.glsl", lambda scene: bool(scene.fibers), writes=("color", "depth"),
             uniforms=("u_view", "u_proj", "u_color"), why="streamlines as line strips"),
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
class _Fibers:
    source: FiberSet
    vbo: Any
    draws: DrawList
    vao: Any
    drawn: Any = None
    """The tractogram in ``vbo``: the set's, or for a big set (``display``) a prefix of its display
    order (``prefix`` streamlines) or exactly its selection (``mask``), as the illustrative one."""
    display: Any = None
    prefix: int = 0
    mask: np.ndarray | None = None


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
        self.passes = plan(PASSES, scene, given=self.output_targets)
        self._meshes = reuse_uploads(self._meshes, scene.surfaces, self._make_mesh, self._release_item)
        self._fibers = reuse_uploads(self._fibers, scene.fibers, self._make_fibers, self._release_item)

    def resize(self, width: int, height: int) -> None:
        self.size = (width, height)  # no targets of its own: color/depth are the frame's

    def render(self, view: View, framebuffer: Any) -> None:
        import moderngl

        if self.gl is None or self.scene is None:
            raise RendererError("render() before prepare()")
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
        if self._fibers:
            with self.observer.span(pass_stage("fibers")):
                self._draw_fibers(view)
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
            what = "points float32" if f.display is None else (
                f"points float32 of {f.drawn.n_streamlines} of {f.source.tractogram.n_streamlines} "
                f"streamlines ({'the selection' if f.mask is not None else 'display subset'})")
            entries.append(MemoryEntry(f"fibers:{f.source.name}", "buffer", f.vbo.size,
                                       f"{f.drawn.n_points} {what}"))
            entries.append(MemoryEntry(f"fibers:{f.source.name}:draws", "buffer", f.draws.buffer.size,
                                       f"{f.draws.count} indirect draws (count, 1, first, 0, pad) uint32"))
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
        assert self.gl is not None
        tractogram = fiber_set.tractogram
        if tractogram.n_streamlines == 0:
            return None
        ctx = self.gl.ctx
        display = None if drawn_whole(tractogram) else DisplaySubset(tractogram)  # a big set: a subset
        drawn = tractogram if display is None else display.subset(display.count(MIN_BUDGET_SEGMENTS))
        vbo = ctx.buffer(np.ascontiguousarray(drawn.points, dtype=np.float32).tobytes())
        draws = DrawList()
        draws.update(ctx, drawn.offsets, None)
        vao = ctx.vertex_array(self._program("shaded_lines.glsl"), [(vbo, "3f", "in_position")])
        return _Fibers(fiber_set, vbo, draws, vao, drawn, display, drawn.n_streamlines if display else 0)

    def _upload_drawn(self, f: _Fibers, drawn: Any) -> None:
        assert self.gl is not None
        f.vao.release()
        f.vbo.release()
        f.vbo = self.gl.ctx.buffer(np.ascontiguousarray(drawn.points, dtype=np.float32).tobytes()
                                   if drawn.n_points else b"\0" * 12)
        f.vao = self.gl.ctx.vertex_array(self._program("shaded_lines.glsl"), [(f.vbo, "3f", "in_position")])
        f.drawn = drawn

    def _big_draws(self, f: _Fibers, view: View) -> None:
        """A big set's draw list for this frame: exactly the selection, or the prefix of the
        display order the image's budget allows (``touchframe.fibers.display_subset``)."""
        assert self.gl is not None
        mask = selection_mask(view, f.source)
        if mask is not None:
            if f.mask is None or not np.array_equal(mask, f.mask):
                self._upload_drawn(f, f.source.tractogram.subset(np.flatnonzero(mask)))
                f.mask, f.prefix = mask.copy(), 0
            f.draws.update(self.gl.ctx, f.drawn.offsets, None)
            return
        w, h = view.cyclopean.image_size
        scale = max(view.pixel_scale, 1e-9)
        still = f.display.count(budget_segments(int(w / scale), int(h / scale)))
        if f.mask is not None or still > f.prefix:
            self._upload_drawn(f, f.display.subset(still))
            f.mask, f.prefix = None, still
        count = max(1, int(still * MOVING_FRACTION)) if view.state.moving else still
        f.draws.update(self.gl.ctx, f.drawn.offsets[: min(count, f.prefix) + 1], None)

    @staticmethod
    def _release_item(item: _Mesh | _Fibers) -> None:
        item.vao.release()
        if isinstance(item, _Mesh):
            if item.buffer.owned:
                item.buffer.vbo.release()
        else:
            item.vbo.release()
            item.draws.release()

    # -- drawing ----------------------------------------------------------------------------

    def _set_camera(self, program: Any, view: View) -> None:
        matrices = view.uniform_bytes()
        for key in ("u_view", "u_proj"):
            if key in program:
                program[key].write(matrices[key])

    def _draw_mesh(self, mesh: _Mesh, view: View) -> None:
        import moderngl

        program = self._program("shaded_mesh.glsl")
        self._set_camera(program, view)
        light = self.lighting
        for key, value in (("u_ambient", light.ambient), ("u_diffuse", light.diffuse),
                           ("u_specular", light.specular), ("u_shininess", light.shininess)):
            program[key].value = value
        program["u_color"].value = tuple(mesh.source.color)
        mesh.vao.render(moderngl.TRIANGLES, vertices=mesh.buffer.vertex_count)

    def _draw_fibers(self, view: View) -> None:
        import moderngl

        assert self.gl is not None
        ctx = self.gl.ctx
        low, high = (float(v) for v in ctx.info["GL_ALIASED_LINE_WIDTH_RANGE"])
        ctx.line_width = min(max(self.line_width_px * view.pixel_scale, low), high)
        program = self._program("shaded_lines.glsl")
        self._set_camera(program, view)
        for f in self._fibers:
            if f.display is not None:
                self._big_draws(f, view)
            else:
                f.draws.update(ctx, f.source.tractogram.offsets, selection_mask(view, f.source))
            if not f.draws.count:
                continue
            program["u_color"].value = tuple(f.source.color)
            f.vao.render_indirect(f.draws.buffer, moderngl.LINE_STRIP, count=f.draws.count)
        ctx.line_width = 1.0
