"""Every interaction threshold in one place, with the reason for its default.

``Settings`` is what a user edits (millimetres, seconds, degrees).  ``Thresholds`` is the
same numbers resolved against one ``Surface``: lengths in the surface's millimetres, plus
the per-axis scale from normalized coordinates to millimetres.  Filters and the gesture
classifier receive ``Thresholds`` and never read a global config.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

from touchframe.touch_surface import Surface


@dataclass(frozen=True, slots=True)
class Settings:
    # --- frame border ------------------------------------------------------------------
    border_mm: float = 50.0
    """Width of the frame border: about two finger widths, so an edge is easy to hit on a
    wall yet leaves most of the screen to the trackball (FI3D frame)."""
    decision_mm: float = 8.0
    """Travel after which a Border touch commits to Translate or RotateZ, and a
    PlaneChoose second finger commits to a plane."""

    # --- input pipeline ----------------------------------------------------------------
    retain_s: float = 0.12
    """Retain-touch time: a lift shorter than this, followed by a touch near the same place,
    continues the same touch.  Chosen from ``touchframe bench input`` (retain trade):
    it absorbs the accidental lifts of a drag (most are < 80 ms) while adding only this
    much latency to a real release."""
    retain_mm: float = 25.0
    """How far from the lift point the finger may come down again and still continue."""
    tap_gap_s: float = 0.03
    """Hold time for the release of a tap-like touch (short and still).  A human cannot lift
    and re-touch faster than this, so shorter gaps are renumbering glitches, while double
    taps (gaps of 60-300 ms) stay double taps.  See ``pipeline.retain``."""
    ghost_s: float = 0.03
    """A contact that appears while another is down must live this long to count: camera
    boards report brief phantom points at the other intersections of two touches."""
    max_contacts: int = 2
    """Contacts beyond this many are ghosts (the SMART Board tracks two)."""
    swap_mm: float = 40.0
    """A sample of one contact that jumps more than this while another contact is within half
    of it is an ID swap of a two-camera board, not a real jump."""
    jitter_mm: float = 1.0
    """Moves smaller than this from the last reported position are dropped (hysteresis)."""
    tap_max_s: float = 0.25
    tap_max_mm: float = 8.0
    double_tap_gap_s: float = 0.35
    """Longest time from the first tap's release to the second tap's touch."""
    double_tap_mm: float = 30.0

    # --- people (collaboration: several people at one wall) ------------------------------
    reach_mm: float = 600.0
    """A new touch within this of a person's contact is that person's: one person's two hands
    stay under 600 mm apart at a wall (shoulder width plus bent arms), while two people side
    by side stand further apart than that between their nearest hands."""
    linger_s: float = 3.0
    """A person is remembered this long after their last lift: a touch within ``reach_mm`` of
    where they lifted is them again, with their selection mode.  Longer than any double tap
    or pause between two gestures, shorter than a hand-over to a colleague."""

    # --- gestures ------------------------------------------------------------------------
    zoom_doubling_mm: float = 150.0
    """Manhattan travel from a corner towards the centre that doubles (top) or halves
    (bottom) the magnification."""
    trackball_radius: float = 0.9
    """Virtual trackball radius as a fraction of half the shorter view side."""
    plane_axis_min_deg: float = 15.0
    """A cutting plane whose axis lies within this angle of the view direction cannot be
    chosen: its direction line would be too short to follow."""
    plane_separation_deg: float = 20.0
    """Two plane lines closer than this on screen are ambiguous: the one whose axis is more
    parallel to the view is disabled."""
    box_headon_deg: float = 20.0
    """A box face seen within this angle of head-on is dragged parallel to the view plane
    (its normal points at the user, so moving along it cannot be followed by a finger)."""

    sphere_radius_min_mm: float = 2.0
    """Smallest sphere radius a two-finger resize gives: two tracking steps, still a region
    (a smaller one selects almost nothing and is hard to touch again)."""
    sphere_radius_max_mm: float = 60.0
    """Largest sphere radius: two thirds of a brain's half width; a bigger one selects
    nearly everything, which showing all fibers does better."""

    # --- camera --------------------------------------------------------------------------
    fov_deg: float = 30.0
    zoom_min: float = 0.05
    zoom_max: float = 50.0
    """Magnification bounds: never 0 or infinity; at 50x a 1 mm structure fills a wall."""

    def __post_init__(self) -> None:
        for f in fields(self):
            value = getattr(self, f.name)
            if not (isinstance(value, int | float) and math.isfinite(value) and value >= 0):
                raise ValueError(f"setting {f.name} must be a finite number >= 0, got {value!r}")
        if not 0 < self.zoom_min < 1 < self.zoom_max:
            raise ValueError("settings need 0 < zoom_min < 1 < zoom_max")
        if not 0 < self.sphere_radius_min_mm <= self.sphere_radius_max_mm:
            raise ValueError("settings need 0 < sphere_radius_min_mm <= sphere_radius_max_mm")
        if not 0 < self.fov_deg < 170:
            raise ValueError("fov_deg must lie in (0, 170)")

    def resolve(self, surface: Surface) -> Thresholds:
        w, h = surface.size_mm()
        return Thresholds(settings=self, width_mm=w, height_mm=h)


@dataclass(frozen=True, slots=True)
class Thresholds:
    """Settings bound to a surface: ``mm(dx, dy)`` lengths for normalized deltas."""

    settings: Settings
    width_mm: float
    height_mm: float

    def distance_mm(self, x0: float, y0: float, x1: float, y1: float) -> float:
        return math.hypot((x1 - x0) * self.width_mm, (y1 - y0) * self.height_mm)
