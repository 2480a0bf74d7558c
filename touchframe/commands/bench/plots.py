"""One PNG per trade: time on x, error on y, every point labelled with its setting, the default ringed.

matplotlib with the Agg backend (no display, no GUI toolkit), selected on the figure itself
(``FigureCanvasAgg``) rather than through ``matplotlib.use``, so importing this module never
changes the backend of a program that already chose one.
"""

from __future__ import annotations

import io
from pathlib import Path
from typing import Any

from touchframe.atomic import atomic_write


def _label(value: Any) -> str:
    return f"{value:g}" if isinstance(value, float) else str(value)


def plot_trade(trade: dict[str, Any], path: Path) -> Path:
    """Write the trade's plot to ``path`` (written next to it, then renamed: atomic)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(6.4, 4.4), dpi=100)
    FigureCanvasAgg(fig)
    ax = fig.add_subplot(1, 1, 1)
    tkey, ekey, skey, series = trade["time_key"], trade["error_key"], trade["setting"], trade.get("series")
    rows = [r for r in trade["rows"] if r.get(tkey) is not None and r.get(ekey) is not None]
    groups: dict[Any, list[dict[str, Any]]] = {}
    for r in rows:
        groups.setdefault(r[series] if series else None, []).append(r)
    for k, (name, members) in enumerate(groups.items()):
        xs, ys = [r[tkey] for r in members], [r[ekey] for r in members]
        # a line only through an ordered knob (numbers); named settings are separate points
        ordered = all(isinstance(r[skey], int | float) for r in members)
        ax.plot(xs, ys, "o-" if ordered else "o", label=None if name is None else _label(name), markersize=5)
        for r, x, y in zip(members, xs, ys, strict=True):
            # series that share a time (e.g. stipple depths) stack their labels, not overprint them
            ax.annotate(_label(r[skey]), (x, y), textcoords="offset points", xytext=(5, 4 + 9 * k),
                        fontsize=8)
            if trade.get("default") is not None and _label(r[skey]) == _label(trade["default"]):
                ax.plot([x], [y], "o", markersize=13, markerfacecolor="none", markeredgecolor="red",
                        markeredgewidth=1.6, label="default" if name == next(iter(groups)) else None)
    times = [r[tkey] for r in rows if r[tkey] > 0]
    if times and max(times) > 20 * min(times):  # settings an order of magnitude apart: log time
        ax.set_xscale("log")
    ax.set_xlabel(trade["time_label"])
    ax.set_ylabel(trade["error_label"])
    ax.set_title(f"{trade['title']} (default {_label(trade.get('default'))})", fontsize=10)
    ax.grid(True, alpha=0.3)
    if len(groups) > 1 or any(r for r in rows if _label(r[skey]) == _label(trade.get("default"))):
        ax.legend(fontsize=8, title=series, title_fontsize=8)
    fig.tight_layout()
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png")
    return atomic_write(path, buffer.getvalue())
