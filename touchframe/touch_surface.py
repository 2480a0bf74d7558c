"""The physical display surface and the length unit the thresholds use.

Thresholds are written in millimetres.  When a device or log says how big the surface is,
normalized coordinates are turned into real millimetres.  When it does not, the surface is
assumed to have a shorter side of ``UNKNOWN_SHORT_SIDE_MM`` (a 77" SMART Board wall), so every
threshold becomes a fixed *fraction of the shorter side* (e.g. a 50 mm border is 7.7 % of the
shorter side, 83 px on a 1080 px desktop screen).  The aspect ratio then comes from pixels.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

UNKNOWN_SHORT_SIDE_MM = 650.0


@dataclass(frozen=True, slots=True)
class Surface:
    width_px: int = 1920
    height_px: int = 1080
    width_mm: float | None = None
    height_mm: float | None = None

    def __post_init__(self) -> None:
        for name in ("width_px", "height_px"):
            value = getattr(self, name)
            if not (isinstance(value, int | float) and math.isfinite(value) and value > 0):
                raise ValueError(f"surface {name} must be a positive number, got {value!r}")
        for name in ("width_mm", "height_mm"):
            value = getattr(self, name)
            if value is not None and not (
                isinstance(value, int | float) and math.isfinite(value) and value > 0
            ):
                raise ValueError(f"surface {name} must be a positive number, got {value!r}")

    @property
    def has_mm(self) -> bool:
        return self.width_mm is not None and self.height_mm is not None

    def size_mm(self) -> tuple[float, float]:
        """Width and height in millimetres (real when known, else assumed; see module doc)."""
        if self.has_mm:
            return float(self.width_mm), float(self.height_mm)  # type: ignore[arg-type]
        short = min(self.width_px, self.height_px)
        scale = UNKNOWN_SHORT_SIDE_MM / short
        return self.width_px * scale, self.height_px * scale

    @property
    def aspect(self) -> float:
        """Width over height, from millimetres when known (pixels may not be square)."""
        w, h = self.size_mm()
        return w / h
