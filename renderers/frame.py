"""Offscreen frames: supersampling, box down-sampling and tiling around any renderer.

Supersampling: the renderer draws at ``ssaa`` times the image size; ``downsample.glsl``
averages each ssaa x ssaa block exactly (a box filter on whole render pixels, so an image
pixel never mixes with its neighbour's samples) into the ``resolve`` target.

One-channel output: a renderer whose ``output_targets[0]`` has one component (``ink``, R8:
the illustrative renderer's pen and ink) draws a gray picture in a quarter of the bytes;
``resolved`` then always runs the down-sampling (``MONO``: rgb = r), at ssaa 1 as a 1:1 copy,
so everything after it — overlays, anaglyph, read-back, tiles — sees RGB in ``resolve``.
``resolved`` is the one place that says where a renderer's finished RGB image is: the frame,
``touchframe bench render`` (``touchframe.commands.bench.render._Resolve``) and the explorer's frames use it.

Tiling: a GL implementation caps a render target's width and height (16384 on llvmpipe;
``renderers.gl.max_target_size``). Bigger images (print, with supersampling), or any image
when ``max_tile`` caps the memory, are cut into tiles rendered into one tile-sized set of
targets (allocated once per frame, not per tile) and pasted into the image. Each tile has its
own projection (``View.crop``); edge pixels may differ from the untiled frame by float32
rounding (see ``renderers.view``). Tiles overlap
by the renderer's widest screen-space kernel (``overlap_px``, render pixels), so a kernel near
a tile's edge sees the same neighbours it sees in an untiled frame; the overlap is cropped.

Anaglyph (``anaglyph=``, ``renderers.anaglyph``): per tile the renderer draws the left eye,
whose finished (resolved) image goes into the red channel of the ``anaglyph`` target, then the
right eye, into its green and blue: twice the renderer's work, plus two cheap full-screen passes.
Each eye's ``View`` carries the mono view of the same pixels (``View.cyclopean``, cropped with the
tile), from which the renderer takes every camera-dependent choice, so the eyes differ only by
disparity (``renderers.view``); the tiles of an anaglyph thus choose as the mono frame's tiles do.

Overlays (``renderers.overlay``): when ``state`` carries the gesture machine's hints, or boxes
are to be shown, they are drawn last, at image resolution (after the resolve and the anaglyph,
so a 1-px line is 1 image px and stays crisp, and lies on the stereo screen plane), per tile
with the tile's crop of the whole-image view. Without them no painter, program or buffer exists.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from renderers.anaglyph import AnaglyphComposer, Stereo
from renderers.base import FrameState, MemoryEntry, Renderer, RendererError
from renderers.gl import SAMPLER_UNITS, TARGETS, GLContext
from renderers.overlay import OverlayPainter, overlay_wanted
from renderers.shaders import DEFAULT as SHADERS
from renderers.view import View
from touchframe.camera import Projection

MAX_SSAA = 4


@dataclass(frozen=True)
class TilePlan:
    """Tiles of an image in image pixels: tile (x0, y0) covers [x0, x0+tile_w) x [y0, y0+tile_h)
    (clipped at the image edge) and renders a buffer ``overlap`` larger on every side."""

    width: int
    height: int
    tile_w: int
    tile_h: int
    overlap: int

    @property
    def buffer_size(self) -> tuple[int, int]:
        return self.tile_w + 2 * self.overlap, self.tile_h + 2 * self.overlap

    def origins(self) -> list[tuple[int, int]]:
        return [(x0, y0) for y0 in range(0, self.height, self.tile_h)
                for x0 in range(0, self.width, self.tile_w)]


def plan_tiles(width: int, height: int, ssaa: int, limit: int, overlap_render_px: int) -> TilePlan:
    """Tiles for a ``width`` x ``height`` image when render targets may be ``limit`` px wide."""
    if width * ssaa <= limit and height * ssaa <= limit:
        return TilePlan(width, height, width, height, 0)
    overlap = math.ceil(overlap_render_px / ssaa)
    core = limit // ssaa - 2 * overlap
    if core < 1:
        raise RendererError(f"tiles of at most {limit} px cannot hold an overlap of {overlap} px "
                            f"at {ssaa}x supersampling")
    return TilePlan(width, height, min(width, core), min(height, core), overlap)


def output_target(renderer: Renderer) -> str:
    """The target a renderer's picture ends in: the first of its ``output_targets``."""
    return renderer.output_targets[0]


def needs_resolve(renderer: Renderer, ssaa: int) -> bool:
    """Whether the picture must go through ``downsample.glsl`` into ``resolve``: supersampled,
    or not RGB (a one-channel ``ink``, expanded to gray RGB even at ssaa 1)."""
    return ssaa > 1 or TARGETS[output_target(renderer)].components < 3


class Downsample:
    """The box down-sampling pass: a render target -> the ``resolve`` framebuffer (RGBA8, image
    size). One program per (factor, source kind: ``MONO`` for one channel), compiled on first use:
    the factor is a ``#define`` so the shader's loops unroll."""

    def __init__(self, gl: GLContext) -> None:
        self.gl = gl
        self._programs: dict[tuple[int, int], tuple[Any, Any]] = {}

    def __call__(self, source: str, ssaa: int, size: tuple[int, int]) -> Any:
        """Down-sample target ``source`` by ``ssaa`` into ``resolve`` over ``size`` image px."""
        import moderngl

        ctx, targets = self.gl.ctx, self.gl.targets
        key = (ssaa, int(TARGETS[source].components == 1))
        if key not in self._programs:
            program = SHADERS.program(ctx, "downsample.glsl", {"FACTOR": key[0], "MONO": key[1]})
            self._programs[key] = (program, ctx.vertex_array(program, []))
        program, vao = self._programs[key]
        out = targets.framebuffer(("resolve",))
        out.use()
        out.viewport = (0, 0, *size)
        ctx.disable(moderngl.DEPTH_TEST | moderngl.BLEND)
        unit = SAMPLER_UNITS[source]
        targets.get(source).use(location=unit)
        program["u_color"].value = unit
        vao.render(moderngl.TRIANGLES, vertices=3)
        return out

    def release(self) -> None:
        for program, vao in self._programs.values():
            vao.release()
            program.release()
        self._programs.clear()


def resolved(gl: GLContext, renderer: Renderer, framebuffer: Any, ssaa: int, size: tuple[int, int],
             downsample: Downsample) -> tuple[Any, Any]:
    """(framebuffer, texture) holding the renderer's finished picture as RGB at the image size
    (``size`` px), after ``renderer.render`` drew into ``framebuffer``: ``resolve`` when
    ``needs_resolve`` (then filled now), else the renderer's own framebuffer and output target."""
    if needs_resolve(renderer, ssaa):
        out = downsample(output_target(renderer), ssaa, size)
        return out, gl.targets.get("resolve")
    return framebuffer, gl.targets.get(output_target(renderer))


@dataclass
class OffscreenFrame:
    """Renders a renderer's view of a projection into a numpy image (H, W, 3) uint8."""

    gl: GLContext
    _downsample: Downsample | None = None
    last_plan: TilePlan | None = field(default=None)
    _painter: OverlayPainter | None = None
    _composer: AnaglyphComposer | None = None

    def render(self, renderer: Renderer, projection: Projection, size: tuple[int, int], ssaa: int = 1,
               max_tile: int | None = None, state: FrameState | None = None,
               anaglyph: bool | Stereo = False, overlays: bool = True,
               progress: Callable[[float], None] | None = None) -> np.ndarray:
        """The image of ``projection`` at ``size`` (W, H); ``max_tile`` (render px) forces
        smaller tiles than the GL limit (tests, memory caps); ``anaglyph``: True (default eye
        separation) or a ``Stereo`` renders red/cyan stereo; ``overlays=False`` draws neither
        hints nor boxes (a clean print of a scene in selection mode); ``progress`` is told the
        done fraction after each tile (``touchframe.progress``: a print's tiles can take minutes)."""
        width, height = size
        if not 1 <= ssaa <= MAX_SSAA:
            raise RendererError(f"supersampling factor must be 1..{MAX_SSAA}, got {ssaa}")
        self.gl.make_current()
        stereo = Stereo() if anaglyph is True else anaglyph or None
        limit = self.gl.max_size if max_tile is None else min(max_tile, self.gl.max_size)
        tiles = plan_tiles(width, height, ssaa, limit, renderer.overlap_px)
        self.last_plan = tiles
        bw, bh = tiles.buffer_size
        self.gl.targets.resize((bw * ssaa, bh * ssaa), (bw, bh))
        renderer.resize(bw * ssaa, bh * ssaa)
        eyes = stereo.eye_offsets(projection) if stereo is not None else (0.0,)
        fulls = [View.from_projection(projection, width * ssaa, height * ssaa, pixel_scale=ssaa, state=state,
                                      eye_offset_mm=eye) for eye in eyes]
        marks = View.from_projection(projection, width, height, state=state)  # overlays: image px, mono
        if not (overlays and overlay_wanted(marks)):
            marks = None
        elif self._painter is None:
            self._painter = OverlayPainter(self.gl)
        if stereo is not None and self._composer is None:
            self._composer = AnaglyphComposer(self.gl)
        image = np.empty((height, width, 3), dtype=np.uint8)
        ov = tiles.overlap
        whole = (bw, bh) == (width, height)
        origins = tiles.origins()
        for done, (x0, y0) in enumerate(origins, 1):
            for eye, full in enumerate(fulls):
                view = full if whole else full.crop((x0 - ov) * ssaa, (y0 - ov) * ssaa, bw * ssaa, bh * ssaa)
                framebuffer = self.gl.targets.framebuffer(renderer.output_targets)
                renderer.render(view, framebuffer)
                out, source = self.resolved(renderer, framebuffer, ssaa, (bw, bh))
                if self._composer is not None and stereo is not None:
                    out = self._composer.add_eye(eye, source, (bw, bh))
            if marks is not None and self._painter is not None:
                self._painter.draw(marks if whole else marks.crop(x0 - ov, y0 - ov, bw, bh), out)
            tile = self._read(out, (bw, bh))
            w, h = min(tiles.tile_w, width - x0), min(tiles.tile_h, height - y0)
            image[y0:y0 + h, x0:x0 + w] = tile[ov:ov + h, ov:ov + w]
            if progress is not None:
                progress(done / len(origins))
        return image

    def _read(self, framebuffer: Any, size: tuple[int, int]) -> np.ndarray:
        """(H, W, 3) uint8, top row first (GL's rows start at the bottom)."""
        w, h = size
        data = framebuffer.read(viewport=(0, 0, w, h), components=3, alignment=1)
        return np.frombuffer(data, dtype=np.uint8).reshape(h, w, 3)[::-1]

    def resolved(self, renderer: Renderer, framebuffer: Any, ssaa: int, size: tuple[int, int]
                 ) -> tuple[Any, Any]:
        """``resolved`` with this frame's down-sampling programs (the explorer's 1x frames use it too)."""
        if self._downsample is None:
            self._downsample = Downsample(self.gl)
        return resolved(self.gl, renderer, framebuffer, ssaa, size, self._downsample)

    def memory(self) -> list[MemoryEntry]:
        """What the frame owns besides the targets table: the overlay's vertex buffer, if any."""
        return self._painter.memory() if self._painter is not None else []

    def release(self) -> None:
        if self._downsample is not None:
            self._downsample.release()
            self._downsample = None
        for part in (self._painter, self._composer):
            if part is not None:
                part.release()
        self._painter = self._composer = None
