"""A cohort manifest: which subjects, and what scene each one is.

Two forms (both UTF-8, a header row first):

- a CSV with at least the columns ``subject`` and ``scene``: ``scene`` is what ``touchframe
  render`` takes as its scene (``sample``, a ``SCENE.toml``, or data files and folders separated by
  spaces, quoted as in a shell when a path has a space), relative paths are relative to the
  manifest's folder; an optional ``labels`` column names label maps (``render --labels``);
- a BIDS-style ``participants.tsv`` (column ``participant_id``) with a ``--pattern`` such as
  ``derivatives/freesurfer/sub-{subject} sub-{subject}/dwi/sub-{subject}_af.trk``: the pattern,
  with ``{subject}`` replaced, is that row's scene.

``{subject}`` is the subject's *label*, the id without a leading ``sub-`` (pybids' convention,
``BIDSLayout.get(subject="01")``), whichever way the file writes it: BIDS' own
``participants.tsv`` says ``sub-01``, many hand-made ones say ``01``, and a pattern written
from the standard's paths (``sub-{subject}/anat/…``) must find ``sub-01/anat/…`` for both. The
id itself (output names, ``results.json``) stays as the file writes it.

Every other column is kept, as text, in ``results.json``. Subject ids become file names, so
they must be unique and plain (letters, digits, ``.``, ``_``, ``-``, not starting with ``.``).
A bad manifest is one line naming the file and row: a usage error, before any cluster starts.
"""

from __future__ import annotations

import csv
import re
import shlex
from dataclasses import dataclass, field
from pathlib import Path

from touchframe.console import UserError

SAMPLE = "sample"
_PLAIN_ID = re.compile(r"[A-Za-z0-9_-][A-Za-z0-9._-]*")
RESERVED = ("results", "index")
"""Names the output folder uses for itself (``results.json``, ``index.html``)."""


@dataclass(frozen=True)
class Subject:
    """One manifest row: the id, the scene items (absolute paths, or ``sample``), the label maps,
    and the row's other columns."""

    id: str
    items: tuple[str, ...]
    labels: tuple[str, ...] = ()
    columns: dict[str, str] = field(default_factory=dict)
    row: int = 0
    """The row's line number in the manifest (the header is line 1), for messages."""


def _resolve(text: str, base: Path) -> str:
    if text == SAMPLE:
        return text
    path = Path(text).expanduser()
    return str(path if path.is_absolute() else (base / path).resolve())


def _split(text: str, where: str) -> list[str]:
    try:
        return shlex.split(text)
    except ValueError as exc:
        raise UserError(f"{where}: cannot split {text!r} into paths: {exc}") from None


BIDS_PREFIX = "sub-"


def label_of(subject_id: str) -> str:
    """What ``{subject}`` stands for in a pattern: the id without a leading ``sub-``."""
    return subject_id[len(BIDS_PREFIX):] if subject_id.startswith(BIDS_PREFIX) else subject_id


def read_manifest(path: Path, pattern: str | None = None) -> list[Subject]:
    """The subjects of ``path`` (a CSV, or a ``participants.tsv`` with ``pattern``), in file order."""
    try:
        text = path.read_text(encoding="utf-8-sig")
    except OSError as exc:
        raise UserError(f"{path}: cannot read the manifest: {exc.strerror or exc}") from None
    except UnicodeDecodeError:
        raise UserError(f"{path}: the manifest is not UTF-8 text") from None
    tsv = path.suffix.lower() == ".tsv"
    reader = csv.DictReader(text.splitlines(), delimiter="\t" if tsv else ",")
    header = [name.strip() for name in (reader.fieldnames or [])]
    if not header:
        raise UserError(f"{path}: empty manifest (a header row with subject and scene is needed)")
    reader.fieldnames = header
    id_column = "participant_id" if "participant_id" in header and "subject" not in header else "subject"
    if pattern is None and "scene" not in header:
        raise UserError(f"{path}: the header needs the columns subject and scene"
                        + (" (or give --pattern for a participants.tsv)" if tsv else "")
                        + f", got {', '.join(header)}")
    if id_column not in header:
        raise UserError(f"{path}: the header needs a subject (or participant_id) column, "
                        f"got {', '.join(header)}")
    base = path.resolve().parent
    subjects: list[Subject] = []
    seen: dict[str, int] = {}
    for number, row in enumerate(reader, start=2):
        if None in row:
            raise UserError(f"{path}:{number}: more fields than the header has")
        row = {k: (v or "").strip() for k, v in row.items()}
        if not any(row.values()):
            continue
        where = f"{path}:{number}"
        sid = row[id_column]
        if not _PLAIN_ID.fullmatch(sid) or sid in RESERVED:
            raise UserError(f"{where}: subject {sid!r} cannot be a file name (letters, digits, . _ -)")
        if sid in seen:
            raise UserError(f"{where}: subject {sid!r} again (first on line {seen[sid]})")
        seen[sid] = number
        scene = pattern.replace("{subject}", label_of(sid)) if pattern is not None else row["scene"]
        items = _split(scene, where)
        if not items:
            raise UserError(f"{where}: subject {sid!r} has no scene")
        labels = _split(row.get("labels", ""), where)
        kept = {k: v for k, v in row.items() if k not in (id_column, "scene", "labels")}
        subjects.append(Subject(sid, tuple(_resolve(i, base) for i in items),
                                tuple(_resolve(i, base) for i in labels), kept, number))
    if not subjects:
        raise UserError(f"{path}: no subjects (only a header)")
    return subjects
