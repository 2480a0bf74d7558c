"""One trade of ``touchframe bench tradeoffs``: what was measured (``Trade``), how it is found in
the registry (``TradeSpec``) and how its numbers read in words (``num``).

Why a record and not a dict built by a function of 15 positional parameters: the fields are
named where a trade is made, so a label cannot land in the reference's place; ``to_json`` gives
the keys the report, the JSON file and the plots read (``touchframe.commands.bench.report``, ``plots``).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any


def num(value: Any, spec: str = ".2f") -> str:
    """``format(value, spec)``, or ``n/a`` for a number that was not measured (None: an optional
    piece missing, e.g. SciPy for the brain's mesh distance) or is not finite. Every number in a
    trade's text goes through this, so a missing measurement never crashes the report."""
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return "n/a"
    return format(value, spec)


@dataclass(frozen=True, kw_only=True)
class Trade:
    """A measured trade: the knob, its default, the rows, and what time and error mean."""

    knob: str
    """The code name of the knob (``SsaoStyle.samples``)."""
    setting: str
    """The row key that holds the knob's value in each row."""
    default: Any
    """The knob's default, as the ``setting`` column shows it."""
    time_key: str
    time_label: str
    error_key: str
    error_label: str
    reference: str
    """What the error is measured against."""
    error: str
    """How the error is measured."""
    columns: list[tuple[str, str]]
    """(row key, column label) of the report's table."""
    rows: list[dict[str, Any]]
    why_default: str
    """Why the default sits where it does, from the numbers."""
    default_ok: bool | None
    """False: the numbers say the default looks wrong (flagged in the report); None: no verdict."""
    series: str | None = None
    """A row key that splits the plot into one line per value."""
    extra: dict[str, Any] = field(default_factory=dict)
    """Trade-specific keys, written to the JSON after the common ones."""

    def to_json(self, key: str, title: str) -> dict[str, Any]:
        """The JSON-ready dict (keys in the order the report and ``tradeoffs.json`` have them)."""
        return {"key": key, "title": title, "knob": self.knob, "setting": self.setting,
                "default": self.default, "time_key": self.time_key, "time_label": self.time_label,
                "error_key": self.error_key, "error_label": self.error_label,
                "reference": self.reference, "error": self.error,
                "columns": [list(c) for c in self.columns], "rows": self.rows, "series": self.series,
                "why_default": self.why_default, "default_ok": self.default_ok, "status": "ok",
                **self.extra}


Measure = Callable[[Any, Any, Callable[[str], None]], Trade]
"""(GLContext, Sizes, progress) -> Trade."""


@dataclass(frozen=True)
class TradeSpec:
    """A registry entry: the trade's key (file names, JSON), its title and its measurement."""

    key: str
    title: str
    measure: Measure

    def failed(self, exc: BaseException) -> dict[str, Any]:
        """The report's entry for a measurement that raised: the run goes on with the others."""
        return {"key": self.key, "title": self.title, "status": f"failed: {type(exc).__name__}: {exc}",
                "rows": []}
