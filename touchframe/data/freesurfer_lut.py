"""FreeSurfer's label numbers by name, so a scene can say ``label = "Left-Lateral-Ventricle"``.

Source: ``FreeSurferColorLUT.txt`` as shipped with FreeSurfer 7 (``$FREESURFER_HOME``; public,
also in the FreeSurfer GitHub repository under ``distribution/``): the numbers ``aseg.mgz``
and ``aparc+aseg.mgz`` use. Only the names a researcher asks for in an aseg/aparc are here
(the subcortical aseg structures and the Desikan-Killiany ``aparc`` cortical parcels, 1000 +
i on the left, 2000 + i on the right), not the whole 14 000-line table. FreeSurfer 6 called
the thalamus ``Left-Thalamus-Proper``; both spellings are accepted.

Groups name several labels at once (one object from several labels):
``cortex`` (aseg 3, 42 and every aparc cortical label 1000-2999, the gray matter the stipples
mark), ``lateral-ventricles`` (4, 5, 43, 44), ``brain`` (every label but 0 = Unknown: the
whole segmented brain, the outline a cut shows). Names are matched without regard to case.
"""

from __future__ import annotations

import difflib

ASEG: dict[int, str] = {
    0: "Unknown", 2: "Left-Cerebral-White-Matter", 3: "Left-Cerebral-Cortex", 4: "Left-Lateral-Ventricle",
    5: "Left-Inf-Lat-Vent", 7: "Left-Cerebellum-White-Matter", 8: "Left-Cerebellum-Cortex",
    10: "Left-Thalamus", 11: "Left-Caudate", 12: "Left-Putamen", 13: "Left-Pallidum", 14: "3rd-Ventricle",
    15: "4th-Ventricle", 16: "Brain-Stem", 17: "Left-Hippocampus", 18: "Left-Amygdala", 24: "CSF",
    26: "Left-Accumbens-area", 28: "Left-VentralDC", 30: "Left-vessel", 31: "Left-choroid-plexus",
    41: "Right-Cerebral-White-Matter", 42: "Right-Cerebral-Cortex", 43: "Right-Lateral-Ventricle",
    44: "Right-Inf-Lat-Vent", 46: "Right-Cerebellum-White-Matter", 47: "Right-Cerebellum-Cortex",
    49: "Right-Thalamus", 50: "Right-Caudate", 51: "Right-Putamen", 52: "Right-Pallidum",
    53: "Right-Hippocampus", 54: "Right-Amygdala", 58: "Right-Accumbens-area", 60: "Right-VentralDC",
    62: "Right-vessel", 63: "Right-choroid-plexus", 72: "5th-Ventricle", 77: "WM-hypointensities",
    80: "non-WM-hypointensities", 85: "Optic-Chiasm", 251: "CC_Posterior", 252: "CC_Mid_Posterior",
    253: "CC_Central", 254: "CC_Mid_Anterior", 255: "CC_Anterior",
}
"""aseg.mgz structures (FreeSurferColorLUT.txt, 0-255)."""

DESIKAN = ("unknown", "bankssts", "caudalanteriorcingulate", "caudalmiddlefrontal", "corpuscallosum",
           "cuneus", "entorhinal", "fusiform", "inferiorparietal", "inferiortemporal", "isthmuscingulate",
           "lateraloccipital", "lateralorbitofrontal", "lingual", "medialorbitofrontal", "middletemporal",
           "parahippocampal", "paracentral", "parsopercularis", "parsorbitalis", "parstriangularis",
           "pericalcarine", "postcentral", "posteriorcingulate", "precentral", "precuneus",
           "rostralanteriorcingulate", "rostralmiddlefrontal", "superiorfrontal", "superiorparietal",
           "superiortemporal", "supramarginal", "frontalpole", "temporalpole", "transversetemporal", "insula")
"""aparc (Desikan-Killiany) parcels: ``ctx-lh-NAME`` = 1000 + index, ``ctx-rh-NAME`` = 2000 + index."""

ALIASES = {"left-thalamus-proper": 10, "right-thalamus-proper": 49}
"""FreeSurfer 6 spellings."""

CORTEX_APARC = (1000, 2999)
"""aparc+aseg's cortical labels: every value in this range (inclusive) is cortex."""
MAX_LABEL = 14175
"""The largest number in FreeSurferColorLUT.txt (wm-rh-insula of aparc.a2009s)."""

GROUPS: dict[str, tuple[int, ...]] = {
    "cortex": (3, 42, *range(CORTEX_APARC[0], CORTEX_APARC[1] + 1)),
    "lateral-ventricles": (4, 5, 43, 44),
    "brain": tuple(range(1, MAX_LABEL + 1)),
}


def _names() -> dict[str, int]:
    names = {name.lower(): value for value, name in ASEG.items()}
    for i, parcel in enumerate(DESIKAN):
        names[f"ctx-lh-{parcel}"] = 1000 + i
        names[f"ctx-rh-{parcel}"] = 2000 + i
    names.update(ALIASES)
    return names


NAMES: dict[str, int] = _names()
"""Lower-case name -> label number."""


class UnknownLabel(ValueError):
    """A label name that is neither a FreeSurfer structure nor a group; ``str()`` is one line."""


def resolve(name: str) -> tuple[int, ...]:
    """The label numbers a name stands for: one for a structure, several for a group."""
    key = name.strip().lower()
    if key in GROUPS:
        return GROUPS[key]
    if key in NAMES:
        return (NAMES[key],)
    close = difflib.get_close_matches(key, [*NAMES, *GROUPS], n=3, cutoff=0.6)
    hint = f"; did you mean {', '.join(repr(_spelled(c)) for c in close)}?" if close else ""
    raise UnknownLabel(f"unknown label name {name!r} (FreeSurferColorLUT names such as "
                       f"'Left-Lateral-Ventricle', or a group: {', '.join(GROUPS)}){hint}")


def group_of(labels: tuple[int, ...]) -> str | None:
    """The group name whose labels are exactly ``labels`` (for writing a scene back), else None."""
    return next((name for name, values in GROUPS.items() if values == tuple(labels)), None)


def name_of(label: int) -> str | None:
    """FreeSurfer's name of one label number, if it is one of ours."""
    if label in ASEG:
        return ASEG[label]
    hemi, index = divmod(label, 1000)
    if hemi in (1, 2) and index < len(DESIKAN):
        return f"ctx-{'lh' if hemi == 1 else 'rh'}-{DESIKAN[index]}"
    return None


def _spelled(key: str) -> str:
    """The table's own spelling of a lower-case key."""
    if key in GROUPS:
        return key
    return name_of(NAMES[key]) or key


KNOWN = frozenset(NAMES.values())


def looks_like_freesurfer(values: set[int]) -> bool:
    """Label values that only a FreeSurfer segmentation would hold: white matter (2/41) next to
    cortex (3/42) or aparc parcels, and (nearly) every value one of FreeSurfer's structures. A
    0/1 mask fails the first test, a uint8 T1 (every value 0..255) the second."""
    if not (values & {2, 41}) or not (values & {3, 42} or any(1000 <= v < 3000 for v in values)):
        return False
    return len(values & KNOWN) >= 0.9 * len(values)
