"""The illustrative renderer, first passes: G-buffer, SSAO, screen-space hatching, B/W (thesis 3.2-3.3).

Passes (``PASSES``; ``renderers.passes.plan`` keeps those the scene needs, so a scene without
surfaces allocates no G-buffer, and one whose surfaces are all ``none``/``contour`` no AO
target):

- ``gbuffer``: every surface into ``gb_texel``, one RG32UI texel (``gbuffer_pack.glsl``): the
  linear view depth (the hatching rebuilds world xyz minus ``styles.gbuffer_origin`` from the
  pixel and the depth, ``gbuffer_world.glsl``) and the view normal turned to the eye
  (octahedral 12+12 bits) + object id, so a neighbour costs the hatching and SSAO one fetch; and
  ``gb_depth`` (which the fibers then clear and reuse among themselves). 8 + 4 B per render
  pixel (it was 16 + 8 + 4, and 4 more for a fiber depth buffer);
  ``renderers.illustrative.gbuffer`` decodes it on the CPU.
- ``slices``, ``stipple`` (only in frames with cutting planes; ``renderers.illustrative.slices``):
  the cut-away octant, the slice faces into the G-buffer (ids -1..-3) and ``slice``, the
  gray-matter dots into ``stipple``; the composition inks both.
- ``ssao``: ``ao`` from 16 samples on a screen-space disc of world radius R (``ssao`` below);
  where a surface has the ``stipple`` style, also its AO-guided dots (``stipple_surface.glsl``),
  written as ao = 255, which a surface's AO never is (at most 254): the ink pass inks them.
- ``hatching``, the ink pass (``hatching.glsl``), straight into the output: the plane-crossing
  test (a first layer on every hatched surface, a second (cross) layer where AO <
  ``cross_below``, a third where AO < ``dark_below``, strokes widened where AO is dark);
  stipples for ``stipple`` surfaces; the silhouettes (id, depth or normal jumps between
  4-neighbours) from the same 4 fetched neighbours; and the composition: fibers over slices over
  the surface's ink over paper. ``silhouettes`` is the same program for scenes where nothing is
  hatched (no AO, no strokes).

Why one ink pass, and why every optional part is a ``#define``: on llvmpipe, what a full-screen
pass costs is its setup plus every instruction every fragment executes; a branch skips nothing
(880x720, a 16-fetch body: run always 12.4 ms, behind an ``if`` never taken 13.0, behind a loop
of 0 iterations 12.4, against 0.7 for a constant colour). The composition as a pass of its own
cost 4.3 ms (x5.7 the trivial pass) for what is a few instructions at the end of the ink pass;
the hatching ran the surface stipples' hashing on every pixel (8 of its 39 ms; now in the SSAO
pass, ``stipple_surface.glsl``), a second silhouette ring, 4 fetched diagonals and 25 fiber
fetches (now one bilinear fetch of a 6x6-block fiber coverage, ``fibers_coverage.glsl``).
Measured on the sample (880x720, ssaa 1, ``touchframe bench render``): hatching 32.8 + compose
4.3 ms (x2.5 and x5.7 their floors) before, the ink pass 17.2 ms (x1.32 of the 16-fetch pass)
after; the frame 117.7 -> 98.9 ms.

Styles per surface and object, distance functions, far-away scenes: ``renderers.illustrative.styles``.

SSAO (``ssao``), per fragment p with view depth z, normal n, over samples q_i, i = 1..16, on
a disc of radius r = R * f_px / z pixels (a world radius R, so AO does not change with zoom):

    AO(p) = clamp(1 - s / 16 * sum_i  g(dz_i) * clamp(1 - n . n_i, 0, 1),  0, 1)
    dz_i  = z - z_i                      (> 0: the sample is nearer the eye)
    g(dz) = clamp(2 - dz / R, 0, 1) if dz > 1e-3 z else 0

The depth term says "something is in front of me nearby" (fading out beyond R so a far
foreground object casts no halo); the normal term says "and it faces another way", so a tilted
flat face, whose samples are nearer on one side, does not occlude itself (n . n_i = 1), while
a 90 degree crease counts fully (n . n_i = 0). No blur: the samples are one fixed Vogel
spiral for every pixel, so AO is smooth (banded at worst), never noisy. AO is the only
lighting: it chooses where the cross-hatching layer goes.

Line spacing tied to zoom: the plane spacing in mm is ``spacing_px`` times the size of a
pixel in the plane through the scene centre, 2 D / (P[1][1] H) (D eye distance, P the
projection, H the image height in render px; tiles share it), so strokes keep their pixel
spacing at every zoom and on every tile. Widths are in image pixels, times the supersampling.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from renderers.base import (
    MemoryEntry,
    RendererError,
    RenderScene,
    SimpleMeshBuffer,
    TriangleMesh,
    VolumeSurface,
    reuse_uploads,
)
from renderers.bench import pass_scope
from renderers.gl import SAMPLER_UNITS, GLContext
from renderers.illustrative import fibers as fiber_passes
from renderers.illustrative import gbuffer as gbuffer_layout
from renderers.illustrative import slices as slice_passes
from renderers.illustrative.fibers import FiberStyle
from renderers.illustrative.slices import StippleStyle
from renderers.illustrative.styles import (
    DISTANCES,
    INKED,
    MAX_OBJECTS,
    MAX_WIDTH_PX,
    STYLE_CODES,
    HatchStyle,
    gbuffer_origin,
    hatch_uniforms,
    layer_uniforms,
    stroke_radii,
    surface_styles,
)
from renderers.mesh_normal import LAYOUT_DESCRIPTION
from renderers.passes import PassSpec, plan
from renderers.shaders import GLSL_DIR, ShaderSource
from renderers.surfaces import surface_buffer
from renderers.view import View

SHADERS = ShaderSource((Path(__file__).resolve().parent / "glsl", GLSL_DIR))
__all__ = ["MAX_OBJECTS", "MAX_WIDTH_PX", "PASSES", "STYLE_CODES", "HatchStyle", "IllustrativeRenderer",
           "SsaoStyle"]


def _hatched(scene: RenderScene) -> bool:
    """Some surface gets ink inside (strokes or dots): needs AO and the hatching pass; an
    unknown style is drawn as ``cross``."""
    return any(s.hatching in INKED or s.hatching not in STYLE_CODES for s in scene.surfaces)


def _unhatched_only(scene: RenderScene) -> bool:
    return bool(scene.surfaces) and not _hatched(scene)


G = ("gb_texel",)
PASSES = (
    PassSpec("paper", "", lambda scene: not scene.surfaces and not fiber_passes.needed(scene),
             writes=("color",),
             why="nothing to draw: clear to paper"),
    PassSpec("gbuffer", "gbuffer.glsl", lambda scene: bool(scene.surfaces),
             writes=(*G, "gb_depth"), uniforms=("u_view", "u_proj", "u_object_id"),
             why="deferred shading: position, normal, id of the nearest surface"),
    # -- cutting planes (renderers/illustrative/slices.py): run only in frames with planes ------
    PassSpec("slices", "slices.glsl", slice_passes.needed, reads=G, writes=(*G, "slice", "gb_depth"),
             uniforms=("u_view", "u_proj", "u_volume", "u_volume_tex", "u_side", "u_line_px"),
             why="slice faces of the cut from the context volume: inside white, iso-line black"),
    PassSpec("stipple", "stipple.glsl", slice_passes.stipples_needed, reads=("slice",), writes=("stipple",),
             uniforms=("u_view", "u_proj", "u_slice", "u_viewport", "u_radius_px"),
             why="gray-matter stipples from recursive Wang tiles (CPU walk, instanced dots)"),
    # -- end cutting planes ----------------------------------------------------------------------
    # -- fibers (renderers/illustrative/fibers.py): strips with depth-dependent halos --------
    PassSpec("fibers", "fibers.glsl", fiber_passes.needed, writes=("fiber_color", "gb_depth"),
             uniforms=("u_view", "u_proj", "u_viewport", "u_core_px", "u_total_px", "u_depth", "u_push",
                       "u_color"),
             why="streamlines as view-facing strips: core + halo pushed back with distance from the line"),
    # -- end fibers ------------------------------------------------------------------------------
    PassSpec("ssao", "ssao.glsl", _hatched, reads=G, writes=("ao",),
             uniforms=("u_radius_mm", "u_px_per_mm", "u_max_radius_px", "u_strength"),
             why="ambient occlusion, the only lighting (guides cross-hatching)"),
    PassSpec("hatching", "hatching.glsl", _hatched, reads=(*G, "ao"), writes=("color",),
             uniforms=("u_layer", "u_cross_below", "u_style", "u_width", "u_gb_ray", "u_paper"),
             why="the ink pass: plane-crossing strokes, stipples, silhouettes, fibers and slices on paper"),
    PassSpec("silhouettes", "hatching.glsl", _unhatched_only, reads=G, writes=("color",),
             uniforms=("u_paper", "u_edge_px", "u_depth_jump", "u_crease_cos"),
             why="the ink pass without strokes: no surface is hatched"),
    PassSpec("fibers_paper", "fibers_paper.glsl", fiber_passes.fibers_only, reads=("fiber_color",),
             writes=("color",), uniforms=("u_paper",),
             why="fibers without surfaces: cores and halos on paper"),
)


@dataclass(frozen=True)
class SsaoStyle:
    radius: float = 0.04
    """Disc radius R as a fraction of the scene's bounding radius (mm = radius * bounds.radius)."""
    max_radius_px: int = 32
    """Cap on the disc in render pixels: also the tile overlap."""
    strength: float = 2.0
    samples: int = 16
    """Vogel-spiral samples per pixel (the shader's ``SAMPLES``); 16 measured in renderers.trades."""


@dataclass
class _Mesh:
    source: VolumeSurface | TriangleMesh
    buffer: SimpleMeshBuffer
    vao: Any
    object_id: int


@dataclass
class IllustrativeRenderer:
    """``renderers.base.Renderer`` in pen and ink; see the module docstring."""

    name: str = "illustrative"
    output: str = "auto"
    """``auto``: the one-channel ``ink`` target for a gray picture, else ``color``; ``ink`` or
    ``color`` force one (``renderers.illustrative.output``; the frame expands ``ink`` to RGB)."""

    @property
    def output_targets(self) -> tuple[str, ...]:
        from renderers.illustrative.output import output_targets  # read live: the fiber style may change

        return output_targets(self)

    overlap_px: int = SsaoStyle.max_radius_px + 2 * MAX_WIDTH_PX
    hatch: HatchStyle | None = None
    """The base style; None: from the scene file's ``[style]`` (``HatchStyle.from_scene``)."""
    styles: dict[str, HatchStyle] = field(default_factory=dict)
    """Surface name -> its own style (objects otherwise get ``styles.object_style``)."""
    base_style: HatchStyle = field(default_factory=HatchStyle)
    """``hatch`` or the scene's, set by ``prepare``."""
    ssao: SsaoStyle = field(default_factory=SsaoStyle)
    fibers: FiberStyle = field(default_factory=FiberStyle)
    stipple: StippleStyle = field(default_factory=StippleStyle)
    """Gray-matter stipple size and density (read every frame; ``slices.py``)."""
    """Fiber lines, halos, end points and their effect on the context (read every frame)."""
    position_bits: int = 32
    """32: the ``gb_texel``'s view depth is float32; 16: ``gb_texel16`` (the depth rounded to float16,
    the same bytes), only to measure
    the misplaced, broken strokes that 32 bits avoid (``renderers.trades``)."""
    pass_timer: Any = None
    """Set by ``touchframe bench render``: each pass runs inside ``pass_timer(name)``."""
    pass_floors: dict[str, str] = field(default_factory=lambda: {
        "gbuffer": "depth", "ssao": "fetch16", "hatching": "fetch16", "silhouettes": "fetch16"})
    """The bench's floor each pass stands on: geometry -> a depth-only draw of the same mesh;
    screen-space passes with ~16 fetches per pixel -> the 16-fetch pass."""
    warnings: list[str] = field(default_factory=list)
    gl: GLContext | None = None
    scene: RenderScene | None = None
    passes: list[PassSpec] = field(default_factory=list)
    size: tuple[int, int] = (0, 0)
    _meshes: list[_Mesh] = field(default_factory=list)
    _programs: dict[tuple[Any, ...], Any] = field(default_factory=dict)
    _quad: dict[str, Any] = field(default_factory=dict)
    _fiber_sets: list[Any] = field(default_factory=list)
    _slices: Any = None
    """``renderers.illustrative.slices.SliceState``: volumes, cut variants, stipple buffers."""
    """``renderers.illustrative.fibers.FiberBuffers`` per drawn fiber set."""

    # -- contract ---------------------------------------------------------------------------

    def prepare(self, gl: GLContext, scene: RenderScene) -> None:
        """Upload the scene's surfaces; those already uploaded for the same input are kept."""
        if self.gl is not None and self.gl is not gl:
            self.release()
        if len(scene.surfaces) >= MAX_OBJECTS:
            raise RendererError(f"illustrative renderer: at most {MAX_OBJECTS - 1} surfaces, "
                                f"got {len(scene.surfaces)}")
        self.gl, self.scene = gl, scene
        self.base_style = self.hatch if self.hatch is not None else HatchStyle.from_scene(scene.style)
        if self.base_style.distance not in DISTANCES:
            raise RendererError(f"hatching distance {self.base_style.distance!r} is not one of "
                                f"{', '.join(DISTANCES)}")
        self.passes = self._planned(scene)
        fiber_passes.prepare(self)  # fiber buffers, kept for the same sets (fibers.py)
        for s in scene.surfaces:
            if s.hatching not in STYLE_CODES:
                self.warnings.append(f"surface {s.name!r}: hatching {s.hatching!r} is not one of "
                                     f"{', '.join(STYLE_CODES)}; drawn as 'cross'")
        self._meshes = reuse_uploads(self._meshes, scene.surfaces, self._make_mesh, self._release_mesh)
        index = {id(surface): i for i, surface in enumerate(scene.surfaces)}
        for mesh in self._meshes:
            mesh.object_id = index[id(mesh.source)] + 1  # ids follow the scene's surfaces

    def resize(self, width: int, height: int) -> None:
        self.size = (width, height)  # targets are the frame's table's, dropped by its resize

    def render(self, view: View, framebuffer: Any) -> None:
        if self.gl is None or self.scene is None:
            raise RendererError("render() before prepare()")
        for spec in self.passes:
            with pass_scope(self, spec.name):
                getattr(self, f"_pass_{spec.name}")(view, framebuffer)

    def memory(self) -> list[MemoryEntry]:
        entries = []
        for m in self._meshes:
            owner = "own" if m.buffer.owned else "extractor's cache"
            entries.append(MemoryEntry(f"mesh:{m.source.name}", "buffer", m.buffer.nbytes,
                                       f"{m.buffer.vertex_count // 3} triangles, {LAYOUT_DESCRIPTION} "
                                       f"({owner})"))
        if self.gl is not None and any(not m.buffer.owned for m in self._meshes):
            from renderers.isosurface import cache_memory

            entries += [e for e in cache_memory(self.gl.ctx) if ":mesh(" not in e.name]
        entries += fiber_passes.memory(self)
        entries += slice_passes.memory(self)
        return entries

    def release(self) -> None:
        fiber_passes.release(self)
        slice_passes.release(self)
        for mesh in self._meshes:
            self._release_mesh(mesh)
        for vao in self._quad.values():
            vao.release()
        for program in self._programs.values():
            program.release()
        self._meshes, self._programs, self._quad = [], {}, {}
        self.gl = self.scene = None

    # -- building ---------------------------------------------------------------------------

    def _planned(self, scene: RenderScene) -> list[PassSpec]:
        """``plan`` of ``PASSES``, with ``gb_texel16`` for ``gb_texel`` at 16 bits, ``fiber_ink``
        for ``fiber_color`` in a monochrome scene, the output target for ``color``, and
        ``fiber_near`` for the fibers when strokes thin or gray around them, so the plan and
        ``--memory`` name the targets really made."""
        from dataclasses import replace

        kept = plan(PASSES, scene, given=())
        swap = {"gb_texel": self._position_target(), "fiber_color": fiber_passes.fiber_target(self),
                "color": self.output_targets[0]}
        near = ("fiber_near",) if fiber_passes.thins(scene, self.fibers) else ()
        return [replace(p, reads=tuple(swap.get(t, t) for t in p.reads),
                        writes=tuple(swap.get(t, t) for t in p.writes) + (near if p.name == "fibers" else ()))
                for p in kept]

    def _position_target(self) -> str:
        if self.position_bits not in (16, 32):
            raise RendererError(f"position_bits must be 16 or 32, got {self.position_bits}")
        return "gb_texel" if self.position_bits == 32 else "gb_texel16"

    def _gb_half(self) -> int:
        """``GB_HALF`` of ``gbuffer_pack.glsl``: 1 when the writers round the depth to float16."""
        return int(self._position_target() == "gb_texel16")

    def _defines(self, name: str, hatched: int, taps: int) -> dict[str, object]:
        """The ``#define``s that pick a program's variant: compiled in, not uniforms, so loops
        have constant bounds (SSAO samples, the fiber coverage's ``taps``) and the distance
        function is no run-time switch. The stroke width is a uniform: the ink pass extrapolates
        its ring to any width."""
        if name == "gbuffer.glsl":
            return {"GB_HALF": self._gb_half()}
        if name == "ssao.glsl":
            return {"SAMPLES": self.ssao.samples, "STIPPLED": self._stippled()}
        if name.startswith("fibers"):
            return fiber_passes.program_defines(self, taps)  # fibers.py
        if name == "hatching.glsl":
            fibers = fiber_passes.context_define(self)
            rg = fibers > 0 and fiber_passes.fiber_target(self) == "fiber_ink"
            return {"DISTANCE": DISTANCES[self.base_style.distance] if hatched else 0, "HATCHED": hatched,
                    "STIPPLED": hatched and self._stippled(), "FIBERS": fibers, "FIBER_RG": int(rg),
                    "SLICES": slice_passes.compose_define(self)}  # cutting planes (slices.py)
        return {}

    def _program(self, name: str, hatched: int = 1, taps: int = 1) -> Any:
        """One program per (file, defines), compiled on first use and cached."""
        defines = self._defines(name, hatched, taps)
        key = (name, *sorted(defines.items()))
        if key not in self._programs:
            assert self.gl is not None
            self._programs[key] = SHADERS.program(self.gl.ctx, name, defines or None)
        return self._programs[key]

    def _fullscreen(self, name: str, hatched: int = 1, taps: int = 1) -> tuple[Any, Any]:
        program = self._program(name, hatched, taps)
        key = f"{name}:{sorted(self._defines(name, hatched, taps).items())}"
        if key not in self._quad:
            assert self.gl is not None
            self._quad[key] = self.gl.ctx.vertex_array(program, [])
        return program, self._quad[key]

    def _make_mesh(self, surface: VolumeSurface | TriangleMesh) -> _Mesh | None:
        assert self.gl is not None
        buffer = surface_buffer(self.gl, surface, self.warnings)
        if buffer is None:
            return None
        vao = self.gl.ctx.vertex_array(self._program("gbuffer.glsl"),
                                       [(buffer.vbo, buffer.layout, "in_position", "in_normal")])
        return _Mesh(surface, buffer, vao, 0)

    @staticmethod
    def _release_mesh(mesh: _Mesh) -> None:
        mesh.vao.release()
        if mesh.buffer.owned:
            mesh.buffer.vbo.release()

    # -- passes -----------------------------------------------------------------------------

    def _bind(self, program: Any, uniform_target: dict[str, str]) -> None:
        assert self.gl is not None
        for uniform, target in uniform_target.items():
            if uniform in program:
                unit = SAMPLER_UNITS[target]
                self.gl.targets.get(target).use(location=unit)
                program[uniform].value = unit

    @staticmethod
    def _set(program: Any, **values: Any) -> None:
        for key, value in values.items():
            if key in program:
                program[key].value = value

    def _target_fbo(self, names: tuple[str, ...], view: View) -> Any:
        import moderngl

        assert self.gl is not None
        fbo = self.gl.targets.framebuffer(names)
        fbo.use()
        fbo.viewport = view.gl_viewport
        self.gl.ctx.disable(moderngl.DEPTH_TEST | moderngl.BLEND | moderngl.CULL_FACE)
        return fbo

    def _pass_paper(self, view: View, framebuffer: Any) -> None:
        assert self.scene is not None
        framebuffer.use()
        framebuffer.viewport = view.gl_viewport
        framebuffer.clear(*self.scene.background, 1.0)

    def _pass_gbuffer(self, view: View, framebuffer: Any) -> None:
        import moderngl

        assert self.gl is not None
        fbo = self._target_fbo((self._position_target(), "gb_depth"), view)
        fbo.clear(0.0, 0.0, 0.0, 0.0, depth=1.0)
        ctx = self.gl.ctx
        ctx.enable(moderngl.DEPTH_TEST)
        ctx.depth_mask = True
        program, vao_of = slice_passes.gbuffer_program(self, view)  # the CUT variant with planes
        assert self.scene is not None
        origin = gbuffer_origin(self.scene.bounds.center)
        shifted = gbuffer_layout.origin_view_matrix(view, origin)  # u_view of the world minus origin
        program["u_view"].write(np.ascontiguousarray(shifted.T, np.float32).tobytes())
        program["u_proj"].write(view.uniform_bytes()["u_proj"])
        self._set(program, u_origin=tuple(float(c) for c in origin),
                  u_gb_ray=gbuffer_layout.world_uniforms(view, origin)["u_gb_ray"])  # the facing test
        for mesh in self._meshes:
            program["u_object_id"].value = float(mesh.object_id)
            vao_of(mesh).render(moderngl.TRIANGLES, vertices=mesh.buffer.vertex_count)
        ctx.disable(moderngl.DEPTH_TEST)

    def _px_per_mm_at_unit_depth(self, view: View) -> float:
        """Render pixels per mm at view depth 1 mm (scale with 1 / depth)."""
        return float(view.proj_matrix[1, 1]) * view.height / 2.0

    def _pass_ssao(self, view: View, framebuffer: Any) -> None:
        import moderngl

        assert self.scene is not None
        self._target_fbo(("ao",), view)
        program, vao = self._fullscreen("ssao.glsl")
        self._bind(program, {"u_gbuffer": self._position_target()})
        s = self.ssao
        self._set(program, u_radius_mm=s.radius * self.scene.bounds.radius,
                  u_px_per_mm=self._px_per_mm_at_unit_depth(view),
                  u_max_radius_px=float(s.max_radius_px), u_strength=s.strength)
        if self._stippled():  # the dots of 'stipple' surfaces (stipple_surface.glsl)
            self._write_uniforms(program, self._style_values(view))
        vao.render(moderngl.TRIANGLES, vertices=3)

    def _stippled(self) -> int:
        """``STIPPLED``: some surface has the ``stipple`` style (the SSAO pass draws its dots)."""
        return int(any(m.source.hatching == "stipple" for m in self._meshes))

    def _style_values(self, view: View) -> dict[str, Any]:
        """The uniforms the SSAO and ink passes take from the styles (``styles.py``) this frame."""
        assert self.scene is not None
        chosen = surface_styles(self.base_style, [m.source for m in self._meshes], self.styles)
        styles = {m.object_id: (m.source.hatching, st) for m, st in zip(self._meshes, chosen, strict=True)}
        b = self.scene.bounds
        values = hatch_uniforms(self.base_style, styles, b.center, b.radius, self._mm_per_image_px(view),
                                view.pixel_scale)
        values.update(gbuffer_layout.world_uniforms(view, gbuffer_origin(b.center)))  # gbuffer_world.glsl
        values.update(layer_uniforms(values, view, b.center))  # DISTANCE 0: the layers in view space
        values.update(u_edge_px=max(1, round(view.pixel_scale)),
                      u_paper=tuple(float(c) for c in self.scene.background[:3]))
        # view -> world is R^T: R's rows written row-major are R^T's columns, as GLSL reads a mat3
        values["u_view_to_world"] = np.ascontiguousarray(view.view_matrix[:3, :3], np.float32).tobytes()
        return values

    @staticmethod
    def _write_uniforms(program: Any, values: dict[str, Any]) -> None:
        """Set those of ``values`` the program has (arrays cut to the program's length, bytes
        written as they are)."""
        for key, value in values.items():
            if key not in program:
                continue
            if isinstance(value, bytes):
                program[key].write(value)
            elif isinstance(value, np.ndarray):
                uniform = program[key]
                dtype = np.int32 if value.dtype.kind == "i" else np.float32
                uniform.write(np.ascontiguousarray(value[:uniform.array_length], dtype).tobytes())
            else:
                program[key].value = value

    def line_spacing_mm(self, view: View) -> float:
        """Plane spacing in mm: ``spacing_px`` image pixels in the plane through the centre."""
        return self.base_style.spacing_px * self._mm_per_image_px(view)

    def _mm_per_image_px(self, view: View) -> float:
        return view.pixel_scale * view.projection.distance / self._px_per_mm_at_unit_depth(view)

    def _pass_hatching(self, view: View, framebuffer: Any, hatched: int = 1) -> None:
        import moderngl

        assert self.gl is not None and self.scene is not None
        framebuffer.use()
        framebuffer.viewport = view.gl_viewport
        self.gl.ctx.disable(moderngl.DEPTH_TEST | moderngl.BLEND | moderngl.CULL_FACE)
        base = self.base_style
        stroke_radii(base, view.pixel_scale)  # a one-line error before any GL work
        program, vao = self._fullscreen("hatching.glsl", hatched)
        self._bind(program, {"u_gbuffer": self._position_target(), "u_ao": "ao"})
        self._bind(program, slice_passes.compose_targets(self))  # cutting planes (slices.py)
        if fiber_passes.context_define(self):  # fibers: covered pixels, thinning (fibers.py)
            fiber_passes.context_uniforms(self, program, view)
        self._write_uniforms(program, self._style_values(view))
        vao.render(moderngl.TRIANGLES, vertices=3)

    def _pass_silhouettes(self, view: View, framebuffer: Any) -> None:
        self._pass_hatching(view, framebuffer, hatched=0)

    # -- cutting planes (renderers/illustrative/slices.py) ---------------------------------------

    def _pass_slices(self, view: View, framebuffer: Any) -> None:
        slice_passes.pass_slices(self, view)

    def _pass_stipple(self, view: View, framebuffer: Any) -> None:
        slice_passes.pass_stipple(self, view)

    # -- fibers (renderers/illustrative/fibers.py) ---------------------------------------------

    def _pass_fibers(self, view: View, framebuffer: Any) -> None:
        fiber_passes.pass_fibers(self, view)

    def _pass_fibers_paper(self, view: View, framebuffer: Any) -> None:
        fiber_passes.pass_fibers_paper(self, view, framebuffer)
