"""Write a whole file or nothing: a temp file in the same folder, fsync, then rename.

Why one helper: an interrupted export (Ctrl-C, a full disk, a crash in the encoder) must never
leave a half-written PNG or report where the user expects a good one, and every writer had its
own copy of the dance. ``mkstemp`` creates the temp file 0600; the result gets the mode a plain
``open()`` would give (0666 minus the umask), so a figure for a paper is readable by others.
"""

from __future__ import annotations

import os
import tempfile
from pathlib import Path


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def atomic_write(path: str | os.PathLike[str], data: bytes) -> Path:
    """Write ``data`` to ``path`` atomically; on any error the old file (or none) stays."""
    path = Path(path)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent or ".")
    try:
        with os.fdopen(fd, "wb") as stream:
            stream.write(data)
            stream.flush()
            os.fsync(stream.fileno())
        os.chmod(tmp, 0o666 & ~_umask())
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return path


def check_out_dir(out: Path) -> str | None:
    """Why the folder ``out`` cannot hold what a command writes (one line), or None; checked
    before the work, so minutes of rendering are not lost to a typo in ``--out``."""
    if out.exists() and not out.is_dir():
        return f"--out {out}: exists and is not a folder"
    parent = out if out.exists() else next((p for p in out.parents if p.exists()), Path("."))
    if not parent.is_dir():
        return f"--out {out}: {parent} is not a folder"
    if not os.access(parent, os.W_OK):
        return f"--out {out}: {parent} is not writable"
    return None
