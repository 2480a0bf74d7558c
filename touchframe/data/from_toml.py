"""Scene files (TOML): what a session shows, and the embedded ``sample``.

A scene is a ``SceneSpec``. It comes from a TOML file (this module), from data files named on
the command line (``touchframe.data.from_files``, which builds the same ``SceneSpec``; ``scene
new`` writes it back as TOML with ``touchframe.data.to_toml``), or is the sample.

A scene names files; it loads none of them. ``load_scene`` parses and validates the TOML
(strictly: an unknown key or a wrong type is a one-line ``DataError`` naming the key and the
file, because a misspelt ``lable`` silently ignored would show the wrong object); the volumes
and tractograms are opened (header only) when first asked for, and their voxels or points
read when first used. Paths are relative to the scene file, so a scene folder can move.

    [scene]                      # optional
    name = "my subject"
    view = "left"                # optional: start from this view, framed (touchframe.view_framing)

    [style]                      # defaults for every entry (all optional)
    hatching = "cross"           # one of HATCHING_STYLES
    line_spacing_px = 6.0
    stroke_width_px = 1.0
    fiber_halo_px = 3.0
    stipple_density = 1.0
    anaglyph = false
    selection = "boxes"          # the fiber selection regions: "boxes" or "spheres"
    fibers = "lines"             # "lines", "endpoints" (dots on the surface) or "both"
    endpoint_snap_mm = 6.0       # an end point this near a context surface is drawn on it
    endpoint_mm = 1.5            # end dots' radius in mm
    clip = "none"                # selection mode: whole fibers, or only "inside" / "between" the regions

    [[context]]                  # iso-surfaces for context: a T1 with `iso`, a mask with `label`
    name = "brain"
    file = "brain_mask.nii.gz"   # NIfTI-1/2 or MGH/MGZ; or a surface (lh.pial, .gii): drawn as it is
    label = 1                    # at most one of iso = <number> / label = <int, name or list>;
                                 # neither: a surface file, or iso from the histogram (Otsu)
    hatching = "contour"         # optional, else style.hatching
    show = true                  # optional: false = listed, loaded only when switched on

    [[object]]                   # presegmented objects: label maps, each its own hatching style
    name = "ventricles"
    file = "ventricles.nii.gz"
    label = [1, 2]               # label values or FreeSurfer names ("Left-Lateral-Ventricle",
                                 # group "lateral-ventricles"); none for a surface file
    hatching = "stipple"

    [gray_matter]                # the map stippled on the cutting planes (probability 0..1)
    file = "gm.nii.gz"
    threshold = 0.5              # optional
    label = "cortex"             # optional: the file is a label map (aseg, aparc+aseg) and these
                                 # labels are the gray matter (touchframe.data.freesurfer_lut)

    [white_matter]               # optional, same keys
    file = "wm.nii.gz"

    [[tractogram]]               # one or more .trk / .tck / .trx
    name = "arcuate"
    file = "af_l.trk"
    fibers = "both"              # optional, else style.fibers

The name ``sample`` (``load_scene("sample")``) is the embedded MNI sample,
``touchframe/sample/sample.toml``.

Which volume the cutting planes cut: the first shown context volume; in a scene whose shown
contexts are all surface files, the first context volume even if hidden (``show = false``:
its iso-surface is not drawn, its voxels give the slice faces). A scene of surfaces and no
volume is cut with the surfaces' own inside as that volume (``touchframe.data.voxelize``).
"""

from __future__ import annotations

import dataclasses
import math
import tomllib
from importlib import resources
from pathlib import Path
from typing import IO, Any

from touchframe.data import freesurfer_lut
from touchframe.data.errors import DataError
from touchframe.data.spec import (
    SAMPLE,
    ContextSpec,
    ObjectSpec,
    SceneSpec,
    StyleSpec,
    TissueSpec,
    TractogramSpec,
    is_scene_path,
    is_surface_path,
)
from touchframe.scene import SELECTIONS
from touchframe.style_names import OVERRIDES, override_problem
from touchframe.view_names import VIEWS

HATCHING_STYLES = ("cross", "parallel", "contour", "stipple", "none")
"""Hatching style names a context or object may ask for (the renderer's registry keys)."""

_NUMBER = "a number"
_INT = "an integer"
_STR = "a string"
_BOOL = "true or false"
_INTS = "an integer or a label name, or a list of them"

_STYLE_KEYS = {"hatching": _STR, "line_spacing_px": _NUMBER, "stroke_width_px": _NUMBER,
               "fiber_halo_px": _NUMBER, "stipple_density": _NUMBER, "anaglyph": _BOOL,
               "selection": _STR, "fibers": _STR, "clip": _STR, "endpoint_snap_mm": _NUMBER,
               "endpoint_mm": _NUMBER}
_SECTIONS = {"scene": "table", "style": "table", "context": "array", "object": "array",
             "gray_matter": "table", "white_matter": "table", "tractogram": "array"}
_KEYS = {
    "scene": {"name": _STR, "description": _STR, "view": _STR},
    "style": _STYLE_KEYS,
    "context": {"name": _STR, "file": _STR, "iso": _NUMBER, "label": _INTS, "hatching": _STR,
                "show": _BOOL},
    "object": {"name": _STR, "file": _STR, "label": _INTS, "hatching": _STR, "show": _BOOL},
    "gray_matter": {"file": _STR, "threshold": _NUMBER, "label": _INTS},
    "white_matter": {"file": _STR, "threshold": _NUMBER},
    "tractogram": {"name": _STR, "file": _STR, "show": _BOOL, "fibers": _STR},
}
_REQUIRED = {"context": ("name", "file"), "object": ("name", "file"),
             "gray_matter": ("file",), "white_matter": ("file",), "tractogram": ("file",)}


# -- reading ---------------------------------------------------------------------------------


def sample_path() -> Path:
    """The embedded sample's scene file (package data of ``touchframe.sample``)."""
    return Path(str(resources.files("touchframe.sample").joinpath("sample.toml")))


def load_scene(what: Any) -> SceneSpec:
    """The scene a command line names: ``"sample"``, a scene file (``.toml``: read and
    validated, no data opened), or data files and folders (one path, a list of paths, or a
    ``touchframe.data.scene_args.SceneRequest`` with ``--labels``): ``from_files.scene_from_files``."""
    from touchframe.data.scene_args import SceneRequest

    request = what if isinstance(what, SceneRequest) else SceneRequest.of(what)
    spec = _load(request)
    if request.style:
        spec = with_style(spec, dict(request.style))
    return spec if request.view is None else dataclasses.replace(spec, view=request.view)


def with_style(spec: SceneSpec, overrides: dict[str, str]) -> SceneSpec:
    """``spec`` with the command line's ``[style]`` keys (``--fibers``, ``--clip``) over the
    scene's; ``--fibers`` is over each tractogram's own too (the command line says it last)."""
    for key, value in overrides.items():
        problem = override_problem(key, value)
        if problem:
            raise DataError(spec.source, problem)
    spec = dataclasses.replace(spec, style=dataclasses.replace(spec.style, **overrides))
    if "fibers" in overrides:
        spec = dataclasses.replace(spec, tractograms=tuple(dataclasses.replace(t, fibers=None)
                                                           for t in spec.tractograms))
    return spec


def _load(request: Any) -> SceneSpec:
    if len(request.items) == 1 and not request.labels:
        only = request.items[0]
        if only == SAMPLE:
            return scene_from_path(sample_path(), name_default="sample")
        if is_scene_path(only):
            return scene_from_path(Path(only))
    from touchframe.data.from_files import scene_from_files

    return scene_from_files(request.items, request.labels)


def scene_from_path(path: Path, name_default: str | None = None) -> SceneSpec:
    if not path.exists():
        raise DataError(path, "no such scene file")
    if path.is_dir():
        raise DataError(path, "is a directory, not a scene file (.toml)")  # folders: from_files
    try:
        with open(path, "rb") as stream:
            return scene_from_stream(stream, str(path), path.resolve().parent, name_default)
    except OSError as exc:
        raise DataError(path, f"cannot read: {exc.strerror or exc}") from None


def scene_from_stream(stream: IO[bytes], source: str, base: Path,
                      name_default: str | None = None) -> SceneSpec:
    """Parse scene TOML from a binary stream; relative paths resolve against ``base``."""
    try:
        doc = tomllib.load(stream)
    except tomllib.TOMLDecodeError as exc:
        raise DataError(source, f"not valid TOML: {exc}") from None
    except UnicodeDecodeError:
        raise DataError(source, "not valid TOML: not UTF-8 text") from None
    return _Parser(source, base).scene(doc, name_default)


class _Parser:
    """Validation scratch for one file: the source for messages, the base for paths."""

    def __init__(self, source: str, base: Path) -> None:
        self.source = source
        self.base = base

    def fail(self, where: str, message: str) -> DataError:
        return DataError(self.source, f"{where}: {message}")

    def scene(self, doc: dict[str, Any], name_default: str | None) -> SceneSpec:
        for key, value in doc.items():
            kind = _SECTIONS.get(key)
            if kind is None:
                raise self.fail(key, f"unknown section (known: {', '.join(_SECTIONS)})")
            if kind == "table" and not isinstance(value, dict):
                raise self.fail(key, f"must be a table [{key}]")
            if kind == "array" and not (isinstance(value, list) and all(isinstance(v, dict) for v in value)):
                raise self.fail(key, f"must be an array of tables [[{key}]]")
        head = self.table(doc.get("scene", {}), "scene")
        style = StyleSpec(**self.table(doc.get("style", {}), "style"))
        if style.hatching not in HATCHING_STYLES:
            raise self.fail("style.hatching", f"unknown style {style.hatching!r} "
                                              f"(known: {', '.join(HATCHING_STYLES)})")
        if style.selection not in SELECTIONS:
            raise self.fail("style.selection", f"must be one of {', '.join(map(repr, SELECTIONS))}, "
                                               f"got {style.selection!r}")
        for key, allowed in OVERRIDES.items():
            if hasattr(style, key) and getattr(style, key) not in allowed:
                raise self.fail(f"style.{key}", f"must be one of {', '.join(map(repr, allowed))}, "
                                                f"got {getattr(style, key)!r}")
        if style.endpoint_snap_mm < 0:
            raise self.fail("style.endpoint_snap_mm", f"must be at least 0, got {style.endpoint_snap_mm!r}")
        if style.endpoint_mm <= 0:
            raise self.fail("style.endpoint_mm", f"must be positive, got {style.endpoint_mm!r}")
        contexts = tuple(self.context(entry, f"context[{i + 1}]", style)
                         for i, entry in enumerate(doc.get("context", [])))
        objects = tuple(self.object(entry, f"object[{i + 1}]", style)
                        for i, entry in enumerate(doc.get("object", [])))
        tractograms = tuple(self.tractogram(entry, f"tractogram[{i + 1}]")
                            for i, entry in enumerate(doc.get("tractogram", [])))
        for kind, items in (("context", contexts), ("object", objects), ("tractogram", tractograms)):
            names = [item.name for item in items]
            for name in names:
                if names.count(name) > 1:
                    raise self.fail(kind, f"name {name!r} is used twice")
        name = head.get("name") or name_default or Path(self.source).stem
        view = head.get("view")
        if view is not None and view not in VIEWS:
            raise self.fail("scene.view", f"unknown view {view!r} (known: {', '.join(VIEWS)})")
        return SceneSpec(source=self.source, name=name, contexts=contexts, objects=objects,
                         gray_matter=self.tissue(doc, "gray_matter"),
                         white_matter=self.tissue(doc, "white_matter"),
                         tractograms=tractograms, style=style, view=view)

    def table(self, entry: dict[str, Any], kind: str, where: str | None = None) -> dict[str, Any]:
        """Check keys and value types of one table; return it with ints made floats where due."""
        where = where or kind
        known = _KEYS[kind]
        out: dict[str, Any] = {}
        for key, value in entry.items():
            expected = known.get(key)
            if expected is None:
                raise self.fail(where, f"unknown key {key!r} (known: {', '.join(known)})")
            out[key] = self.value(value, expected, f"{where}.{key}")
        for key in _REQUIRED.get(kind, ()):
            if key not in out:
                raise self.fail(where, f"missing key {key!r}")
        return out

    def value(self, value: Any, expected: str, where: str) -> Any:
        is_int = isinstance(value, int) and not isinstance(value, bool)
        if expected == _NUMBER and (is_int or isinstance(value, float)):
            if not math.isfinite(value):
                raise self.fail(where, f"must be finite, got {value!r}")
            return float(value)
        if (expected == _INT and is_int) or (expected == _STR and isinstance(value, str)) or (
                expected == _BOOL and isinstance(value, bool)):
            return value
        if expected == _INTS:
            values = value if isinstance(value, list) else [value]
            if values and all((isinstance(v, int) and not isinstance(v, bool)) or isinstance(v, str)
                              for v in values):
                return tuple(values)
        raise self.fail(where, f"must be {expected}, got {type(value).__name__} {value!r}"[:200])

    def path(self, text: str, where: str) -> Path:
        if not text.strip():
            raise self.fail(where, "file must not be empty")
        path = Path(text).expanduser()
        return path if path.is_absolute() else self.base / path

    def hatching(self, entry: dict[str, Any], where: str, style: StyleSpec) -> str:
        hatching = entry.get("hatching", style.hatching)
        if hatching not in HATCHING_STYLES:
            raise self.fail(f"{where}.hatching", f"unknown style {hatching!r} "
                                                 f"(known: {', '.join(HATCHING_STYLES)})")
        return hatching

    def labels(self, entry: dict[str, Any], where: str) -> tuple[int, ...] | None:
        """``label`` as label values: integers as they are, names through FreeSurfer's table."""
        if "label" not in entry:
            return None
        out: list[int] = []
        for item in entry["label"]:
            if isinstance(item, str):
                try:
                    out.extend(freesurfer_lut.resolve(item))
                except freesurfer_lut.UnknownLabel as exc:
                    raise self.fail(f"{where}.label", str(exc)) from None
            else:
                out.append(item)
        return tuple(dict.fromkeys(out))

    def context(self, raw: dict[str, Any], where: str, style: StyleSpec) -> ContextSpec:
        entry = self.table(raw, "context", where)
        path = self.path(entry["file"], f"{where}.file")
        surface = is_surface_path(path)
        if "iso" in entry and "label" in entry:
            raise self.fail(where, "needs exactly one of 'iso' (a T1) or "
                                   "'label' (a mask), not both (neither: iso from the histogram)")
        if surface and ("iso" in entry or "label" in entry):
            raise self.fail(where, f"{path.name} is a surface file, drawn as it is: no 'iso' or 'label'")
        return ContextSpec(entry["name"], path, entry.get("iso"), self.labels(entry, where),
                           self.hatching(entry, where, style), entry.get("show", True), surface)

    def object(self, raw: dict[str, Any], where: str, style: StyleSpec) -> ObjectSpec:
        entry = self.table(raw, "object", where)
        path = self.path(entry["file"], f"{where}.file")
        surface = is_surface_path(path)
        labels = self.labels(entry, where)
        if surface and labels is not None:
            raise self.fail(where, f"{path.name} is a surface file, drawn as it is: no 'label'")
        if not surface and labels is None:
            raise self.fail(where, "missing key 'label'")
        return ObjectSpec(entry["name"], path, labels or (), self.hatching(entry, where, style),
                          entry.get("show", True), surface)

    def tractogram(self, raw: dict[str, Any], where: str) -> TractogramSpec:
        entry = self.table(raw, "tractogram", where)
        path = self.path(entry["file"], f"{where}.file")
        fibers = entry.get("fibers")
        if fibers is not None and fibers not in OVERRIDES["fibers"]:
            raise self.fail(f"{where}.fibers", f"must be one of {', '.join(map(repr, OVERRIDES['fibers']))}, "
                                               f"got {fibers!r}")
        return TractogramSpec(entry.get("name", path.stem), path, entry.get("show", True), fibers)

    def tissue(self, doc: dict[str, Any], kind: str) -> TissueSpec | None:
        if kind not in doc:
            return None
        entry = self.table(doc[kind], kind)
        threshold = entry.get("threshold", 0.5)
        if not 0.0 <= threshold <= 1.0:
            raise self.fail(f"{kind}.threshold", f"must be a probability in 0..1, got {threshold}")
        return TissueSpec(self.path(entry["file"], f"{kind}.file"), threshold,
                          self.labels(entry, kind) or ())
