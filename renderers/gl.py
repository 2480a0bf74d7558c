"""The GL context and the one table of render targets.

Why one table: every full-screen buffer costs width x height x bytes-per-pixel, at print sizes
and 2x supersampling hundreds of MB (the thesis's table 5.1: 412 MB at 1755x1068). Listing them
in one place (name -> dtype, components, why, bytes per pixel) makes that cost visible and
reviewable, lets ``--memory`` print it, and lets the frame create a target only when a pass
asks for it (``RenderTargets.get``), so a scene without a feature pays nothing for it.

Why EGL: ``moderngl.create_standalone_context(backend="egl")`` needs no window system and runs
on Mesa llvmpipe (OpenGL 4.5) in CI as well as on a GPU.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING

from renderers.base import MemoryEntry, RendererError

if TYPE_CHECKING:
    import moderngl

    from renderers.base import Renderer

GL_VERSION = 330
"""Every program is ``#version 330 core``; the context must offer at least that."""


@dataclass(frozen=True)
class TargetSpec:
    """One render target kind. ``dtype`` is moderngl's (``f1``, ``f2``, ``f4``, ``u4``) or ``depth24``;
    ``at`` is ``render`` (the supersampled size) or ``output`` (the image size)."""

    dtype: str
    components: int
    why: str
    at: str = "render"
    texture: bool = True
    """False: a renderbuffer (cannot be sampled; cheaper for depth nobody reads)."""
    block: int = 1
    """> 1: a coarse target, one texel per ``block`` x ``block`` image px (``block`` x supersampling
    render px), ceil of the render size over that: a per-block summary of a full target."""

    @property
    def bytes_per_pixel(self) -> int:
        if self.dtype == "depth24":
            return 4  # DEPTH_COMPONENT24 is stored padded to 32 bits by every driver we know
        return {"f1": 1, "f2": 2, "f4": 4, "u4": 4}[self.dtype] * self.components


TARGETS: dict[str, TargetSpec] = {
    "color": TargetSpec("f1", 4, "the image a renderer draws into (RGBA8), at the supersampled size"),
    "depth": TargetSpec("depth24", 1, "depth test for geometry drawn straight into 'color' "
                                      "(shaded renderer); never sampled", texture=False),
    "resolve": TargetSpec("f1", 4, "the output ('color' or 'ink') box-down-sampled to the image size, "
                                   "always RGB (when ssaa > 1, and always for 'ink': overlays, anaglyph "
                                   "and read-back want RGB; renderers.frame.resolved)", at="output"),
    "ink": TargetSpec("f1", 1, "the image a monochrome renderer draws into (R8: pen and ink is gray, "
                               "r = g = b, so one channel holds it; 1/4 of 'color'), at the supersampled "
                               "size; renderers.illustrative.output picks it"),
    # -- illustrative renderer (renderers/illustrative): G-buffer, SSAO, hatching --------------
    "gb_texel": TargetSpec("u4", 2, "G-buffer, one RG32UI texel per pixel, so the hatching's and SSAO's "
                                   "neighbours cost one fetch each (gbuffer_pack.glsl): r = the linear "
                                   "view depth as float32 bits (mm; 0 = none; the hatching rebuilds "
                                   "world xyz from pixel and depth, gbuffer_world.glsl), 32-bit because "
                                   "the hatching distance dot(p, n)/spacing must resolve ~1/100 of a "
                                   "stroke: float16 steps 0.125-0.25 mm at 200-500 mm from the eye, "
                                   "which makes the strokes jagged; g = view normal (turned to the "
                                   "eye), octahedral 12+12 bits, + object id as a signed byte in the "
                                   "top 8 bits (renderers.illustrative.gbuffer decodes it)"),
    "gb_depth": TargetSpec("depth24", 1, "G-buffer depth test, then cleared and reused by the fibers "
                                         "among themselves; never sampled (the passes read the "
                                         "linear depth in gb_texel)", texture=False),
    "ao": TargetSpec("f1", 1, "SSAO: 1 open .. 0 occluded; the illustrative renderer's only lighting "
                              "(stored at most 254: 255 marks a dot of a 'stipple' surface)"),
    # -- anaglyph (renderers/anaglyph.py) ------------------------------------------------------
    "anaglyph": TargetSpec("f1", 4, "red/cyan stereo: keeps the left eye's luminance in red while the "
                                    "right eye renders, then gets the right's in green and blue "
                                    "(image size; only with anaglyph on)", at="output"),
    # -- fibers (renderers/illustrative/fibers.py) ---------------------------------------------
    "fiber_color": TargetSpec("f1", 4, "fiber strips: rgb = the core's colour or the halo's paper, a = "
                                       "coverage (fiber_texel.glsl; depth-tested among fibers in gb_depth, "
                                       "which the fiber pass clears and reuses; the surfaces hide fibers by "
                                       "a test on gb_texel's depth, so a halo covers the surface behind it); "
                                       "read by the ink pass (only with fibers of some colour)"),
    "fiber_ink": TargetSpec("f1", 2, "fiber_color of a monochrome scene: r = the gray of core or halo, "
                                     "g = coverage; half the bytes (only with fibers, all gray)"),
    "fiber_near": TargetSpec("f1", 1, "covered fraction of each 6x6 image-px block of the fiber target, "
                                      "sampled bilinearly by the ink pass to thin its strokes near fibers "
                                      "(fibers_coverage.glsl; only when the strokes thin or gray)", block=6),
    # -- cutting planes (renderers/illustrative/slices.py) -------------------------------------
    "slice": TargetSpec("f1", 2, "slice faces: r = iso-line ink, g = slice id 1..3 (+4 on gray "
                                 "matter) per pixel, the three slices' shared gray-matter mask; "
                                 "only in frames with cutting planes"),
    "stipple": TargetSpec("f1", 1, "gray-matter stipples (1 = ink), read by the ink pass; only "
                                   "with a gray-matter map and cutting planes"),
}
"""Every render target any pass may ask for. Add a row here, not a texture in a pass."""

SAMPLER_UNITS: dict[str, int] = {"color": 0, "ink": 14, "gb_texel": 1, "ao": 3,
                                 # fibers (renderers/illustrative/fibers.py)
                                 "fiber_color": 8, "fiber_ink": 8, "fiber_near": 9,
                                 # cutting planes (renderers/illustrative/slices.py); the
                                 # volumes are 3-D textures the slices own, not targets
                                 "slice": 10, "stipple": 11, "slice_volume": 12, "gray_volume": 13,
                                 "anatomy_volume": 15}
"""Texture unit per sampled target, assigned here once so two passes never fight over one."""


def create_context(require: int = GL_VERSION) -> moderngl.Context:
    """A standalone offscreen context (EGL); a one-line ``RendererError`` when there is none.

    A 1x1 framebuffer is bound at once: a surfaceless EGL context has no default framebuffer,
    and Mesa rejects every draw — transform feedback with rasterizer discard included — with
    GL_INVALID_FRAMEBUFFER_OPERATION until one is bound (measured on llvmpipe).
    """
    import moderngl

    try:
        ctx = moderngl.create_standalone_context(require=require, backend="egl")
    except Exception as exc:  # moderngl raises bare Exception for a missing EGL/driver
        raise RendererError(f"no OpenGL {require // 100}.{require % 100 // 10} context through EGL: "
                            f"{str(exc).splitlines()[0] if str(exc) else type(exc).__name__}") from None
    ctx.framebuffer(color_attachments=[ctx.renderbuffer((1, 1))]).use()
    return ctx


def max_target_size(ctx: moderngl.Context) -> int:
    """Largest width/height a render target may have on this context (square tiles)."""
    info = ctx.info
    limits = [int(info["GL_MAX_TEXTURE_SIZE"]), int(info["GL_MAX_RENDERBUFFER_SIZE"])]
    limits += [int(v) for v in info["GL_MAX_VIEWPORT_DIMS"]]
    for key in ("GL_MAX_FRAMEBUFFER_WIDTH", "GL_MAX_FRAMEBUFFER_HEIGHT"):
        if key in info:
            limits.append(int(info[key]))
    return min(limits)


@dataclass
class RenderTargets:
    """The targets of one frame, created on first ``get`` and dropped on ``resize``."""

    ctx: moderngl.Context
    render_size: tuple[int, int] = (0, 0)
    output_size: tuple[int, int] = (0, 0)
    _made: dict[str, object] = field(default_factory=dict)
    _fbos: dict[tuple[str, ...], moderngl.Framebuffer] = field(default_factory=dict)

    def resize(self, render_size: tuple[int, int], output_size: tuple[int, int]) -> None:
        if (render_size, output_size) == (self.render_size, self.output_size):
            return
        self.release()
        self.render_size, self.output_size = render_size, output_size

    def size_of(self, name: str) -> tuple[int, int]:
        spec = TARGETS[name]
        if spec.block > 1:
            step = spec.block * self.supersampling
            return (-(-self.render_size[0] // step), -(-self.render_size[1] // step))
        return self.render_size if spec.at == "render" else self.output_size

    @property
    def supersampling(self) -> int:
        """Render px per image px (1 before a resize)."""
        return max(1, self.render_size[0] // max(1, self.output_size[0]))

    def get(self, name: str):
        """The target ``name`` (a texture or renderbuffer), made now if it does not exist."""
        if name not in self._made:
            spec = TARGETS[name]
            size = self.size_of(name)
            if min(size) < 1:
                raise RendererError(f"render target {name!r} asked for before resize()")
            if spec.dtype == "depth24":
                obj = (self.ctx.depth_texture(size) if spec.texture else self.ctx.depth_renderbuffer(size))
            else:
                obj = self.ctx.texture(size, spec.components, dtype=spec.dtype)
                obj.filter = (self._nearest(), self._nearest())
            self._made[name] = obj
        return self._made[name]

    @staticmethod
    def _nearest() -> int:
        import moderngl

        return moderngl.NEAREST

    def framebuffer(self, names: tuple[str, ...]) -> moderngl.Framebuffer:
        """A framebuffer over the named targets (colour ones first, then at most one depth)."""
        if names not in self._fbos:
            colors = [self.get(n) for n in names if TARGETS[n].dtype != "depth24"]
            depths = [self.get(n) for n in names if TARGETS[n].dtype == "depth24"]
            self._fbos[names] = self.ctx.framebuffer(color_attachments=colors,
                                                     depth_attachment=depths[0] if depths else None)
        return self._fbos[names]

    def memory(self) -> list[MemoryEntry]:
        entries = []
        for name, obj in self._made.items():
            spec = TARGETS[name]
            w, h = self.size_of(name)
            kind = "texture" if spec.texture else "renderbuffer"
            assert (obj.width, obj.height) == (w, h)  # type: ignore[attr-defined]
            entries.append(MemoryEntry(f"target:{name}", kind, w * h * spec.bytes_per_pixel,
                                       f"{w}x{h} {spec.dtype}x{spec.components}: {spec.why}"))
        return entries

    def release(self) -> None:
        for fbo in self._fbos.values():
            fbo.release()
        for obj in self._made.values():
            obj.release()  # type: ignore[attr-defined]
        self._fbos.clear()
        self._made.clear()


@dataclass
class GLContext:
    """A moderngl context with the frame's targets table; what ``Renderer.prepare`` gets."""

    ctx: moderngl.Context
    targets: RenderTargets = field(init=False)

    def __post_init__(self) -> None:
        self.targets = RenderTargets(self.ctx)

    @classmethod
    def create(cls) -> GLContext:
        return cls(create_context())

    @property
    def max_size(self) -> int:
        return max_target_size(self.ctx)

    def make_current(self) -> None:
        """Make this context current on the calling thread; a frame and an upload start with it.

        Why: GL calls go to whichever context is current on the thread, and creating or
        releasing another standalone context (a second ``GLContext`` in one process: a test that
        runs ``touchframe render`` in-process, a bench beside a frame) leaves this one not
        current, so its next frame drew garbage (measured: the cut sphere of
        tests/test_anaglyph.py at 200x160 had 2150 ink px, 31999 after another context was used
        and released). Costs ~1.3 us when it already is current."""
        self.ctx.__enter__()

    def finish_released(self) -> None:
        """``glFinish`` that lets go of the GIL while it waits (``finish_without_gil``)."""
        finish_without_gil(self.ctx)

    def release(self) -> None:
        self.targets.release()
        self.ctx.release()


_GL_FINISH: list[object] = []
"""The C ``glFinish`` (ctypes), looked up once; ``[None]`` where no GL library loads."""


def finish_without_gil(ctx: moderngl.Context) -> None:
    """Wait for the GL work queued on the calling thread's current context (``ctx``'s), with the
    GIL released.

    Why: moderngl keeps the GIL through every call, and on llvmpipe the call that needs a pass's
    pixels (the next pass that samples them, a read-back) waits inside it for the rasterizer
    threads, tens of ms on 2 cores, while no other Python thread runs: the explorer's window
    thread ticked at ~10 Hz while its render thread drew. ctypes releases the GIL around a
    foreign call, so the same wait through the C ``glFinish`` (GLVND dispatches it to the
    thread's current context, EGL's too) lets the window thread tick (measured on
    llvmpipe: a thread beside ten heavy 880x720 draws, each read back, saw 350-390 ms between its
    turns through moderngl's wait, 2-4 ms through this one). Falls back to ``ctx.finish()`` where
    no GL library loads."""
    if not _GL_FINISH:
        import ctypes
        import ctypes.util

        found = None
        for name in ("libOpenGL.so.0", "libGL.so.1", ctypes.util.find_library("GL")):
            try:
                found = ctypes.CDLL(name).glFinish if name else None
            except (OSError, AttributeError):
                continue
            if found is not None:
                found.restype, found.argtypes = None, []
                break
        _GL_FINISH.append(found)
    finish = _GL_FINISH[0]
    if finish is None:
        ctx.finish()
    else:
        finish()  # type: ignore[operator]


def memory_report(gl: GLContext, renderer: Renderer) -> list[MemoryEntry]:
    """Targets of the frame plus what the renderer owns: every GPU allocation, once."""
    return gl.targets.memory() + list(renderer.memory())


def format_memory(entries: list[MemoryEntry]) -> str:
    """The ``--memory`` table: one line per allocation, then the total (MB = 10^6 bytes)."""
    width = max([len(e.name) for e in entries] + [5])
    lines = [f"{'name':<{width}}  {'kind':<12}  {'bytes':>12}  why"]
    lines += [f"{e.name:<{width}}  {e.kind:<12}  {e.bytes:>12}  {e.why}" for e in entries]
    total = sum(e.bytes for e in entries)
    lines.append(f"{'total':<{width}}  {'':<12}  {total:>12}  {total / 1e6:.1f} MB")
    return "\n".join(lines)
