"""The illustrative renderer, first passes: G-buffer, SSAO, screen-space hatching, B/W (thesis 3.2-3.3).

Passes (``PASSES``; ``renderers.passes.plan`` keeps those the scene needs, so a scene without
surfaces allocates no G-buffer, and one whose surfaces are all ``none``/``contour`` no AO
target):

- ``gbuffer``: every surface into ``gb_texel``, one RG32UI texel (``gbuffer_pack.glsl``): the
  linear view depth (the hatching rebuilds world xyz minus ``styles.gbuffer_origin`` from the
  pixel and the depth, ``gbuffer_world.glsl``) and the view normal turned to the eye
  (octahedral 12+12 bits) + object id, so a neighbour costs the hatching and SSAO one fetch; and
  ``gb_depth`` (which the fibers then clear and reuse among themselves). 8 + 4 B per render
  pixel;
  ``renderers.illustrative.gbuffer`` decodes it on the CPU.
- ``slices``, ``stipple`` (only in frames with cutting planes; ``renderers.illustrative.slices``):
  the cut-away octant, the slice faces into the G-buffer (ids -1..-3) and ``slice``, the
  gray-matter dots (or an anatomy volume's, denser where brighter) into ``stipple``; the
  composition inks both.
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
pass costs is its setup plus every instruction every fragment executes, and a branch skips
nothing (a 16-fetch body behind an ``if`` never taken costs what it costs run always). So the
composition is a few instructions at the end of the ink pass, not a pass of its own; the surface
stipples' hashing runs in the SSAO pass only where a surface stipples
(``stipple_surface.glsl``); and the fibers are one bilinear fetch of a 6x6-block coverage
(``fibers_coverage.glsl``), not a fetch per fiber pixel around each fragment.

Styles per surface and object, distance functions, far-away scenes: ``renderers.illustrative.styles``.

Inner boundaries: every pass draws through one ``PassContext`` (``context.py``: the program
cache, samplers, uniforms, targets); the fibers and the cutting planes are objects of their own
(``fiber_layer``, ``slice_layer``) that own their GPU state and passes and get what they need as
arguments. Each row of ``PASSES`` names its programs, the ``#define`` values it may be compiled
with and the uniforms those variants declare; tests/test_pass_uniforms.py checks the rows against
the GLSL without a GPU, and under test the context refuses an undeclared uniform or variant.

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

Stereo (``touchframe render --anaglyph``): the frame renders each eye with a ``View`` that
carries its cyclopean (centre-eye) view, and every camera-dependent choice reads that one: the
cut and its stipples (``slices.py``), the plane spacing (``_mm_per_image_px``). The hatching
planes are fixed in the world (``styles.layer_uniforms``), so the strokes of both eyes lie on the
same surface points and fuse at the surface's depth; the fiber level and subset come from the
frame's ``FrameState``, one for both eyes. Per eye by nature: the silhouettes and the
screen-space AO (so the cross layer's edge where AO meets ``cross_below`` may move a little).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field, replace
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
from renderers.gl import GLContext
from renderers.illustrative import fibers, slices
from renderers.illustrative import gbuffer as gbuffer_layout
from renderers.illustrative.context import PassContext
from renderers.illustrative.fiber_style import CONTEXT_MODES, FiberStyle
from renderers.illustrative.fibers import FiberLayer, fiber_target
from renderers.illustrative.output import output_targets
from renderers.illustrative.slices import COMPOSE_LEVELS, AnatomyTone, SliceLayer, StippleStyle
from renderers.illustrative.styles import (
    DISTANCES,
    INKED,
    MAX_OBJECTS,
    MAX_WIDTH_PX,
    STYLE_CODES,
    HatchStyle,
    frame_uniforms,
    gbuffer_origin,
    stroke_radii,
    surface_styles,
)
from renderers.mesh_normal import LAYOUT_DESCRIPTION, VERTEX_BYTES
from renderers.passes import ANY_COUNT, PassSpec, plan
from renderers.shaders import GLSL_DIR, ShaderSource
from renderers.surfaces import surface_buffer
from renderers.view import View
from touchframe.instrument import NULL, Observer, pass_stage

SHADERS = ShaderSource((Path(__file__).resolve().parent / "glsl", GLSL_DIR))
__all__ = ["MAX_OBJECTS", "MAX_WIDTH_PX", "PASSES", "SHADERS", "STYLE_CODES", "HatchStyle",
           "IllustrativeRenderer", "MovingStyle", "SsaoStyle"]


def _hatched(scene: RenderScene) -> bool:
    """Some surface gets ink inside (strokes or dots): needs AO and the hatching pass; an
    unknown style is drawn as ``cross``."""
    return any(s.hatching in INKED or s.hatching not in STYLE_CODES for s in scene.surfaces)


def _unhatched_only(scene: RenderScene) -> bool:
    return bool(scene.surfaces) and not _hatched(scene)


DRAW_CHUNK = 3 * 32768
"""Vertices per draw call of a mesh in the G-buffer pass. moderngl holds the GIL through a
call, and on a software rasterizer the vertex work of a big mesh runs inside it: one call for
the whole brain keeps the explorer's window thread (its input, its 2-D previews) waiting for the
whole pass. Between chunks the window thread gets its turn; the triangles and their order, so
the pixels, are the same."""
G = ("gb_texel",)
BITS = (0, 1)
"""An on/off ``#define``."""
INK_VARIANTS = {"MAX_OBJECTS": (MAX_OBJECTS,), "FIBERS": (0, *CONTEXT_MODES.values()), "FIBER_RG": BITS,
                "SLICES": COMPOSE_LEVELS}
"""What the ink pass compiles in for the fibers and the slices, with or without strokes."""
INK_UNIFORMS = ("u_gbuffer", "u_paper", "u_edge_px", "u_depth_jump", "u_crease_cos", "u_gb_ray", "u_gb_eye",
                "u_view_to_world", "u_fiber", "u_fiber_near", "u_fiber_near_scale", "u_fiber_vanish",
                "u_fiber_gray", "u_slice", "u_stipple")
"""The ink pass's uniforms with or without strokes: silhouettes, G-buffer rays, fibers, slices."""
PASSES = (
    PassSpec("paper", "", lambda scene: not scene.surfaces and not fibers.needed(scene),
             writes=("color",),
             why="nothing to draw: clear to paper"),
    PassSpec("gbuffer", "gbuffer.glsl", lambda scene: bool(scene.surfaces),
             writes=(*G, "gb_depth"), variants={"GB_HALF": BITS, "CUT": BITS},
             uniforms=("u_view", "u_proj", "u_origin", "u_object_id", "u_gb_ray", "u_gb_eye",
                       "u_view_to_world", "u_cut_point", "u_cut_side", "u_cut"),
             why="deferred shading: position, normal, id of the nearest surface"),
    PassSpec("slices", "slices.glsl", slices.needed, reads=G, writes=(*G, "slice", "gb_depth"),
             variants={"GB_HALF": BITS, "GRAY": BITS},
             uniforms=("u_view", "u_proj", "u_volume", "u_volume_tex", "u_gray", "u_gray_tex", "u_side",
                       "u_line_px"),
             why="slice faces of the cut from the context volume: inside white, iso-line black"),
    PassSpec("stipple", "stipple.glsl", slices.stipples_needed, reads=("slice",), writes=("stipple",),
             variants={"GB_HALF": BITS, "ANATOMY": BITS},
             uniforms=("u_view", "u_proj", "u_slice", "u_viewport", "u_radius_px", "u_gray", "u_gray_tex",
                       "u_anatomy", "u_anatomy_tex", "u_gamma"),
             why="gray-matter stipples, or an anatomy's by its intensity, from recursive Wang tiles (CPU "
                 "walk, instanced dots)"),
    PassSpec("fibers", "fibers.glsl", fibers.needed, writes=("fiber_color", "gb_depth"),
             programs=("fibers_ends.glsl", "fibers_coverage.glsl"),
             variants={"SURFACES": BITS, "FIBER_RG": BITS, "TAPS": ANY_COUNT},
             uniforms=("u_view", "u_proj", "u_gbuffer", "u_viewport", "u_core_px", "u_total_px", "u_depth",
                       "u_push", "u_color", "u_paper", "u_dot_px", "u_dot_mm", "u_rim", "u_lift_mm",
                       "u_fiber"),
             why="streamlines as view-facing strips: core + halo pushed back with distance from the line"),
    PassSpec("ssao", "ssao.glsl", _hatched, reads=G, writes=("ao",),
             variants={"SAMPLES": ANY_COUNT, "STIPPLED": BITS, "MAX_OBJECTS": (MAX_OBJECTS,)},
             uniforms=("u_gbuffer", "u_radius_mm", "u_px_per_mm", "u_max_radius_px", "u_strength", "u_object",
                       "u_centre", "u_dot_mm", "u_stipple_base", "u_stipple_gain", "u_gb_ray", "u_gb_eye",
                       "u_view_to_world"),
             why="ambient occlusion, the only lighting (guides cross-hatching)"),
    PassSpec("hatching", "hatching.glsl", _hatched, reads=(*G, "ao"), writes=("color",),
             variants={"DISTANCE": tuple(DISTANCES.values()), "HATCHED": (1,), "STIPPLED": BITS,
                       **INK_VARIANTS},
             uniforms=(*INK_UNIFORMS, "u_ao", "u_object", "u_width", "u_wide", "u_wide_below", "u_layer",
                       "u_plane", "u_axis", "u_offset", "u_bend_mm", "u_inv_spacing", "u_centre"),
             why="the ink pass: plane-crossing strokes, stipples, silhouettes, fibers and slices on paper"),
    PassSpec("silhouettes", "hatching.glsl", _unhatched_only, reads=G, writes=("color",),
             variants={"DISTANCE": (0,), "HATCHED": (0,), "STIPPLED": (0,), **INK_VARIANTS},
             uniforms=INK_UNIFORMS,
             why="the ink pass without strokes: no surface is hatched"),
    PassSpec("fibers_paper", "fibers_paper.glsl", fibers.fibers_only, reads=("fiber_color",),
             writes=("color",), variants={"SURFACES": (0,), "FIBER_RG": BITS},
             uniforms=("u_fiber", "u_paper"),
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
    """Vogel-spiral samples per pixel (the shader's ``SAMPLES``); 16 measured in
    ``touchframe bench tradeoffs``."""


@dataclass(frozen=True)
class MovingStyle:
    """What a frame drawn while the view moves (``FrameState.moving``: a hand is on the
    screen) draws with less: the eye follows the motion, not the texture, and the still frame
    with everything comes when the hand stops. Each field is a knob of ``touchframe bench
    tradeoffs`` (trade ``moving_detail``), measured against the same frame drawn with the still
    frame's styles; None or 1 keeps the still frame's. A print and a golden are never moving, so
    they never see these."""

    ssao_samples: int | None = None
    """SSAO samples per pixel while moving (None: ``SsaoStyle.samples``)."""
    stipple_density: float = 0.0
    """Gray-matter and anatomy stipples while moving, relative to the still frame's (0: none).
    None while moving: at the explorer's moving size the pass drops from ~2.7 to ~0.4 ms and the
    picture moves by 0.18 of 255 levels (ink IoU 0.99); fewer SSAO samples and no halos save
    1-2 ms each but change 7-12 % of the ink, so they stay the still frame's."""
    halo_px: float | None = None
    """Fiber halo width while moving (None: the still frame's; 0: cores only)."""


@dataclass
class _Mesh:
    source: VolumeSurface | TriangleMesh
    buffer: SimpleMeshBuffer
    vao: Any
    object_id: int
    index: Any = None
    """The index buffer when the mesh is drawn indexed (``IllustrativeRenderer.index_meshes``):
    ``buffer`` then holds the distinct vertices and its ``vertex_count`` is the index count."""

    def vertex_array(self, ctx: Any, program: Any) -> Any:
        """A vertex array of the mesh for ``program`` (the G-buffer's, or its ``CUT`` variant)."""
        content = [(self.buffer.vbo, self.buffer.layout, "in_position", "in_normal")]
        if self.index is None:
            return ctx.vertex_array(program, content)
        return ctx.vertex_array(program, content, index_buffer=self.index, index_element_size=4)


@dataclass
class IllustrativeRenderer:
    """``renderers.base.Renderer`` in pen and ink; see the module docstring."""

    name: str = "illustrative"
    output: str = "auto"
    """``auto``: the one-channel ``ink`` target for a gray picture, else ``color``; ``ink`` or
    ``color`` force one (``renderers.illustrative.output``; the frame expands ``ink`` to RGB)."""

    overlap_px: int = SsaoStyle.max_radius_px + 2 * MAX_WIDTH_PX
    hatch: HatchStyle | None = None
    """The base style; None: from the scene file's ``[style]`` (``HatchStyle.from_scene``)."""
    styles: dict[str, HatchStyle] = field(default_factory=dict)
    """Surface name -> its own style (objects otherwise get ``styles.object_style``)."""
    base_style: HatchStyle = field(default_factory=HatchStyle)
    """``hatch`` or the scene's, set by ``prepare``."""
    ssao: SsaoStyle = field(default_factory=SsaoStyle)
    fibers: FiberStyle = field(default_factory=FiberStyle)
    """Fiber lines, halos, end points and their effect on the context (read every frame; ``fibers.py``)."""
    stipple: StippleStyle = field(default_factory=StippleStyle)
    """Gray-matter stipple size and density (read every frame; ``slices.py``)."""
    moving: MovingStyle = field(default_factory=MovingStyle)
    """What a moving frame draws with less (read every frame)."""
    anatomy_tone: AnatomyTone = field(default_factory=AnatomyTone)
    """An anatomy volume's intensity -> stipple density (read every frame; ``slices.py``)."""
    position_bits: int = 32
    """32: the ``gb_texel``'s view depth is float32; 16: the same target with the depth rounded to
    float16 by the writers' ``GB_HALF`` define (the same bytes), only to measure the misplaced,
    broken strokes that 32 bits avoid (``touchframe.commands.bench.render_trades``). Read by
    ``prepare``."""
    observer: Observer = NULL
    """Told each pass as a span ``pass:NAME`` (``touchframe.instrument``): set by whoever measures
    (``touchframe bench render``, the explorer's observer); the default costs nothing."""
    warnings: list[str] = field(default_factory=list)
    gl: GLContext | None = None
    scene: RenderScene | None = None
    passes: list[PassSpec] = field(default_factory=list)
    size: tuple[int, int] = (0, 0)
    fiber_layer: FiberLayer | None = None
    """The fiber sets on the GPU and the fiber passes (``fibers.py``); made by ``prepare``."""
    slice_layer: SliceLayer | None = None
    """The cutting planes: volumes, the cut, faces, stipples (``slices.py``); made by ``prepare``."""
    pass_context: PassContext | None = None
    """Programs, samplers, uniforms and targets of every pass (``context.py``); made by ``prepare``."""
    _meshes: list[_Mesh] = field(default_factory=list)

    # -- contract ---------------------------------------------------------------------------

    @property
    def output_targets(self) -> tuple[str, ...]:
        """The target the final pass draws into, read live: the fiber style may change between
        frames (``renderers.illustrative.output``)."""
        return output_targets(self.scene, self.fibers, self.output, self.gl)

    def prepare(self, gl: GLContext, scene: RenderScene) -> None:
        """Upload the scene's surfaces; those already uploaded for the same input are kept."""
        if self.gl is not None and self.gl is not gl:
            self.release()
        if len(scene.surfaces) >= MAX_OBJECTS:
            raise RendererError(f"illustrative renderer: at most {MAX_OBJECTS - 1} surfaces, "
                                f"got {len(scene.surfaces)}")
        gl.make_current()  # uploads and extraction go to this context (renderers.gl)
        self.gl, self.scene = gl, scene
        self.base_style = self.hatch if self.hatch is not None else HatchStyle.from_scene(scene.style)
        if self.base_style.distance not in DISTANCES:
            raise RendererError(f"hatching distance {self.base_style.distance!r} is not one of "
                                f"{', '.join(DISTANCES)}")
        self.passes = self._planned(scene)
        if self.pass_context is None:
            self.pass_context = PassContext(gl, SHADERS, PASSES)
            self.fiber_layer, self.slice_layer = FiberLayer(self.pass_context), SliceLayer(self.pass_context)
        assert self.fiber_layer is not None and self.slice_layer is not None
        self.pass_context.half_depth = self._half_depth()
        self.fiber_layer.prepare(scene, self.fibers)  # fiber buffers, kept for the same sets
        self.slice_layer.prepare(scene)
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
        if self.gl is None or self.scene is None or self.slice_layer is None:
            raise RendererError("render() before prepare()")
        self.gl.make_current()  # a frame drawn without OffscreenFrame (the explorer's) too
        self.slice_layer.begin(view, self.anatomy_tone)  # the frame's cut, decided once from this view
        draws = self._pass_draws()
        for spec in self.passes:
            with self.observer.span(pass_stage(spec.name)):
                draws[spec.name](view, framebuffer)

    def _pass_draws(self) -> dict[str, Callable[[View, Any], None]]:
        """Pass name (a row of ``PASSES``) -> the method that draws it: one table, so a reader's
        grep for a pass finds its method, and a test holds it to exactly ``PASSES``'s names."""
        return {"paper": self._pass_paper, "gbuffer": self._pass_gbuffer, "slices": self._pass_slices,
                "stipple": self._pass_stipple, "fibers": self._pass_fibers, "ssao": self._pass_ssao,
                "hatching": self._pass_hatching, "silhouettes": self._pass_silhouettes,
                "fibers_paper": self._pass_fibers_paper}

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
        for layer in (self.fiber_layer, self.slice_layer):
            entries += layer.memory() if layer is not None else []
        return entries

    def release(self) -> None:
        for layer in (self.fiber_layer, self.slice_layer):
            if layer is not None:
                layer.release()
        for mesh in self._meshes:
            self._release_mesh(mesh)
        if self.pass_context is not None:
            self.pass_context.release()
        self._meshes, self.pass_context, self.fiber_layer, self.slice_layer = [], None, None, None
        self.gl = self.scene = None

    # -- building ---------------------------------------------------------------------------

    def _planned(self, scene: RenderScene) -> list[PassSpec]:
        """``plan`` of ``PASSES``, with ``fiber_ink``
        for ``fiber_color`` in a monochrome scene, the output target for ``color``, and
        ``fiber_near`` for the fibers when strokes thin or gray around them, so the plan and
        ``--memory`` name the targets really made."""
        kept = plan(PASSES, scene, given=())
        self._half_depth()  # a bad position_bits is one line before any GL work
        swap = {"fiber_color": fiber_target(scene, self.fibers),
                "color": self.output_targets[0]}
        near = ("fiber_near",) if fibers.thins(scene, self.fibers) else ()
        return [replace(p, reads=tuple(swap.get(t, t) for t in p.reads),
                        writes=tuple(swap.get(t, t) for t in p.writes) + (near if p.name == "fibers" else ()))
                for p in kept]

    def _half_depth(self) -> bool:
        """``position_bits`` 16: the G-buffer writers round the depth (``GB_HALF``)."""
        if self.position_bits not in (16, 32):
            raise RendererError(f"position_bits must be 16 or 32, got {self.position_bits}")
        return self.position_bits == 16

    # The ``#define``s that pick a program's variant: compiled in, not uniforms, so loops have
    # constant bounds (SSAO samples, the fiber coverage's taps) and the distance function is no
    # run-time switch. The stroke width is a uniform: the ink pass extrapolates its ring to any
    # width. Each set of defines is one the pass's row of ``PASSES`` admits (``variants``).

    def _gbuffer_program(self) -> Any:
        assert self.pass_context is not None
        return self.pass_context.program("gbuffer.glsl", {"GB_HALF": self.pass_context.gb_half})

    def _ssao_defines(self, view: View) -> dict[str, object]:
        samples = self.moving.ssao_samples if view.state.moving else None
        return {"SAMPLES": samples or self.ssao.samples, "STIPPLED": self._stippled(),
                "MAX_OBJECTS": MAX_OBJECTS}

    def _ink_defines(self, hatched: int) -> dict[str, object]:
        assert self.fiber_layer is not None and self.slice_layer is not None
        fiber_mode = self.fiber_layer.context_define(self.fibers)
        rg = fiber_mode > 0 and self.fiber_layer.target(self.fibers) == "fiber_ink"
        return {"DISTANCE": DISTANCES[self.base_style.distance] if hatched else 0, "HATCHED": hatched,
                "STIPPLED": hatched and self._stippled(), "FIBERS": fiber_mode, "FIBER_RG": int(rg),
                "SLICES": self.slice_layer.compose_define(), "MAX_OBJECTS": MAX_OBJECTS}

    def _make_mesh(self, surface: VolumeSurface | TriangleMesh) -> _Mesh | None:
        assert self.gl is not None
        buffer = surface_buffer(self.gl, surface, self.warnings)
        if buffer is None:
            return None
        mesh = _Mesh(surface, buffer, None, 0)
        mesh.vao = mesh.vertex_array(self.gl.ctx, self._gbuffer_program())
        return mesh

    def index_meshes(self) -> None:
        """Draw every mesh through an index buffer of its distinct vertices from now on.

        Why: on llvmpipe the G-buffer pass of the coarse meshes is the biggest part of a moving
        frame (~25 of ~50 ms at 440x360), and it is CPU work on the render thread, with the GIL
        held: a non-indexed mesh shades each vertex once for every triangle around it (~6
        times), an indexed one about once (the coarse sample: 287k -> 48k vertices, the pass
        26 -> 14 ms). The same triangles in the same order: the same pixels. Why not always: the
        de-duplication costs ~0.05-0.1 s for the coarse sample and ~4x that for the full one, so the
        explorer calls it for the renderer of its moving frames once the first frames are up
        (``FrameMaker.prepare_next``), and the print path never does."""
        from renderers.mesh_normal import distinct_vertices

        assert self.gl is not None
        ctx = self.gl.ctx
        for mesh in self._meshes:
            if mesh.index is not None:
                continue
            old = mesh.buffer
            vertices, index = distinct_vertices(old.vbo.read(old.vertex_count * VERTEX_BYTES))
            self._release_mesh(mesh)
            mesh.buffer = SimpleMeshBuffer(ctx.buffer(vertices), old.vertex_count,
                                           len(vertices) + index.nbytes, old.bounds, old.layout)
            mesh.index = ctx.buffer(index.tobytes())
            mesh.vao = mesh.vertex_array(ctx, self._gbuffer_program())

    @staticmethod
    def _release_mesh(mesh: _Mesh) -> None:
        mesh.vao.release()
        if mesh.buffer.owned:
            mesh.buffer.vbo.release()
        if mesh.index is not None:
            mesh.index.release()
            mesh.index = None

    # -- passes -----------------------------------------------------------------------------

    def _pass_paper(self, view: View, framebuffer: Any) -> None:
        assert self.scene is not None
        framebuffer.use()
        framebuffer.viewport = view.gl_viewport
        framebuffer.clear(*self.scene.background, 1.0)

    def _pass_gbuffer(self, view: View, framebuffer: Any) -> None:
        import moderngl

        assert self.pass_context is not None and self.slice_layer is not None and self.scene is not None
        passes = self.pass_context
        fbo = passes.target_fbo(("gb_texel", "gb_depth"), view)
        fbo.clear(0.0, 0.0, 0.0, 0.0, depth=1.0)
        ctx = passes.ctx
        ctx.enable(moderngl.DEPTH_TEST)
        ctx.depth_mask = True
        # the CUT variant in frames with planes (slices.py)
        program, vao_of = self.slice_layer.gbuffer_program(self._meshes, self._gbuffer_program())
        origin = gbuffer_origin(self.scene.bounds.center)
        shifted = gbuffer_layout.origin_view_matrix(view, origin)  # u_view of the world minus origin
        passes.set(program, u_view=np.ascontiguousarray(shifted.T, np.float32).tobytes(),
                   u_proj=view.uniform_bytes()["u_proj"], u_origin=tuple(float(c) for c in origin),
                   u_gb_ray=gbuffer_layout.world_uniforms(view, origin)["u_gb_ray"])  # the facing test
        for mesh in self._meshes:
            passes.set(program, u_object_id=float(mesh.object_id))
            vao = vao_of(mesh)
            count = mesh.buffer.vertex_count
            for first in range(0, count, DRAW_CHUNK):  # the same triangles in order: the same pixels
                vao.render(moderngl.TRIANGLES, vertices=min(DRAW_CHUNK, count - first), first=first)
        ctx.disable(moderngl.DEPTH_TEST)

    def _px_per_mm_at_unit_depth(self, view: View) -> float:
        """Render pixels per mm at view depth 1 mm (scale with 1 / depth)."""
        return float(view.proj_matrix[1, 1]) * view.height / 2.0

    def _pass_ssao(self, view: View, framebuffer: Any) -> None:
        import moderngl

        assert self.scene is not None and self.pass_context is not None
        passes = self.pass_context
        passes.target_fbo(("ao",), view)
        program, vao = passes.fullscreen("ssao.glsl", self._ssao_defines(view))
        passes.bind(program, {"u_gbuffer": "gb_texel"})
        s = self.ssao
        passes.set(program, u_radius_mm=s.radius * self.scene.bounds.radius,
                   u_px_per_mm=self._px_per_mm_at_unit_depth(view),
                   u_max_radius_px=float(s.max_radius_px), u_strength=s.strength)
        if self._stippled():  # the dots of 'stipple' surfaces (stipple_surface.glsl)
            passes.offer(program, self._style_values(view))
        vao.render(moderngl.TRIANGLES, vertices=3)

    def _stippled(self) -> int:
        """``STIPPLED``: some surface has the ``stipple`` style (the SSAO pass draws its dots)."""
        return int(any(m.source.hatching == "stipple" for m in self._meshes))

    def _style_values(self, view: View) -> dict[str, Any]:
        """The uniforms the SSAO and ink passes take from the styles this frame
        (``styles.frame_uniforms``)."""
        assert self.scene is not None
        chosen = surface_styles(self.base_style, [m.source for m in self._meshes], self.styles)
        styles = {m.object_id: (m.source.hatching, st) for m, st in zip(self._meshes, chosen, strict=True)}
        b = self.scene.bounds
        return frame_uniforms(self.base_style, styles, b.center, b.radius, self.scene.background, view,
                              self._mm_per_image_px(view))

    def line_spacing_mm(self, view: View) -> float:
        """Plane spacing in mm: ``spacing_px`` image pixels in the plane through the centre."""
        return self.base_style.spacing_px * self._mm_per_image_px(view)

    def _mm_per_image_px(self, view: View) -> float:
        """The size of an image pixel in the plane through the centre: the hatching's plane spacing
        and the stipple dots' size scale with it. Taken from the cyclopean view (``View.cyclopean``)
        so that both eyes of a stereo frame hatch with the same planes (the eyes' projections
        share this scale; reading the centre's says so, whatever an eye's matrix holds)."""
        center = view.cyclopean
        return center.pixel_scale * center.projection.distance / self._px_per_mm_at_unit_depth(center)

    def _pass_hatching(self, view: View, framebuffer: Any, hatched: int = 1) -> None:
        import moderngl

        assert self.pass_context is not None and self.fiber_layer is not None and self.slice_layer is not None
        passes = self.pass_context
        framebuffer.use()
        framebuffer.viewport = view.gl_viewport
        passes.ctx.disable(moderngl.DEPTH_TEST | moderngl.BLEND | moderngl.CULL_FACE)
        stroke_radii(self.base_style, view.pixel_scale)  # a one-line error before any GL work
        program, vao = passes.fullscreen("hatching.glsl", self._ink_defines(hatched))
        passes.bind(program, {"u_gbuffer": "gb_texel", **({"u_ao": "ao"} if hatched else {})})
        passes.bind(program, self.slice_layer.compose_targets())  # cutting planes (slices.py)
        if self.fiber_layer.context_define(self.fibers):  # fibers: covered pixels, thinning (fibers.py)
            self.fiber_layer.context_uniforms(program, self.fibers)
        passes.offer(program, self._style_values(view))
        vao.render(moderngl.TRIANGLES, vertices=3)

    def _pass_silhouettes(self, view: View, framebuffer: Any) -> None:
        self._pass_hatching(view, framebuffer, hatched=0)

    def _pass_slices(self, view: View, framebuffer: Any) -> None:
        assert self.slice_layer is not None
        self.slice_layer.draw_slices(view, self.base_style.width_px)

    def _pass_stipple(self, view: View, framebuffer: Any) -> None:
        assert self.slice_layer is not None
        style = self.stipple
        if view.state.moving and self.moving.stipple_density != 1.0:
            style = replace(style, per_px2=style.per_px2 * self.moving.stipple_density)
        self.slice_layer.draw_stipples(view, style)

    def _pass_fibers(self, view: View, framebuffer: Any) -> None:
        assert self.fiber_layer is not None
        halo = self.moving.halo_px if view.state.moving else None
        self.fiber_layer.draw(view, self.fibers if halo is None else replace(self.fibers, halo_px=halo))

    def _pass_fibers_paper(self, view: View, framebuffer: Any) -> None:
        assert self.fiber_layer is not None
        self.fiber_layer.draw_on_paper(view, framebuffer, self.fibers)
