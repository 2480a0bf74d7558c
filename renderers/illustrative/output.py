"""Which target the illustrative renderer draws its picture into: one-channel ``ink`` or RGBA ``color``.

Why: pen and ink is gray — white (or gray) paper, black strokes, black fibers, gray context
next to fibers in ``gray`` mode — so r = g = b everywhere and one channel holds the picture.
At 1755x1068 with 2x supersampling the RGBA8 ``color`` target is 30.0 MB, the R8 ``ink`` 7.5 MB.
The frame (``renderers.frame.resolved``) always expands ``ink`` to RGB in ``resolve`` (a 1:1
copy at ssaa 1), so overlays, the anaglyph and the read-back see the same image either way.

Colour comes in only through the paper (``RenderScene.background``, the composition's
``u_paper``) and the fiber sets' colours when ``FiberStyle.bw`` is off (``fiber_style.fiber_color``,
the one rule the fiber pass draws with); the surfaces' own colours are never drawn in this style.
A scene with any of those not gray gets ``color``.

The decision is read live (``IllustrativeRenderer.output_targets`` is a property): the fiber
style may be replaced on the renderer between frames without a ``prepare``. This module imports
neither the renderer nor the fiber passes (which ask ``monochrome`` for their own target): what
it decides from comes in as arguments. The pass table
names ``color`` for what the final pass writes; the passes draw into the framebuffer the frame
gives them, and ``IllustrativeRenderer._planned`` renames ``color`` to the chosen target so the
plan names what ``--memory`` lists.
"""

from __future__ import annotations

from collections.abc import Iterable

from renderers.base import RendererError, RenderScene
from renderers.gl import GLContext
from renderers.illustrative.fiber_style import FiberStyle, fiber_color

INK = "ink"
COLOR = "color"
OUTPUTS = ("auto", INK, COLOR)
"""``IllustrativeRenderer.output``: ``auto`` decides by the scene (``monochrome``); ``ink`` or
``color`` force one (tests compare the two paths on one scene)."""


def gray(rgb: Iterable[float]) -> bool:
    """r == g == b exactly: the three channels quantise to the same byte, so R8 loses nothing."""
    r, g, b = (float(c) for c in list(rgb)[:3])
    return r == g == b


def monochrome(scene: RenderScene, fibers: FiberStyle) -> bool:
    """True when everything the renderer draws with is gray: the paper and each fiber set's ink."""
    return gray(scene.background) and all(gray(fiber_color(fibers, f)) for f in scene.fibers)


def output_target(scene: RenderScene | None, fibers: FiberStyle, output: str = "auto") -> str:
    """``ink`` or ``color`` for ``scene`` (None: not prepared yet -> ``color``, what a caller
    asking before ``prepare`` has always got)."""
    if output not in OUTPUTS:
        raise RendererError(f"illustrative output must be one of {', '.join(OUTPUTS)}, got {output!r}")
    if output != "auto":
        return output
    return INK if scene is not None and monochrome(scene, fibers) else COLOR


def output_targets(scene: RenderScene | None, fibers: FiberStyle, output: str,
                   gl: GLContext | None) -> tuple[str, ...]:
    """The renderer's ``output_targets`` (its final pass draws into the framebuffer it is given)
    for its prepared ``scene``, fiber style, ``output`` setting and context.

    ``auto`` takes ``ink`` only when the frame is supersampled (its targets' render size is not
    the image size): then the box down-sampling runs anyway and expands ``ink`` to RGB for free,
    while at ssaa 1 ``ink`` would add a copy pass (2.6-3.1 ms at 880x720 on llvmpipe, x4 the
    trivial pass) to save 1.9 MB."""
    target = output_target(scene, fibers, output)
    supersampled = gl is not None and gl.targets.render_size != gl.targets.output_size
    if output == "auto" and target == INK and not supersampled:
        target = COLOR
    return (target,)
