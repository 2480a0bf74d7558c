"""What a ``SceneSpec`` has opened or computed: named caches, each holding one kind of value.

A scene names files; opening them (headers), reading their voxels and deriving masks from them
is done on first use and kept here, so a volume named twice (a T1 as context and as tissue map)
or a mask that the framing, the bounds and the renderer's inputs all ask for is made once.
Each cache is a ``Memo`` whose key and value types say what it holds; its only way in is
``get(key, make)`` (``make`` runs when the key is new) or ``put`` for a value opened elsewhere.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import TYPE_CHECKING, Generic, TypeVar

import numpy as np

if TYPE_CHECKING:
    from touchframe.data.mesh_files import SurfaceFile
    from touchframe.data.tractogram_files import TractogramFile
    from touchframe.data.volumes import Volume

K = TypeVar("K")
V = TypeVar("V")

LabelsKey = tuple[Path, tuple[int, ...]]
"""A volume file and the label values taken from it."""


class Memo(Generic[K, V]):
    """One cache: a value per key, each made once."""

    def __init__(self) -> None:
        self._values: dict[K, V] = {}

    def get(self, key: K, make: Callable[[], V]) -> V:
        """The value for ``key``, made by ``make()`` the first time it is asked for."""
        if key not in self._values:
            self._values[key] = make()
        return self._values[key]

    def put(self, key: K, value: V) -> None:
        """Keep ``value`` for ``key`` (opened before the scene was made): later gets reuse it."""
        self._values[key] = value

    def __contains__(self, key: object) -> bool:
        return key in self._values

    def __len__(self) -> int:
        return len(self._values)

    def values(self) -> Iterator[V]:
        return iter(self._values.values())


@dataclass(eq=False)
class SceneCaches:
    """Every cache of one scene; ``SceneSpec.caches``. The spec's files are fixed, so nothing
    here goes stale; ``dataclasses.replace`` of a spec shares them."""

    volumes: Memo[Path, Volume] = field(default_factory=Memo)
    """Opened volume files (header read, voxels on first ``data``), by path (``SceneSpec.volume``)."""
    surfaces: Memo[Path, SurfaceFile] = field(default_factory=Memo)
    """Opened surface files (triangles read when used), by path (``SceneSpec.surface_file``)."""
    tractograms: Memo[Path, TractogramFile] = field(default_factory=Memo)
    """Opened tractogram files (header read), by path (``SceneSpec.tractogram_file``)."""
    otsu: Memo[Path, float] = field(default_factory=Memo)
    """Otsu's threshold of a volume file's voxels, by path (``SceneSpec.iso_of``)."""
    label_masks: Memo[LabelsKey, np.ndarray] = field(default_factory=Memo)
    """Read-only boolean masks of the voxels with those labels (``shown.volume_mask``)."""
    shown: Memo[str, np.ndarray] = field(default_factory=Memo)
    """(N, 3) world points of the shown anatomy, key ``"anatomy"`` (``shown.shown_points``)."""
    file_digests: Memo[Path, bytes] = field(default_factory=Memo)
    """BLAKE2 digest of a file's bytes, by path (``touchframe.commands.scene_inputs``)."""
    smoothed: Memo[LabelsKey, tuple[np.ndarray, np.ndarray]] = field(default_factory=Memo)
    """(smoothed float32 volume, affine) of a cropped label mask (``touchframe.commands.scene_inputs``)."""

    @property
    def empty(self) -> bool:
        """Nothing opened or made yet (a scene just read opens no file)."""
        return not any(len(getattr(self, f.name)) for f in fields(self))
