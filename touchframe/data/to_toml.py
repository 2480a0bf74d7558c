"""A ``SceneSpec`` written back as a commented TOML scene (``touchframe scene new``).

The inverse of ``from_toml``'s parser for what ``from_files`` builds: reading the text back
gives the same contexts, objects, tissue maps and tractograms (tests/test_scene_new.py), so
``scene new`` is the files' scene made editable, not a second description of it. Values the
files did not fix are written as what they resolved to (Otsu's iso, with a comment saying so),
so the file says exactly what will be drawn. Label groups are written by name (``"brain"``,
``"cortex"``); paths relative to the TOML's folder for files under it.
"""

from __future__ import annotations

import json
from pathlib import Path

from touchframe.data import freesurfer_lut
from touchframe.data.spec import ContextSpec, ObjectSpec, SceneSpec
from touchframe.view_names import FILES_VIEW, VIEWS


def _str(text: str) -> str:
    return json.dumps(text, ensure_ascii=False)  # a TOML basic string is a JSON string


def _path(path: Path, base: Path) -> str:
    """Relative to the TOML's folder when the file lies under it (the folder can move), else
    absolute (a ``../../`` chain breaks as soon as the TOML moves)."""
    return _str(path.relative_to(base).as_posix() if path.is_relative_to(base) else str(path))


def _labels(labels: tuple[int, ...]) -> str:
    group = freesurfer_lut.group_of(labels)
    if group is not None:
        return _str(group)
    if len(labels) == 1:
        return str(labels[0])
    return "[" + ", ".join(map(str, labels)) + "]"


def _label_comment(labels: tuple[int, ...]) -> str:
    group = freesurfer_lut.group_of(labels)
    if group == "brain":
        return "  # every structure of the segmentation"
    if group == "cortex":
        return "  # FreeSurfer cortex: aseg 3, 42 and aparc 1000-2999"
    if group is not None:
        return "  # " + ", ".join(f"{v} {freesurfer_lut.name_of(v)}" for v in labels)
    return ""


def _context(c: ContextSpec, spec: SceneSpec, base: Path) -> list[str]:
    lines = ["[[context]]", f"name = {_str(c.name)}", f"file = {_path(c.path, base)}"]
    if c.surface:
        lines[-1] += "  # a surface: drawn as it is"
    elif c.label is not None:
        lines.append(f"label = {_labels(c.label)}{_label_comment(c.label)}")
    else:
        iso, how = spec.iso_of(c)
        lines.append(f"iso = {iso:.6g}  # {how}; raise it to peel, lower it to grow the surface")
    lines.append(f"hatching = {_str(c.hatching)}")
    if not c.show:
        lines.append("show = false  # listed: loaded when switched on (the first volume gives the slices)")
    return lines


def _object(o: ObjectSpec, base: Path) -> list[str]:
    lines = ["[[object]]", f"name = {_str(o.name)}", f"file = {_path(o.path, base)}"]
    if not o.surface:
        lines.append(f"label = {_labels(o.labels)}{_label_comment(o.labels)}")
    lines.append(f"hatching = {_str(o.hatching)}")
    if not o.show:
        lines.append("show = false")
    return lines


def scene_toml(spec: SceneSpec, base: Path) -> str:
    """The TOML text of ``spec``; file paths relative to ``base`` (the TOML's folder)."""
    view = spec.view or (FILES_VIEW if spec.from_files else None)  # so the TOML starts as the files do
    out = [f"# touchframe scene, written by 'touchframe scene new' from: {spec.source}",
           "# Edit freely; 'touchframe scene check FILE' shows what it loads "
           "(keys: touchframe/data/from_toml.py).",
           "", "[scene]", f"name = {_str(spec.name)}",
           *([f"view = {_str(view)}  # the start view, framed: {', '.join(VIEWS)}"] if view else []),
           "", "[style]",
           f"hatching = {_str(spec.style.hatching)}  # cross, parallel, contour, stipple, none"]
    for c in spec.contexts:
        out += ["", *_context(c, spec, base)]
    for o in spec.objects:
        out += ["", *_object(o, base)]
    for key, tissue in (("gray_matter", spec.gray_matter), ("white_matter", spec.white_matter)):
        if tissue is None:
            continue
        out += ["", f"[{key}]", f"file = {_path(tissue.path, base)}"]
        if tissue.labels:
            out.append(f"label = {_labels(tissue.labels)}{_label_comment(tissue.labels)}")
        else:
            out.append(f"threshold = {tissue.threshold:g}")
    for t in spec.tractograms:
        out += ["", "[[tractogram]]", f"name = {_str(t.name)}", f"file = {_path(t.path, base)}"]
        if not t.show:
            out.append("show = false")
    return "\n".join(out) + "\n"
