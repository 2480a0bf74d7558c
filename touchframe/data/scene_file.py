"""Scene files (TOML): what a session shows, and the embedded ``sample``.

A scene names files; it loads none of them. ``load_scene`` parses and validates the TOML
(strictly: an unknown key or a wrong type is a one-line ``DataError`` naming the key and the
file, because a misspelt ``lable`` silently ignored would show the wrong object); the volumes
and tractograms are opened (header only) when first asked for, and their voxels or points
read when first used. Paths are relative to the scene file, so a scene folder can move.

    [scene]                      # optional
    name = "my subject"

    [style]                      # defaults for every entry (all optional)
    hatching = "cross"           # one of HATCHING_STYLES
    line_spacing_px = 6.0
    stroke_width_px = 1.0
    fiber_halo_px = 3.0
    stipple_density = 1.0
    anaglyph = false

    [[context]]                  # iso-surfaces for context: a T1 with `iso`, a mask with `label`
    name = "brain"
    file = "brain_mask.nii.gz"
    label = 1                    # exactly one of iso = <number> / label = <int>
    hatching = "contour"         # optional, else style.hatching
    show = true                  # optional: false = listed, loaded only when switched on

    [[object]]                   # presegmented objects: label maps, each its own hatching style
    name = "ventricles"
    file = "ventricles.nii.gz"
    label = [1, 2]               # one label value or a list
    hatching = "stipple"

    [gray_matter]                # the map stippled on the cutting planes (probability 0..1)
    file = "gm.nii.gz"
    threshold = 0.5              # optional

    [white_matter]               # optional, same keys
    file = "wm.nii.gz"

    [[tractogram]]               # one or more .trk / .tck / .trx
    name = "arcuate"
    file = "af_l.trk"

The name ``sample`` (``load_scene("sample")``) is the embedded MNI sample,
``touchframe/sample/sample.toml``.
"""

from __future__ import annotations

import math
import os
import tomllib
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import IO, Any

from touchframe.data.errors import DataError
from touchframe.data.tractograms import TractogramFile, check_inside_volumes
from touchframe.data.volumes import Volume

SAMPLE = "sample"
"""The scene name that stands for the embedded sample wherever a scene is expected."""

HATCHING_STYLES = ("cross", "parallel", "contour", "stipple", "none")
"""Hatching style names a context or object may ask for (the renderer's registry keys)."""

_NUMBER = "a number"
_INT = "an integer"
_STR = "a string"
_BOOL = "true or false"
_INTS = "an integer or a list of integers"

_STYLE_KEYS = {"hatching": _STR, "line_spacing_px": _NUMBER, "stroke_width_px": _NUMBER,
               "fiber_halo_px": _NUMBER, "stipple_density": _NUMBER, "anaglyph": _BOOL}
_SECTIONS = {"scene": "table", "style": "table", "context": "array", "object": "array",
             "gray_matter": "table", "white_matter": "table", "tractogram": "array"}
_KEYS = {
    "scene": {"name": _STR, "description": _STR},
    "style": _STYLE_KEYS,
    "context": {"name": _STR, "file": _STR, "iso": _NUMBER, "label": _INT, "hatching": _STR,
                "show": _BOOL},
    "object": {"name": _STR, "file": _STR, "label": _INTS, "hatching": _STR, "show": _BOOL},
    "gray_matter": {"file": _STR, "threshold": _NUMBER},
    "white_matter": {"file": _STR, "threshold": _NUMBER},
    "tractogram": {"name": _STR, "file": _STR, "show": _BOOL},
}
_REQUIRED = {"context": ("name", "file"), "object": ("name", "file", "label"),
             "gray_matter": ("file",), "white_matter": ("file",), "tractogram": ("file",)}


@dataclass(frozen=True)
class StyleSpec:
    """Style defaults; every field has the renderer's default, a scene overrides some."""

    hatching: str = "cross"
    line_spacing_px: float = 6.0
    stroke_width_px: float = 1.0
    fiber_halo_px: float = 3.0
    stipple_density: float = 1.0
    anaglyph: bool = False


@dataclass(frozen=True)
class ContextSpec:
    """A context iso-surface: ``iso`` for a continuous volume (T1), ``label`` for a mask."""

    name: str
    path: Path
    iso: float | None
    label: int | None
    hatching: str
    show: bool = True


@dataclass(frozen=True)
class ObjectSpec:
    """A presegmented object: the voxels of ``path`` whose value is one of ``labels``."""

    name: str
    path: Path
    labels: tuple[int, ...]
    hatching: str
    show: bool = True


@dataclass(frozen=True)
class TissueSpec:
    """A tissue probability map (gray or white matter) for the cutting planes."""

    path: Path
    threshold: float = 0.5


@dataclass(frozen=True)
class TractogramSpec:
    name: str
    path: Path
    show: bool = True


@dataclass(frozen=True)
class SceneSpec:
    """A validated scene: what to load, where from; files are opened on first use.

    The cache (opened ``Volume`` / ``TractogramFile`` objects, keyed by path) is the only
    mutable part: a volume named twice (a T1 as context and as something else) is opened once.
    """

    source: str
    name: str
    contexts: tuple[ContextSpec, ...] = ()
    objects: tuple[ObjectSpec, ...] = ()
    gray_matter: TissueSpec | None = None
    white_matter: TissueSpec | None = None
    tractograms: tuple[TractogramSpec, ...] = ()
    style: StyleSpec = field(default_factory=StyleSpec)
    _cache: dict[Path, Any] = field(default_factory=dict, compare=False, repr=False)

    # -- what the scene names --------------------------------------------------------------

    def volume_entries(self) -> list[tuple[str, str, Path]]:
        """(role, name, path) of every volume, in file order: contexts, objects, tissue maps."""
        entries = [("context", c.name, c.path) for c in self.contexts]
        entries += [("object", o.name, o.path) for o in self.objects]
        for role, tissue in (("gray_matter", self.gray_matter), ("white_matter", self.white_matter)):
            if tissue is not None:
                entries.append((role, role, tissue.path))
        return entries

    # -- lazy opening ------------------------------------------------------------------------

    def volume(self, path: Path) -> Volume:
        """The volume at ``path`` (one of this scene's), opened on first use (header only)."""
        if path not in self._cache:
            self._cache[path] = Volume.from_path(path)
        return self._cache[path]

    def tractogram_file(self, path: Path) -> TractogramFile:
        """The tractogram file at ``path``, opened on first use (header only)."""
        if path not in self._cache:
            self._cache[path] = TractogramFile.from_path(path)
        return self._cache[path]

    def volumes(self) -> list[Volume]:
        """Every volume of the scene, opened (headers), each file once."""
        seen: dict[Path, Volume] = {}
        for _, _, path in self.volume_entries():
            if path not in seen:
                seen[path] = self.volume(path)
        return list(seen.values())

    def bounds(self, include_tractograms: bool = True):
        """World box (RAS+ mm) around everything in the scene, as ``touchframe.scene.Bounds``.

        Volumes need their headers only; tractograms need their points (skip them with
        ``include_tractograms=False`` when only the anatomy should frame the view). A scene
        with nothing in it gets the default MNI brain bounds.
        """
        from touchframe.scene import Bounds

        boxes = [v.world_bounds() for v in self.volumes()]
        if include_tractograms:
            for spec in self.tractograms:
                box = self.tractogram_file(spec.path).tractogram.bounds
                if box is not None:
                    boxes.append(box)
        if not boxes:
            return Bounds()
        ranges = tuple((min(b[a][0] for b in boxes), max(b[a][1] for b in boxes)) for a in range(3))
        # A flat box (one slice, one straight fiber) would be rejected by Bounds: give it 1 mm.
        ranges = tuple((lo, hi) if hi > lo else (lo - 0.5, hi + 0.5) for lo, hi in ranges)
        return Bounds(ranges)  # type: ignore[arg-type]

    def tractogram_warnings(self) -> list[str]:
        """Read every tractogram and return its warnings plus the outside-the-volumes check."""
        volumes = self.volumes()
        lines: list[str] = []
        for spec in self.tractograms:
            opened = self.tractogram_file(spec.path)
            tractogram = opened.tractogram
            lines.extend(opened.warnings)
            outside = check_inside_volumes(str(spec.path), tractogram, volumes)
            if outside:
                lines.append(outside)
        return lines


# -- reading ---------------------------------------------------------------------------------


def sample_path() -> Path:
    """The embedded sample's scene file (package data of ``touchframe.sample``)."""
    return Path(str(resources.files("touchframe.sample").joinpath("sample.toml")))


def load_scene(path_or_name: str | os.PathLike[str]) -> SceneSpec:
    """Read and validate a scene file; ``"sample"`` is the embedded sample. Opens no data."""
    if str(path_or_name) == SAMPLE:
        return scene_from_path(sample_path(), name_default="sample")
    return scene_from_path(Path(path_or_name))


def scene_from_path(path: Path, name_default: str | None = None) -> SceneSpec:
    if not path.exists():
        raise DataError(path, "no such scene file")
    if path.is_dir():
        raise DataError(path, "is a directory, not a scene file (.toml)")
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
        return SceneSpec(source=self.source, name=name, contexts=contexts, objects=objects,
                         gray_matter=self.tissue(doc, "gray_matter"),
                         white_matter=self.tissue(doc, "white_matter"),
                         tractograms=tractograms, style=style)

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
            if values and all(isinstance(v, int) and not isinstance(v, bool) for v in values):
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

    def context(self, raw: dict[str, Any], where: str, style: StyleSpec) -> ContextSpec:
        entry = self.table(raw, "context", where)
        if ("iso" in entry) == ("label" in entry):
            raise self.fail(where, "needs exactly one of 'iso' (a T1) or 'label' (a mask)")
        return ContextSpec(entry["name"], self.path(entry["file"], f"{where}.file"), entry.get("iso"),
                           entry.get("label"), self.hatching(entry, where, style), entry.get("show", True))

    def object(self, raw: dict[str, Any], where: str, style: StyleSpec) -> ObjectSpec:
        entry = self.table(raw, "object", where)
        return ObjectSpec(entry["name"], self.path(entry["file"], f"{where}.file"), entry["label"],
                          self.hatching(entry, where, style), entry.get("show", True))

    def tractogram(self, raw: dict[str, Any], where: str) -> TractogramSpec:
        entry = self.table(raw, "tractogram", where)
        path = self.path(entry["file"], f"{where}.file")
        return TractogramSpec(entry.get("name", path.stem), path, entry.get("show", True))

    def tissue(self, doc: dict[str, Any], kind: str) -> TissueSpec | None:
        if kind not in doc:
            return None
        entry = self.table(doc[kind], kind)
        threshold = entry.get("threshold", 0.5)
        if not 0.0 <= threshold <= 1.0:
            raise self.fail(f"{kind}.threshold", f"must be a probability in 0..1, got {threshold}")
        return TissueSpec(self.path(entry["file"], f"{kind}.file"), threshold)
