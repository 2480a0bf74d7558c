"""Data files as a scene: ``touchframe explore T1w.nii.gz tracts.tck --labels aparc+aseg.mgz``.

One way from files to a scene: this module builds the same ``SceneSpec`` a TOML file gives
(``scene new`` writes it back as TOML, ``touchframe.data.to_toml``), so ``scene check``,
``render`` and ``explore`` treat both alike.

Each file is recognized by extension, and by content where the extension says nothing:

- tractograms: the suffixes of ``tractogram_formats`` (``.trk``, ``.tck``, ``.trx``), or their
  magic bytes;
- surfaces: GIfTI (``.gii``, ``.gii.gz``, ``.surf.gii``) and FreeSurfer geometry (``lh.pial``,
  ``rh.white``… recognized by their magic number whatever the name);
- volumes: NIfTI-1/2 (``.nii``, ``.nii.gz``, ``.img``/``.hdr``) and MGH/MGZ; a volume is a
  *label map* when ``--labels`` names it, or when its voxels are integers, piecewise constant
  (most voxels inside equal their neighbour: a scan's noise never is) and either few (at most
  64; 4096 when the name says aseg, aparc, parc, seg, label, mask or atlas) or FreeSurfer's
  segmentation numbers; otherwise it is *continuous* (a T1) and gets Otsu's iso;
- a folder: a FreeSurfer subject (``mri/``, ``surf/``) opens as its T1 (``T1.mgz``), its
  segmentation (``aparc+aseg.mgz``, else ``aseg.mgz``) and its pial surfaces;
- a subject's ``mri/T1.mgz`` (or ``brain.mgz``, ``orig.mgz``, ``norm.mgz``) named with no label
  map or surface: its sibling ``brainmask.mgz`` (every voxel above 0), else ``aseg.mgz`` (the
  ``brain`` group), is the shown context, so the brain is drawn, not the scalp; only as the
  context, so the T1 is what the cuts stipple (``SUBJECT_MASKS``).

What the files become (what a researcher would draw, written out by ``scene new``):

- surfaces: context surfaces, drawn as they are; then the volumes are listed but hidden
  (``show = false``): the first of them gives the cutting planes their slice faces;
- a FreeSurfer segmentation: the context ``brain`` (label group ``brain``: every structure,
  shown only where no surface is given), the object ``ventricles`` (lateral ventricles,
  stippled, where present) and the gray matter for the stipples (group ``cortex``: aseg 3/42
  and the aparc cortical labels 1000-2999);
- another label map: an object of its labels; but the first mask of a single label (a brain
  mask) is the shown context where no surface or segmentation is (as in the sample);
- continuous volumes: the first is the shown context where nothing above is, the others hidden;
- tractograms: one entry each.

Errors are one line naming the file (``DataError``): an unknown kind of file, a folder that
is not a FreeSurfer subject, two volumes that do not overlap (another subject or space), a
tractogram with no point inside any volume or surface (the voxel-vs-mm hint of
``tractograms.check_inside_volumes``).
"""

from __future__ import annotations

import re
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from touchframe.data import freesurfer_lut, tractogram_formats
from touchframe.data.errors import DataError
from touchframe.data.spec import (
    ContextSpec,
    ObjectSpec,
    SceneSpec,
    TissueSpec,
    TractogramSpec,
    is_scene_path,
    is_surface_path,
)
from touchframe.data.tractogram_files import check_inside_volumes
from touchframe.data.volumes import Volume

VOLUME_SUFFIXES = (".nii", ".nii.gz", ".mgz", ".mgh", ".img", ".hdr", ".img.gz")
LABEL_NAME = re.compile(r"aseg|aparc|parc|seg|label|mask|atlas", re.IGNORECASE)
"""File names that say "label map" (aseg.mgz, aparc+aseg.mgz, wmparc.mgz, brain_mask.nii.gz)."""
MAX_MASK_LABELS = 64
"""An integer volume with at most this many distinct values is a label map."""
MAX_NAMED_LABELS = 4096
"""... and with at most this many when its name says it is one (an atlas of many regions)."""
MIN_PIECEWISE = 0.6
"""A label map: at least this share of its non-zero voxels equal their next voxel along i
(measured: 0.82 for the sample's ventricles, 0.98 for its brain mask, 0.91 for an aseg made
from its tissue maps, 0.77 for the tests' 4 mm aseg; 0.09 for the sample's uint8 T1)."""
SUBJECT_T1 = ("T1.mgz", "brain.mgz", "orig.mgz", "norm.mgz")
SUBJECT_SEGMENTATION = ("aparc+aseg.mgz", "aseg.mgz")
SUBJECT_SURFACES = ("lh.pial", "rh.pial")
SUBJECT_MASKS = ("brainmask.mgz", "aseg.mgz")
"""A named subject T1's siblings that give the brain's surface (the first found)."""
_NIFTI_MAGIC = (b"n+1\0", b"ni1\0", b"n+2\0", b"ni2\0")


# -- recognition -----------------------------------------------------------------------------------


def _has_suffix(path: Path, suffixes: Sequence[str]) -> bool:
    name = path.name.lower()
    return any(name.endswith(s) for s in suffixes)


def _sniff_volume(path: Path) -> bool:
    """A NIfTI or MGH file by content (for names without an extension)."""
    import gzip

    try:
        with open(path, "rb") as handle:
            head = handle.read(352)
        if head[:2] == b"\x1f\x8b":
            with gzip.open(path, "rb") as handle:
                head = handle.read(352)
    except (OSError, EOFError, gzip.BadGzipFile):
        return False
    return head[344:348] in _NIFTI_MAGIC or head[4:8] in _NIFTI_MAGIC or head[:4] == b"\0\0\0\1"


def kind_of(path: Path) -> str:
    """``tractogram``, ``surface``, ``volume`` or ``folder``; a ``DataError`` for anything else."""
    if not path.exists():
        raise DataError(path, "no such file or folder")
    if path.is_dir():
        return "folder"
    if tractogram_formats.by_suffix(path) is not None:
        return "tractogram"
    if is_surface_path(path):
        return "surface"
    if _has_suffix(path, VOLUME_SUFFIXES) or _sniff_volume(path):
        return "volume"
    if tractogram_formats.by_content(path) is not None:
        return "tractogram"
    raise DataError(path, "unknown kind of file: expected a volume (.nii, .nii.gz, .mgz, .mgh), a surface "
                          f"(lh.pial, .gii), a tractogram ({tractogram_formats.suffix_text()}), a FreeSurfer "
                          "subject folder or a scene (.toml)")


def subject_files(folder: Path) -> list[tuple[Path, str]]:
    """(path, role) of what a FreeSurfer subject folder opens as: T1, segmentation, pial surfaces."""
    mri, surf = folder / "mri", folder / "surf"
    if not (mri.is_dir() or surf.is_dir()):
        raise DataError(folder, "a folder, but not a FreeSurfer subject (no mri/ or surf/ in it); "
                                "name its files instead")
    found: list[tuple[Path, str]] = []
    t1 = next((mri / n for n in SUBJECT_T1 if (mri / n).is_file()), None)
    if t1 is not None:
        found.append((t1, "volume"))
    seg = next((mri / n for n in SUBJECT_SEGMENTATION if (mri / n).is_file()), None)
    if seg is not None:
        found.append((seg, "labels"))
    found += [(surf / n, "surface") for n in SUBJECT_SURFACES if (surf / n).is_file()]
    if not found:
        raise DataError(folder, f"a FreeSurfer subject folder without {' or '.join(SUBJECT_T1[:1])}, "
                                f"{' or '.join(SUBJECT_SEGMENTATION)} or {', '.join(SUBJECT_SURFACES)}")
    return found


def subject_mask(entries: Sequence[tuple[Path, str]]) -> list[tuple[Path, str]]:
    """[(sibling, "brain")] when the only anatomy named is a FreeSurfer subject's T1 (in ``mri/``)
    and a ``SUBJECT_MASKS`` file lies next to it; else []. Without one the T1's own iso-surface,
    the head, is the context."""
    anatomy = [(p, k) for p, k in entries if k in ("volume", "labels", "surface", "brain")]
    if len(anatomy) != 1 or anatomy[0][1] != "volume":
        return []
    t1 = anatomy[0][0]
    if t1.name not in SUBJECT_T1 or t1.parent.name != "mri":
        return []
    mask = next((t1.parent / n for n in SUBJECT_MASKS if (t1.parent / n).is_file()), None)
    return [] if mask is None else [(mask, "brain")]


def label_values(volume: Volume, limit: int = MAX_MASK_LABELS) -> set[int] | None:
    """The distinct values of an integer-valued volume: None where it is not integer valued,
    or has more than ``limit`` values and is not a FreeSurfer segmentation."""
    values = distinct_labels(volume)
    if values is None:
        return None
    return values if len(values) <= limit or freesurfer_lut.looks_like_freesurfer(values) else None


def distinct_labels(volume: Volume) -> set[int] | None:
    """The distinct values of a volume that can be a label map (integer, 0..MAX_LABEL, piecewise
    constant), else None. Reads the voxels; a T1 usually fails the quick probe of every 4th."""
    data = volume.data
    probe = data[::4, ::4, ::4]
    if not np.array_equal(probe, np.round(probe)) or not np.array_equal(data, np.round(data)):
        return None
    lo, hi = float(data.min()), float(data.max())
    if lo < 0 or hi > freesurfer_lut.MAX_LABEL:
        return None
    inside = data[:-1] != 0
    if np.count_nonzero(inside) and np.count_nonzero((data[:-1] == data[1:]) & inside) < \
            MIN_PIECEWISE * np.count_nonzero(inside):
        return None
    counts = np.bincount(data.astype(np.int64).ravel())
    return {int(v) for v in np.flatnonzero(counts)}


# -- the scene ---------------------------------------------------------------------------------------


def _stem(path: Path) -> str:
    name = path.name
    for suffix in (".nii.gz", ".img.gz", ".surf.gii", ".gii.gz", ".gii", ".nii", ".mgz", ".mgh", ".img",
                   ".hdr", *tractogram_formats.suffixes()):
        if name.lower().endswith(suffix):
            return name[: -len(suffix)] or name
    return name


class _Names:
    """Unique entry names per kind: the file's stem, then stem_2, stem_3…"""

    def __init__(self) -> None:
        self.used: set[str] = set()

    def __call__(self, wanted: str) -> str:
        name, n = wanted, 1
        while name in self.used:
            n += 1
            name = f"{wanted}_{n}"
        self.used.add(name)
        return name


def scene_from_files(items: Sequence[str], labels: Sequence[str] = (), hatching: str = "cross") -> SceneSpec:
    """The ``SceneSpec`` of data files and folders (``labels``: files forced to be label maps)."""
    entries: list[tuple[Path, str]] = []
    name = None
    for item in [*items, *labels]:
        if item == "sample" or is_scene_path(item):
            raise DataError(item, "a scene (.toml or 'sample') stands alone: name it without data files, "
                                  "or add the files to the scene")
    for item in items:
        path = Path(item).expanduser()
        kind = kind_of(path)
        if kind == "folder":
            entries += subject_files(path)
            name = name or path.resolve().name
        else:
            entries.append((path, kind))
    # the command line's own shape: a --labels file as ``--labels FILE``, not as one more source
    source = " ".join([*(str(p) for p, _ in entries), *(f"--labels {Path(i).expanduser()}" for i in labels)])
    for item in labels:
        path = Path(item).expanduser()
        if kind_of(path) != "volume":
            raise DataError(path, "--labels needs a label volume (e.g. aparc+aseg.mgz, a NIfTI of labels)")
        entries.append((path, "labels"))
    if not entries:
        raise DataError("scene", "no files named")
    entries += subject_mask(entries)
    return _Builder(entries, name or _stem(entries[0][0]), hatching, source).spec()


class _Builder:
    def __init__(self, entries: list[tuple[Path, str]], name: str, hatching: str,
                 source: str | None = None) -> None:
        self.name = name
        self.hatching = hatching
        self.paths = [p.resolve() for p, _ in entries]
        self.source = " ".join(str(p) for p, _ in entries) if source is None else source
        self.volumes: dict[Path, Volume] = {}
        self.values: dict[Path, set[int] | None] = {}
        self.kinds: list[tuple[Path, str]] = []
        for (raw, kind), path in zip(entries, self.paths, strict=True):
            if kind in ("volume", "labels", "brain"):
                volume = self.volumes.setdefault(path, Volume.from_path(raw))
                self._check_overlap(path, volume)
                if kind == "volume" and self._is_label_map(path, volume):
                    kind = "labels"
            self.kinds.append((path, kind))

    def _values(self, path: Path) -> set[int] | None:
        """``distinct_labels`` of one of the volumes, computed once."""
        if path not in self.values:
            self.values[path] = distinct_labels(self.volumes[path])
        return self.values[path]

    def _is_label_map(self, path: Path, volume: Volume) -> bool:
        values = self._values(path)
        limit = MAX_NAMED_LABELS if LABEL_NAME.search(_stem(path)) else MAX_MASK_LABELS
        return values is not None and (len(values) <= limit or freesurfer_lut.looks_like_freesurfer(values))

    def _check_overlap(self, path: Path, volume: Volume) -> None:
        box = np.asarray(volume.world_bounds())
        for other_path, other in self.volumes.items():
            if other_path == path:
                continue
            theirs = np.asarray(other.world_bounds())
            if np.any(box[:, 1] < theirs[:, 0]) or np.any(theirs[:, 1] < box[:, 0]):
                gap = np.maximum(theirs[:, 0] - box[:, 1], box[:, 0] - theirs[:, 1]).max()
                raise DataError(path, f"does not overlap {other_path.name} (the boxes are {gap:.0f} mm "
                                      "apart): another subject, or another space?")

    def spec(self) -> SceneSpec:
        names, object_names, tractogram_names = _Names(), _Names(), _Names()  # unique per kind
        surfaces = [p for p, k in self.kinds if k == "surface"]
        continuous = [p for p, k in self.kinds if k == "volume"]
        label_maps = [(p, self._values(p) or set()) for p, k in self.kinds if k == "labels"]
        segmentations = [(p, v) for p, v in label_maps if freesurfer_lut.looks_like_freesurfer(v)]
        others = [(p, v) for p, v in label_maps if not freesurfer_lut.looks_like_freesurfer(v)]
        contexts: list[ContextSpec] = [ContextSpec(names(_stem(p)), p, None, None, self.hatching, True, True)
                                       for p in surfaces]
        objects: list[ObjectSpec] = []
        gray = None
        shown = bool(surfaces)
        for path in (p for p, k in self.kinds if k == "brain"):  # a subject T1's brainmask or aseg
            mask = (freesurfer_lut.GROUPS["brain"] if path.name == "aseg.mgz"
                    else tuple(range(1, int(np.ceil(float(self.volumes[path].data.max()))) + 1)))
            contexts.append(ContextSpec(names("brain"), path, None, mask, self.hatching, not shown))
            shown = True
        for path, values in segmentations[:1]:
            contexts.append(ContextSpec(names("brain"), path, None, freesurfer_lut.GROUPS["brain"],
                                        self.hatching, not shown))
            shown = True
            ventricles = freesurfer_lut.GROUPS["lateral-ventricles"]
            if any(v in values for v in ventricles):
                objects.append(ObjectSpec(object_names("ventricles"), path, ventricles, "stipple"))
            if any(v in values for v in freesurfer_lut.GROUPS["cortex"][:2]) or any(
                    1000 <= v < 3000 for v in values):
                gray = TissueSpec(path, 0.5, freesurfer_lut.GROUPS["cortex"])
        for path, values in others:
            found = tuple(sorted(v for v in values if v != 0))
            if not shown and len(found) == 1:  # a brain mask: the context, as in the sample
                contexts.append(ContextSpec(names(_stem(path)), path, None, found, self.hatching))
                shown = True
            elif found:
                objects.append(ObjectSpec(object_names(_stem(path)), path, found, "stipple"))
        for path in continuous:
            contexts.append(ContextSpec(names(_stem(path)), path, None, None, self.hatching, not shown))
            shown = True
        tractograms = tuple(TractogramSpec(tractogram_names(_stem(p)), p)
                            for p, k in self.kinds if k == "tractogram")
        spec = SceneSpec(source=self.source, name=self.name, contexts=tuple(contexts), objects=tuple(objects),
                         gray_matter=gray, tractograms=tractograms, from_files=True)
        for path, volume in self.volumes.items():
            spec.caches.volumes.put(path, volume)  # opened here already: the spec reuses them
        self._check_tractograms(spec)
        return spec

    def _check_tractograms(self, spec: SceneSpec) -> None:
        """A tractogram with no point inside any volume or surface box is an error here: named on
        a command line next to the anatomy, it would show nothing where the anatomy is."""
        boxes = [*spec.volumes(), *spec.surfaces()]
        if not boxes:
            return
        for t in spec.tractograms:
            points = spec.tractogram_file(t.path).check_points()  # a big .tck: a sample
            if len(points) == 0:
                continue
            if not any(np.any(box.contains(points)) for box in boxes):
                message = check_inside_volumes(str(t.path), points, boxes) or ""
                raise DataError(t.path, message.split(": warning: ", 1)[-1]
                                or "no point lies inside any volume or surface")
