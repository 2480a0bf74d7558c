"""``DIR/index.html``: a contact sheet of the cohort, one self-contained page.

Why a page: quality control of a cohort's tractography is a scroll through every subject's
picture, and supplementary material wants the same. The page has no script and no server: each
image is the PNG beside it, scaled down by the browser (``loading="lazy"``, so 2 000 subjects
open quickly), with the subject id (and view) under it; a failed task is a marked box with its
reason where its picture would be. The manifest's other columns show on hover.
"""

from __future__ import annotations

import html
from pathlib import Path
from typing import Any

from touchframe.atomic import atomic_write

_STYLE = """
body { font: 14px/1.4 sans-serif; margin: 1em; color: #111; background: #fff; }
h1 { font-size: 1.2em; }
.grid { display: flex; flex-wrap: wrap; gap: 12px; }
figure { margin: 0; width: 220px; }
figure img { width: 220px; height: auto; border: 1px solid #ccc; display: block; }
figcaption { font-size: 12px; overflow-wrap: anywhere; }
.failed .box { width: 216px; min-height: 120px; border: 2px solid #c00; color: #c00;
               padding: 4px; font-size: 12px; overflow-wrap: anywhere; }
.failed figcaption { color: #c00; font-weight: bold; }
.skipped figcaption::after { content: " (earlier run)"; color: #777; }
"""


def _figure(record: dict[str, Any]) -> str:
    label = record["subject"] + (f" · {record['view']}" if record.get("view") else "")
    columns = record.get("columns") or {}
    title = html.escape("; ".join(f"{k}: {v}" for k, v in columns.items()), quote=True)
    status = record.get("status", "failed")
    if status == "failed":
        body = f'<div class="box">failed: {html.escape(record.get("reason") or "unknown")}</div>'
    else:
        src = html.escape(record["image"], quote=True)
        body = f'<a href="{src}"><img src="{src}" alt="{html.escape(label, quote=True)}" loading="lazy"></a>'
    return (f'<figure class="{status}" title="{title}">{body}'
            f"<figcaption>{html.escape(label)}</figcaption></figure>")


def write_sheet(out: Path, records: list[dict[str, Any]], title: str) -> Path:
    """Write ``index.html`` (atomically) for ``records`` (results.json's, in manifest order)."""
    failed = sum(r.get("status") == "failed" for r in records)
    summary = f"{len(records)} pictures, {failed} failed" if failed else f"{len(records)} pictures"
    page = "\n".join([
        "<!doctype html>", '<html lang="en"><head><meta charset="utf-8">',
        f"<title>{html.escape(title)}</title><style>{_STYLE}</style></head><body>",
        f"<h1>{html.escape(title)}</h1>",
        f'<p>{summary}; details in <a href="results.json">results.json</a>.</p>',
        '<div class="grid">', *(_figure(r) for r in records), "</div></body></html>", ""])
    return atomic_write(out / "index.html", page.encode("utf-8"))
