"""How fibers look in the illustrative renderer, and the ink each fiber set is drawn with. No GL.

Why a module of its own: the style and the colour rule are read by the fiber passes
(``renderers.illustrative.fibers``) and by the choice of the output target
(``renderers.illustrative.output``: a gray picture gets the one-channel ``ink``), which the
fiber passes ask in turn (a gray scene's fibers draw into the two-channel ``fiber_ink``); here,
both import it and neither imports the other's importer.
"""

from __future__ import annotations

from dataclasses import dataclass

from renderers.base import FiberSet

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
    display_density: float | None = 0.5
    """A tractogram of more than ``touchframe.fibers.display_subset.MIN_BUDGET_SEGMENTS`` segments is
    drawn from a display subset of this many segments per image pixel (its selection whole);
    None: every streamline (decided at ``prepare``; ``bench tradeoffs``' reference)."""


def fiber_color(style: FiberStyle, fiber_set: FiberSet) -> tuple[float, float, float]:
    """The ink of ``fiber_set``'s cores: black in ``bw`` style, else the set's own colour."""
    if style.bw:
        return (0.0, 0.0, 0.0)
    return tuple(float(c) for c in fiber_set.color[:3])  # type: ignore[return-value]
