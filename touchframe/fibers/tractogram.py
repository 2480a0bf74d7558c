"""A tractogram as two flat arrays: every point, and where each streamline starts.

Why packed arrays rather than a list of (n, 3) arrays: 10^6 streamlines as Python objects
cost ~100 bytes of overhead each and defeat vectorized numpy; the packed form is what
nibabel's ``ArraySequence`` (``_data``, ``_offsets``, ``_lengths``) already holds, so a
loaded .trk/.tck becomes a ``Tractogram`` without copying the points.

Why float32 points: the .trk/.tck files store float32, and 10^8 points in float64 would be
2.4 GB. Every geometric test (``touchframe.fibers.select``) converts only the candidate
segments it looks at to float64 and decides there, so precision is not lost where it
matters and memory is not doubled where it does not.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator, Sequence
from dataclasses import InitVar, dataclass, field
from typing import Any, Protocol

import numpy as np

FINITE_CHUNK = 1 << 20
"""Points per finiteness check: a (P, 3) bool temporary would be 300 MB at 10^8 points."""


def finite_rows(points: np.ndarray) -> np.ndarray:
    """(P,) bool: the rows of float ``points`` (P, 3) with no NaN or inf.

    ``x - x`` is 0 for a finite x and NaN otherwise, so one sum of three column differences
    answers for the row: 4x faster than ``np.isfinite(points).all(axis=1)`` (numpy's reduction
    along a short last axis is slow), and it cannot overflow."""
    with np.errstate(invalid="ignore"):  # inf - inf is the NaN we look for
        z = points[:, 0] - points[:, 0]
        z += points[:, 1] - points[:, 1]
        z += points[:, 2] - points[:, 2]
    return z == 0


def _finite_rows(points: np.ndarray) -> Iterator[tuple[int, np.ndarray]]:
    for start in range(0, len(points), FINITE_CHUNK):
        yield start, finite_rows(points[start: start + FINITE_CHUNK])


def first_not_finite(points: np.ndarray) -> int | None:
    """The first row of ``points`` (P, 3) with a NaN or inf, or None; in bounded scratch."""
    if not np.issubdtype(points.dtype, np.floating):
        return None
    for start, ok in _finite_rows(points):
        if not ok.all():
            return start + int(np.flatnonzero(~ok)[0])
    return None


def count_not_finite(points: np.ndarray, progress: Callable[[float], None] | None = None) -> int:
    """Rows of ``points`` (P, 3) with a NaN or inf, in bounded scratch; ``progress`` is told the
    done fraction after each chunk (scanning a memory-mapped file is what pages it in)."""
    bad = 0
    for start, ok in _finite_rows(points):
        bad += len(ok) - int(np.count_nonzero(ok))
        if progress is not None:
            progress((start + len(ok)) / len(points))
    return bad


class Sidecar(Protocol):
    """What a stored tractogram keeps beside its points (``touchframe.data.tractogram_cache``):
    answers that would otherwise be computed from every point on every open."""

    bounds: tuple[tuple[float, float], ...] | None

    def display(self) -> tuple[np.ndarray, np.ndarray] | None:
        """(display order, its running segment counts), or None: compute them."""

    def load_grid(self) -> Any:
        """The saved selection grid (``touchframe.fibers.grid.SegmentGrid``), or None."""

    def save_grid(self, grid: Any) -> bool:
        """Keep a freshly built grid for the next open."""

    def build_grid(self, tractogram: Any, progress: Any = None) -> Any:
        """Build the grid of ``tractogram`` where it is kept (file-backed), saved for the next open."""


@dataclass(frozen=True, eq=False)
class Tractogram:
    """Streamlines in RAS+ millimetres.

    ``points`` (P, 3) float32; ``offsets`` (S + 1,) int64 with ``offsets[0] == 0`` and
    ``offsets[-1] == P``: streamline ``i`` is ``points[offsets[i]:offsets[i + 1]]``.
    An empty tractogram (S = 0) is allowed, so is a single-point streamline (a point inside a
    box counts as passing through it); an empty streamline is not (it cannot pass anywhere,
    and it is always a loading bug).
    """

    points: np.ndarray
    offsets: np.ndarray
    finite: InitVar[bool] = False
    """True: the caller has found every point finite already (the file readers check each chunk
    as they read it), so the points are not scanned a second time (0.42 s at 10^8 points, a
    sixth of a 10^6-streamline .tck read). Every other check still runs."""
    sidecar: Sidecar | None = field(default=None, repr=False)
    """The on-disk entry the points are mapped from, if any: bounds, display order and selection
    grid stored with them (a subset or a copy has none)."""

    def __post_init__(self, finite: bool) -> None:
        points = np.asarray(self.points)
        offsets = np.asarray(self.offsets)
        if points.ndim != 2 or points.shape[1] != 3:
            raise ValueError(f"tractogram points must have shape (P, 3), got {points.shape}")
        if not np.issubdtype(points.dtype, np.floating) and not np.issubdtype(points.dtype, np.integer):
            raise ValueError(f"tractogram points must be numbers, got dtype {points.dtype}")
        if offsets.ndim != 1 or offsets.size < 1:
            raise ValueError(f"tractogram offsets must have shape (S + 1,), got {offsets.shape}")
        if not np.issubdtype(offsets.dtype, np.integer):
            raise ValueError(f"tractogram offsets must be integers, got dtype {offsets.dtype}")
        points = np.ascontiguousarray(points, dtype=np.float32)
        offsets = np.ascontiguousarray(offsets, dtype=np.int64)
        if offsets[0] != 0:
            raise ValueError(f"tractogram offsets must start at 0, got {offsets[0]}")
        if offsets[-1] != len(points):
            raise ValueError(f"tractogram offsets must end at the number of points ({len(points)}), "
                             f"got {offsets[-1]}")
        lengths = np.diff(offsets)
        if lengths.size and lengths.min() < 1:
            bad = int(np.flatnonzero(lengths < 1)[0])
            raise ValueError(f"streamline {bad} has {lengths[bad]} points (offsets must increase; "
                             f"a streamline needs at least one point)")
        row = None if finite else first_not_finite(points)
        if row is not None:
            raise ValueError(f"tractogram point {row} is not finite: {points[row].tolist()}")
        object.__setattr__(self, "points", points)
        object.__setattr__(self, "offsets", offsets)

    # construction -------------------------------------------------------------------------

    @classmethod
    def from_arrays(cls, streamlines: Sequence[np.ndarray]) -> Tractogram:
        """From a list of (n_i, 3) arrays (what tests and small scripts have)."""
        arrays = []
        for i, s in enumerate(streamlines):
            a = np.asarray(s, dtype=np.float32)
            if a.ndim != 2 or a.shape[1] != 3:
                raise ValueError(f"streamline {i} must have shape (n, 3), got {a.shape}")
            arrays.append(a)
        lengths = np.fromiter((len(a) for a in arrays), dtype=np.int64, count=len(arrays))
        points = np.concatenate(arrays) if arrays else np.zeros((0, 3), np.float32)
        return cls(points, np.concatenate(([0], np.cumsum(lengths))))

    @classmethod
    def from_packed(cls, data: np.ndarray, offsets_or_lengths: np.ndarray | None = None,
                    lengths: np.ndarray | None = None, *, finite: bool = False) -> Tractogram:
        """From nibabel's packed form without copying float32 points.

        ``from_packed(seq._data, seq._offsets, seq._lengths)`` (an ``ArraySequence``: its
        offsets are the S starts, which need not be contiguous after slicing, so the lengths
        decide), ``from_packed(data, offsets)`` with S + 1 offsets (our own form), or
        ``from_packed(data, lengths=lengths)``. When starts and lengths are given and the
        streamlines are not stored back to back, the points are gathered into a new array.
        ``finite``: as for the constructor.
        """
        data = np.asarray(data)
        if data.ndim != 2 or data.shape[1:] != (3,):
            raise ValueError(f"tractogram points must have shape (P, 3), got {data.shape}")
        if lengths is None:
            if offsets_or_lengths is None:
                raise ValueError("from_packed needs offsets (S + 1) or lengths (S)")
            return cls(data, np.asarray(offsets_or_lengths, dtype=np.int64), finite)
        lengths = np.asarray(lengths, dtype=np.int64).reshape(-1)
        if offsets_or_lengths is None:
            starts = np.concatenate(([0], np.cumsum(lengths)[:-1])) if lengths.size else lengths
        else:
            starts = np.asarray(offsets_or_lengths, dtype=np.int64).reshape(-1)
        if starts.shape != lengths.shape:
            raise ValueError(f"{starts.size} streamline starts but {lengths.size} lengths")
        if lengths.size and (lengths.min() < 1 or starts.min() < 0
                             or (starts + lengths).max() > len(data)):
            raise ValueError("streamline starts/lengths point outside the data "
                             f"({len(data)} points) or a streamline is empty")
        ends = np.concatenate(([0], np.cumsum(lengths)))
        if np.array_equal(starts, ends[:-1]):
            return cls(data[: ends[-1]], ends, finite)
        index = np.repeat(starts - ends[:-1], lengths) + np.arange(ends[-1])
        return cls(data[index], ends, finite)

    # queries ------------------------------------------------------------------------------

    @property
    def n_streamlines(self) -> int:
        return len(self.offsets) - 1

    @property
    def n_points(self) -> int:
        return len(self.points)

    @property
    def lengths(self) -> np.ndarray:
        """Points per streamline (S,) int64."""
        return np.diff(self.offsets)

    @property
    def nbytes(self) -> int:
        """Bytes held by the points and offsets: the budget the index must stay under."""
        return int(self.points.nbytes + self.offsets.nbytes)

    @property
    def bounds(self) -> tuple[tuple[float, float], ...] | None:
        """((xmin, xmax), (ymin, ymax), (zmin, zmax)) in mm; None for an empty tractogram."""
        if not len(self.points):
            return None
        if self.sidecar is not None and self.sidecar.bounds is not None:
            return self.sidecar.bounds
        # a column at a time: numpy's reduction along axis 0 of a (P, 3) array is ~20x slower
        # (5 s at 10^8 points, against 0.3 s)
        columns = [self.points[:, k] for k in range(3)]
        return tuple((float(c.min()), float(c.max())) for c in columns)

    def streamline(self, i: int) -> np.ndarray:
        """The (n, 3) float32 points of streamline ``i`` (a view, not a copy)."""
        n = self.n_streamlines
        if not -n <= i < n:
            raise IndexError(f"streamline {i} out of range (tractogram has {n})")
        i %= n
        return self.points[self.offsets[i]: self.offsets[i + 1]]

    def subset(self, indices: np.ndarray) -> Tractogram:
        """The streamlines ``indices`` (in that order), as a new tractogram."""
        indices = np.asarray(indices, dtype=np.int64).reshape(-1)
        lengths = self.lengths[indices]
        ends = np.concatenate(([0], np.cumsum(lengths)))
        index = np.repeat(self.offsets[indices] - ends[:-1], lengths) + np.arange(ends[-1])
        return Tractogram(self.points[index], ends)

    def __len__(self) -> int:
        return self.n_streamlines

    def __repr__(self) -> str:
        return (f"Tractogram({self.n_streamlines} streamlines, {self.n_points} points, "
                f"{self.nbytes / 1e6:.1f} MB)")
