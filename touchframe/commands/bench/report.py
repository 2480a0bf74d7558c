"""The trade-off report's files: ``report.md``, ``tradeoffs.json`` and one PNG per trade.

Every file is written under a temporary name in the output folder and renamed into place,
so a reader never sees half a report, and a failed run leaves the previous report whole.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import numpy as np

from touchframe.atomic import atomic_write
from touchframe.commands.bench.plots import plot_trade


def _atomic_text(path: Path, text: str) -> Path:
    return atomic_write(path, text.encode("utf-8"))


def _cell(value: Any) -> str:
    if value is None:
        return "-"
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, float):
        if not math.isfinite(value):
            return "-"
        size = abs(value)
        fmt = ".0f" if size >= 100 else ".1f" if size >= 10 else ".3f" if size >= 0.01 or size == 0 else ".3g"
        return format(value, fmt)
    if isinstance(value, int):
        return f"{value:,}"
    return str(value)


def _json_safe(value: Any) -> Any:
    """NaN/inf to None (JSON has neither); numpy scalars to Python numbers."""
    if isinstance(value, dict):
        return {k: _json_safe(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_json_safe(v) for v in value]
    if isinstance(value, np.generic):
        value = value.item()
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def markdown(result: dict[str, Any]) -> str:
    lines = ["# touchframe speed/accuracy trade-offs", "",
             f"Mode `{result['mode']}`, {result['seconds']:.0f} s on {result['device']}. Each trade: "
             "the knob, its default, what the error is measured against, the numbers (ms: medians), "
             "a plot (time against error, the default ringed in red) and why the default sits where "
             "it does.", ""]
    load = result.get("load_average")
    if load:
        lines += [f"Load average {load[0]:.1f} at the start and {load[-1]:.1f} at the end on "
                  f"{result['cpus']} CPUs: above the CPU count, other work shared the machine and the ms "
                  "columns (few runs each) are noisy; the errors do not depend on it.", ""]
    flagged = [t for t in result["trades"] if t.get("default_ok") is False]
    if flagged:
        lines += ["**Defaults that look wrong from these numbers:** "
                  + ", ".join(f"{t['title']} ({t['default']})" for t in flagged), ""]
    for i, t in enumerate(result["trades"], 1):
        lines += [f"## {i}. {t['title']}", ""]
        if t["status"] != "ok":
            lines += [f"*{t['status']}*", ""]
            continue
        lines += [f"- knob: `{t['knob']}`, default **{t['default']}**",
                  f"- reference: {t['reference']}", f"- error: {t['error']}",
                  f"- measured in {t['seconds']:.1f} s", ""]
        columns = t["columns"]
        keys = [k for k, _ in columns]
        mark = keys.index(t["setting"]) if t["setting"] in keys else 0
        lines.append("| " + " | ".join(label for _, label in columns) + " |")
        lines.append("|" + "|".join("---:" for _ in columns) + "|")
        for r in t["rows"]:
            cells = [_cell(r.get(k)) for k, _ in columns]
            if str(r.get(t["setting"])) == str(t["default"]):
                cells[mark] = f"**{cells[mark]}**"
            lines.append("| " + " | ".join(cells) + " |")
        lines += ["", f"![{t['title']}]({t['plot']})", "", f"**Why the default:** {t['why_default']}", ""]
    return "\n".join(lines)


def write(result: dict[str, Any], out: Path) -> list[Path]:
    """Plots first, then the JSON and the markdown that name them; returns the paths written."""
    out.mkdir(parents=True, exist_ok=True)
    written = []
    for t in result["trades"]:
        if t["status"] == "ok":
            t["plot"] = f"{t['key']}.png"
            written.append(plot_trade(t, out / t["plot"]))
    written.append(_atomic_text(out / "tradeoffs.json", json.dumps(_json_safe(result), indent=1) + "\n"))
    written.append(_atomic_text(out / "report.md", markdown(result)))
    return written
