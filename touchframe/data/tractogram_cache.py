"""Packed tractograms on disk: converted once while the file is first read, mapped afterwards.

Why: a .tck or .trk is re-parsed on every open (seconds per 10^6 streamlines) and its points
land in private memory, as much as the file; a 10^7-streamline tractogram does not fit a
laptop. The cache holds what every open needs, in the form it is used: the points (float32,
RAS+ mm), the offsets, the bounds and the display order (``touchframe.fibers.display_subset``:
the end-point strata's order and its running segment counts), and beside it the selection
index (``touchframe.fibers.grid``). A second open maps them read-only: the pages are the page
cache's (file-backed, shared, dropped under pressure), the private memory is what the app
derives, and nothing is parsed.

Layout, in ``tractograms/`` under the cache root (``touchframe.cache_dir``):

- ``<name>.pack``: name = BLAKE2 of the resolved path (one entry per file); a 64 KiB header
  (``MAGIC``, the JSON length, the JSON: version, the source's identity, counts, bounds, the
  read's warnings, each array's offset/dtype/shape, a random ``uuid``, the total size), then
  the points at ``POINTS_AT``, then the offsets, the order and its segment counts, each
  4 KiB-aligned;
- ``<name>.grid``: the selection index of that pack (its ``uuid``), the same kind of header,
  then ``cell_start``, ``point``, ``count``, ``streamline``. Built straight into its temporary
  (``PackedEntry.build_grid``: the build's ~4 GB at 10^7 streamlines are that file's pages,
  not private memory), then synced and renamed on a background thread the process waits for
  at exit (``wait_commits``), so the first build does not wait for the disk.
- a stored .trx is not copied (its points are mapped where they lie), but what is derived from
  them is kept the same way (``mapped_in_place``): a ``.pack`` with no points, only the order,
  its counts and the bounds, keyed by the .trx's ``Identity`` and checked against its counts,
  and its ``.grid`` beside it.

The key (``Identity``): path, size, mtime_ns, inode, and a BLAKE2 of the file's first and
last ``BLOCK`` bytes. Limit: an edit in the middle of the file that keeps its size and mtime
(a tool that restores mtimes) is not seen; ``--verify`` (``TOUCHFRAME_CACHE_VERIFY=1``)
hashes every byte and converts again unless the entry was written from the same bytes. An
entry whose identity, sizes or header do not match is never served: it is a miss, and the
conversion replaces it.

Faults: an entry is written under a temporary name (``.<name>.*.tmp``, held with an exclusive
``flock`` while written) and renamed when complete, so a killed conversion leaves no entry; the
next use removes temporaries no live writer holds. The points' space is reserved up front
(``posix_fallocate``), so a full disk is an ``OSError`` before anything is read (not a SIGBUS
in a mapping): the partial is deleted, one warning is printed, and the file is read as without
a cache (``CacheFull``). Pruning (``prune``): least recently used first (an entry's mtime is
touched on every use) above the cap (``TOUCHFRAME_CACHE_MAX_MB``, default the larger of twice
the largest entry and ``FREE_SHARE`` of the free disk plus the cache); an entry mapped by a
process holds a shared ``flock`` and is never pruned.

Where the first open's time and private memory went (bench scale, 10^7 streamlines, a 12 GB
.tck: 100 s and 2156 MB before this layout of the work, 18.9 s and 1101 MB after, nibabel's
load 45-60 s): the .tck parse in numpy (now one compiled pass per chunk,
``tractogram_formats.tck_parse``), the display order's numpy temporaries (~1.5 GB private, now
``touchframe.fibers.display_build``: a few int64/float64 arrays of the streamline count), three
column passes for the bounds over a 12 GB map and two random touches per streamline for the
end points (now one compiled sequential pass for both, ``display_subset.bounds_and_ends``, its
bounds reused by the index build), and the disk: left to the kernel, the 12 GB of dirty points
are written when memory runs short (the source and the entry do not both fit the page cache),
which stalls the read, and whatever is left waits in the final sync. So ``PackWriter.hearing``
starts the write-back of each 64 MiB of points as soon as the read is past it, and lets go of
the source's pages already read: the disk writes while the CPU parses.

A power cut between the rename and the kernel's write-back could leave a renamed entry with
holes; the data is ``fdatasync``-ed before the rename, so it cannot. Starting the write-back
early changes when the bytes reach the disk, not that the sync waits for all of them before
the rename; an index saved on its background thread is renamed only after its own sync, and a
process killed before that leaves only a temporary (removed on the next use).

Windows has no ``flock`` (nor ``posix_fallocate``): there the cache is off (``available``), one
warning says so, and tractograms are read from their files as without a cache. (``msvcrt``
locks byte ranges, mandatorily, and cannot be shared with a pruner that must not block: not a
drop-in for the shared-lock-while-mapped rule.)
"""

from __future__ import annotations

import contextlib
import errno
import hashlib
import json
import mmap
import os
import shutil
import struct
import sys
import tempfile
import threading
import time
import uuid
import weakref
from collections.abc import Iterator
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np

try:
    import fcntl
except ImportError:  # Windows: no flock; the cache is off (``available``)
    fcntl = None  # type: ignore[assignment]

from touchframe.cache_dir import cache_dir, file_digest
from touchframe.data import scene_args
from touchframe.fibers.tractogram import Tractogram

MAGIC = b"TFPACK01"
GRID_MAGIC = b"TFGRID01"
VERSION = 1
"""Bumped when the layout or what the arrays mean changes: an older entry is a miss."""
POINTS_AT = 1 << 16
"""Header bytes (the JSON must fit); the points start here."""
ALIGN = 1 << 12
BLOCK = 1 << 20
"""Bytes hashed at each end of the source for its identity."""
MIN_FILE_BYTES = 1 << 20
"""Smaller files are read in milliseconds: not cached."""
FREE_SHARE = 0.25
"""Default cap: this share of the free disk plus the cache, or twice the largest entry."""
VERIFY_ENV = scene_args.VERIFY_ENV
CAP_ENV = "TOUCHFRAME_CACHE_MAX_MB"
STALE_S = 5.0
"""An empty temporary younger than this is left alone: its writer may not hold its lock yet
(it locks before it reserves any byte, so a temporary with bytes and no lock is stale)."""
_HEAD = struct.Struct("<8sQ")
WRITEBACK_BYTES = 1 << 26
"""While the points are written, every this many bytes of them are handed to the disk
(write-back started, not waited for) and the source's pages already read are let go."""
_datasync = getattr(os, "fdatasync", os.fsync)
_COMMITS: list[threading.Thread] = []
"""Index files being synced and renamed in the background (``PackedEntry.build_grid``)."""


def wait_commits() -> None:
    """Until every index this process built is saved (or given up); the interpreter waits for
    them at exit too (they are not daemon threads)."""
    while _COMMITS:
        _COMMITS.pop().join()
_said_off: list[bool] = []


def available() -> bool:
    """The cache can work here: it needs ``flock`` (an entry in use is never pruned, a live
    writer's temporary never removed) and ``posix_fallocate`` (a full disk is an error before
    the read, not a SIGBUS in a mapping). Windows has neither: tractograms are read from their
    files there, as without a cache (``say_off`` tells it once)."""
    return fcntl is not None and hasattr(os, "posix_fallocate")


def say_off() -> None:
    """One warning per process that the cache is off on this system."""
    if not _said_off:
        _said_off.append(True)
        warn("tractogram cache: off on this system (no flock/posix_fallocate); tractograms are "
             "read from their files every time")


def _lock(fd: int, exclusive: bool, wait: bool = True) -> bool:
    """flock ``fd``; False when ``wait`` is off and another process holds it (no fcntl: True)."""
    if fcntl is None:
        return True
    mode = (fcntl.LOCK_EX if exclusive else fcntl.LOCK_SH) | (0 if wait else fcntl.LOCK_NB)
    try:
        fcntl.flock(fd, mode)
    except BlockingIOError:
        return False
    return True


def _unlock(fd: int) -> None:
    if fcntl is not None:
        fcntl.flock(fd, fcntl.LOCK_UN)


MADV_POPULATE_WRITE = getattr(mmap, "MADV_POPULATE_WRITE", 23)
"""Linux >= 5.14 (Python's mmap names it from 3.12 only)."""


def _populate(mm: mmap.mmap, start: int, end: int) -> None:
    """Fault the pages of ``mm`` from ``start`` to ``end`` in writable, in one call. Why: a
    first write to each 4 KiB page of a shared file map is a fault of its own; measured here,
    2 GB written page by page took 6.4 s, 1.0 s populated first (0.18 s in private memory).
    Best effort: an older kernel refuses the advice, and the pages fault one by one."""
    start = start // mmap.PAGESIZE * mmap.PAGESIZE
    end = min(end, len(mm))
    if end > start:
        with contextlib.suppress(OSError, ValueError):
            mm.madvise(MADV_POPULATE_WRITE, start, end - start)


MAPS_SYNC_WITH_FILE = sys.platform.startswith("linux")
"""Whether ``fdatasync`` of a file also writes the pages written through its shared maps (Linux:
one page cache, ``msync`` is the same sync of the range), so the index's commit needs no
``mmap.flush``. Why avoided: CPython's ``mmap.flush`` calls ``msync(MS_SYNC)`` holding the GIL,
so the commit thread's flush froze every Python thread for the whole write of the index:
measured at 3*10^6 streamlines (1.2 GB of index), 0.75-0.86 s between the build's last walk and
its return (the caller's ``index_s``), against 0.01 s with the (GIL-free) ``fdatasync`` alone,
which then runs in the background (0.7-1.0 s)."""


def _start_writeback(fd: int, start: int, length: int) -> None:
    """Hand ``length`` bytes of ``fd`` from ``start`` to the disk now, without waiting
    (Linux: ``POSIX_FADV_DONTNEED`` starts write-back of the dirty range, then drops the clean
    pages no one maps); elsewhere nothing (the final sync does it all)."""
    if length > 0 and hasattr(os, "posix_fadvise"):
        with contextlib.suppress(OSError):
            os.posix_fadvise(fd, start, length, os.POSIX_FADV_DONTNEED)


class CacheFull(Exception):
    """The cache cannot take this entry (no space, or no way to reserve it); read without it.

    Not an ``OSError``: the format readers turn those into ``DataError`` lines about the file."""


def folder() -> Path:
    return cache_dir("tractograms")


def verify_requested() -> bool:
    return os.environ.get(VERIFY_ENV, "") not in ("", "0")


def entry_name(path: str | os.PathLike[str]) -> str:
    return hashlib.blake2b(str(Path(path).resolve()).encode(), digest_size=16).hexdigest()


def _align(n: int) -> int:
    return -(-n // ALIGN) * ALIGN


@dataclass(frozen=True)
class Identity:
    """What tells a source file's version apart, without reading all of it."""

    path: str
    size: int
    mtime_ns: int
    inode: int
    ends: str
    """BLAKE2 of the first and last ``BLOCK`` bytes (the header, where counts live, and the tail)."""

    @classmethod
    def of(cls, path: str | os.PathLike[str]) -> Identity:
        path = Path(path).resolve()
        st = path.stat()
        h = hashlib.blake2b(digest_size=16)
        with open(path, "rb") as f:
            h.update(f.read(BLOCK))
            if st.st_size > BLOCK:
                f.seek(max(BLOCK, st.st_size - BLOCK))
                h.update(f.read(BLOCK))
        return cls(str(path), st.st_size, st.st_mtime_ns, st.st_ino, h.hexdigest())


def full_hash(path: str | os.PathLike[str]) -> str:
    """BLAKE2 of every byte (``--verify``): ``file_digest`` in hex."""
    return file_digest(path).hex()


def warn(message: str) -> None:
    """One line on stderr (the cache's faults are warnings, never errors)."""
    sys.stderr.write(f"touchframe: warning: {message}\n")
    sys.stderr.flush()


# -- reading --------------------------------------------------------------------------------


def _read_header(f: Any, magic: bytes) -> dict[str, Any] | None:
    head = f.read(POINTS_AT)
    if len(head) < _HEAD.size:
        return None
    found, length = _HEAD.unpack_from(head)
    if found != magic or length > POINTS_AT - _HEAD.size:
        return None
    try:
        header = json.loads(head[_HEAD.size: _HEAD.size + length])
    except (ValueError, UnicodeDecodeError):
        return None
    return header if isinstance(header, dict) and header.get("version") == VERSION else None


def _arrays(mm: mmap.mmap, header: dict[str, Any]) -> dict[str, np.ndarray] | None:
    """The header's arrays over the map; None when one does not fit the file."""
    out = {}
    for key, (offset, dtype, shape) in header["arrays"].items():
        dtype = np.dtype(dtype)
        count = int(np.prod(shape))
        if offset < POINTS_AT or offset + count * dtype.itemsize > len(mm):
            return None
        out[key] = np.frombuffer(mm, dtype, count, offset).reshape(shape)
    return out


class PackedEntry:
    """One mapped entry: the tractogram over it, and what the app asks of it (the sidecar of
    ``Tractogram``: bounds, display order, the saved index). Holds a shared lock while alive."""

    def __init__(self, path: Path, handle: Any, mm: mmap.mmap, header: dict[str, Any],
                 arrays: dict[str, np.ndarray]) -> None:
        self.path = path
        self._handle = handle  # the shared flock lives as long as this
        self._mm = mm
        self.header = header
        self.arrays = arrays
        self.warnings: list[str] = list(header.get("warnings", []))
        bounds = header.get("bounds")
        self.bounds = None if bounds is None else tuple((float(a), float(b)) for a, b in bounds)
        self._tractogram: weakref.ref[Tractogram] | None = None

    def attach(self, tractogram: Tractogram) -> Tractogram:
        """``tractogram`` (the points this entry was derived from) with this entry as its sidecar."""
        attached = Tractogram(tractogram.points, tractogram.offsets, True, sidecar=self)
        self._tractogram = weakref.ref(attached)
        return attached

    @property
    def tractogram(self) -> Tractogram:
        """The tractogram over the map. It holds the entry (and so the map and the lock); the
        entry holds it weakly, so the lock goes as soon as the last user lets go (no cycle
        waiting for the garbage collector)."""
        tractogram = self._tractogram() if self._tractogram is not None else None
        if tractogram is None:
            tractogram = Tractogram(self.arrays["points"], self.arrays["offsets"], True, sidecar=self)
            self._tractogram = weakref.ref(tractogram)
        return tractogram

    def display(self) -> tuple[np.ndarray, np.ndarray] | None:
        """(order, running segment counts) of the display order, None when not stored."""
        order, cumsum = self.arrays["order"], self.arrays["cumsum"]
        return (order, cumsum) if len(order) == int(self.header["n_streamlines"]) and len(order) else None

    @property
    def grid_path(self) -> Path:
        return self.path.with_suffix(".grid")

    def load_grid(self) -> Any:
        """The saved ``SegmentGrid`` of this entry, mapped; None when absent or not this pack's."""
        from touchframe.fibers.grid import SegmentGrid

        wait_commits()
        try:
            with open(self.grid_path, "rb") as f:
                header = _read_header(f, GRID_MAGIC)
                if header is None or header.get("pack") != self.header["uuid"]:
                    return None
                if os.fstat(f.fileno()).st_size != header.get("total_bytes"):
                    return None
                mm = mmap.mmap(f.fileno(), 0, access=mmap.ACCESS_READ)
        except OSError:
            return None
        a = _arrays(mm, header)
        if a is None or len(a["cell_start"]) != int(np.prod(header["dims"])) + 1:
            return None
        with contextlib.suppress(OSError):
            os.utime(self.grid_path)
        return SegmentGrid(np.array(header["origin"], np.float64), float(header["cell_mm"]),
                           tuple(header["dims"]), a["cell_start"], a["point"], a["count"], a["streamline"])

    def build_grid(self, tractogram: Tractogram, progress: Any = None) -> Any:
        """Build the selection grid of ``tractogram`` (this entry's) straight into its index
        file, and save it there: the build's arrays (~4 GB at 10^7 streamlines) are pages of
        that file (file-backed, written back and dropped under pressure), not private memory.

        Saved like every entry (write, sync, rename), the sync and the rename on a background
        thread: the grid is used at once, the process waits for the thread at exit
        (``wait_commits``; a kill before the rename leaves no index, only a stale temporary).
        Where the file cannot be made (full disk), the grid is built in memory (one warning)."""
        from touchframe.fibers.grid import SegmentGrid

        stack = contextlib.ExitStack()
        meta: dict[str, Any] = {"version": VERSION, "pack": self.header["uuid"]}
        maps: list[mmap.mmap] = []
        temporary: list[tuple[int, Path]] = []

        def allocate(cell_start: np.ndarray, n: int) -> tuple[np.ndarray, ...]:
            spec = {"cell_start": (np.int64, cell_start.shape), "point": (np.int32, (n,)),
                    "count": (np.uint8, (n,)), "streamline": (np.int32, (n,))}
            fd, tmp = stack.enter_context(_temporary(self.grid_path))
            temporary.append((fd, tmp))
            total = _layout(meta, spec, POINTS_AT)
            _reserve(fd, total)
            maps.append(mmap.mmap(fd, total, access=mmap.ACCESS_WRITE))
            views = {key: np.frombuffer(maps[0], dtype, int(np.prod(shape)), meta["arrays"][key][0])
                     for key, (dtype, shape) in spec.items()}
            views["cell_start"][:] = cell_start
            scratch = stack.enter_context(tempfile.TemporaryFile(dir=self.path.parent))  # noqa: SIM115
            _reserve(scratch.fileno(), max(n, 1))  # the cell bytes: file-backed too, then gone
            low = np.frombuffer(mmap.mmap(scratch.fileno(), max(n, 1), access=mmap.ACCESS_WRITE),
                                np.uint8, n)
            return views["cell_start"], views["point"], views["count"], views["streamline"], low

        try:
            grid = SegmentGrid.build(tractogram, progress=progress, allocate=allocate)
        except OSError as exc:
            stack.close()
            self._not_saved(exc)
            return SegmentGrid.build(tractogram, progress=progress)
        if not maps:  # no points: nothing was allocated
            stack.close()
            self.save_grid(grid)
            return grid
        meta.update(origin=[float(v) for v in grid.origin], cell_mm=float(grid.cell_mm),
                    dims=[int(d) for d in grid.dims])
        fd, tmp = temporary[0]

        def commit() -> None:
            try:
                if not MAPS_SYNC_WITH_FILE:
                    maps[0].flush()
                _commit(fd, tmp, self.grid_path, GRID_MAGIC, meta)
                _unlock(fd)
            except OSError as exc:
                self._not_saved(exc)
            finally:
                stack.close()

        thread = threading.Thread(target=commit, name="grid-commit")  # not a daemon: waited at exit
        _COMMITS.append(thread)
        thread.start()
        return grid

    def _not_saved(self, exc: OSError) -> None:
        warn(f"tractogram cache: the selection index of {self.header['identity']['path']} "
             f"was not saved ({exc.strerror or exc}); it is built again next time")

    def save_grid(self, grid: Any) -> bool:
        """Write ``grid`` beside the pack (atomically); False (and one warning) when it cannot."""
        arrays = {"cell_start": grid.cell_start, "point": grid.point, "count": grid.count,
                  "streamline": grid.streamline}
        meta = {"version": VERSION, "pack": self.header["uuid"], "origin": [float(v) for v in grid.origin],
                "cell_mm": float(grid.cell_mm), "dims": [int(d) for d in grid.dims]}
        try:
            _write_arrays(self.grid_path, GRID_MAGIC, meta, arrays)
        except OSError as exc:
            self._not_saved(exc)
            return False
        return True


def _layout(meta: dict[str, Any], arrays: dict[str, Any], at: int) -> int:
    """Fill ``meta['arrays']`` for ``arrays`` (arrays, or (dtype, shape) pairs) placed from byte
    ``at``; return the total size."""
    meta["arrays"] = {}
    for key, a in arrays.items():
        dtype, shape = (a.dtype, a.shape) if isinstance(a, np.ndarray) else (np.dtype(a[0]), a[1])
        at = _align(at)
        meta["arrays"][key] = [at, dtype.str, [int(n) for n in shape]]
        at += dtype.itemsize * int(np.prod(shape))
    meta["total_bytes"] = at
    return at


def _write_header(fd: int, magic: bytes, meta: dict[str, Any]) -> None:
    blob = json.dumps(meta).encode()
    if len(blob) > POINTS_AT - _HEAD.size:
        raise OSError(errno.EOVERFLOW, "cache header too long")
    os.pwrite(fd, _HEAD.pack(magic, len(blob)) + blob, 0)


def _pwrite_array(fd: int, a: np.ndarray, at: int) -> None:
    view = memoryview(np.ascontiguousarray(a)).cast("B")
    step = 1 << 26
    for start in range(0, len(view), step):
        part = view[start: start + step]
        while part:
            n = os.pwrite(fd, part, at + start + (len(view[start: start + step]) - len(part)))
            part = part[n:]


@contextlib.contextmanager
def _temporary(final: Path) -> Iterator[tuple[int, Path]]:
    """An exclusively locked temporary beside ``final``; renamed there by the caller, else removed."""
    final.parent.mkdir(parents=True, exist_ok=True)
    fd, name = tempfile.mkstemp(prefix=f".{final.name}.", suffix=".tmp", dir=final.parent)
    tmp = Path(name)
    try:
        _lock(fd, exclusive=True)
        yield fd, tmp
    finally:
        tmp.unlink(missing_ok=True)
        os.close(fd)


def _write_arrays(final: Path, magic: bytes, meta: dict[str, Any], arrays: dict[str, np.ndarray]) -> None:
    with _temporary(final) as (fd, tmp):
        total = _layout(meta, arrays, POINTS_AT)
        _reserve(fd, total)
        for key, a in arrays.items():
            _pwrite_array(fd, a, meta["arrays"][key][0])
        _commit(fd, tmp, final, magic, meta)


def _commit(fd: int, tmp: Path, final: Path, magic: bytes, meta: dict[str, Any]) -> None:
    """Write the header, sync the data and rename ``tmp`` to ``final``: the entry appears complete."""
    _write_header(fd, magic, meta)
    _datasync(fd)
    os.chmod(tmp, 0o644)
    os.replace(tmp, final)


def _reserve(fd: int, size: int) -> None:
    """Allocate the file's blocks now: a full disk is ENOSPC here, not a SIGBUS in a mapping."""
    os.ftruncate(fd, size)
    if size and hasattr(os, "posix_fallocate"):
        os.posix_fallocate(fd, 0, size)


def open_entry(source: str | os.PathLike[str], verify: bool = False,
               identity: Identity | None = None, over: Tractogram | None = None) -> PackedEntry | None:
    """The mapped entry of ``source`` when it is there and is this file's, else None.
    ``identity``: ``Identity.of(source)`` when the caller has just taken it (else taken here).
    ``over``: the entry holds no points, only what is derived from these (``mapped_in_place``);
    without it, an entry without points is a miss, and the other way round."""
    if not available():
        return None
    clean_stale()
    path = folder() / f"{entry_name(source)}.pack"
    try:
        if identity is None:
            identity = Identity.of(source)
        f = open(path, "rb")  # noqa: SIM115 - kept open by the entry: it holds the shared lock
    except OSError:
        return None
    try:
        _lock(f.fileno(), exclusive=False)
        header = _read_header(f, MAGIC)
        if header is None or header.get("identity") != asdict(identity):
            return _close(f)
        if verify and header.get("full_hash") != full_hash(source):
            return _close(f)
        if os.fstat(f.fileno()).st_size != header.get("total_bytes"):
            return _close(f)
        mm = mmap.mmap(f.fileno(), 0, access=mmap.ACCESS_READ)
        arrays = _arrays(mm, header)
        n, p = int(header["n_streamlines"]), int(header["n_points"])
        if (arrays is None or ("points" in arrays) != (over is None)
                or arrays["order"].shape not in ((0,), (n,))):
            return _close(f)
        if over is not None and (over.n_streamlines, over.n_points) != (n, p):
            return _close(f)
        if over is None and (arrays["points"].shape != (p, 3) or arrays["offsets"].shape != (n + 1,)
                             or arrays["offsets"][0] != 0 or arrays["offsets"][-1] != p):
            return _close(f)
        entry = PackedEntry(path, f, mm, header, arrays)
    except (OSError, ValueError, KeyError, TypeError):
        return _close(f)
    with contextlib.suppress(OSError):
        os.utime(path)  # last use, for pruning
    return entry


def _close(f: Any) -> None:
    f.close()
    return None


# -- writing --------------------------------------------------------------------------------


def _derived(tractogram: Tractogram, identity: Identity, full: str | None,
             warnings: list[str]) -> tuple[dict[str, Any], dict[str, np.ndarray]]:
    """An entry's header (without the layout) and what is derived from the points: the bounds
    and the display order with its running segment counts. One compiled pass over the points
    gives the bounds and the end points the order needs (``display_subset.bounds_and_ends``)."""
    from touchframe.fibers.display_subset import (
        bounds_and_ends,
        display_cumsum,
        drawn_whole,
        order_of_strata,
        strata,
    )

    bounds, ends = bounds_and_ends(tractogram)
    stratum = None if drawn_whole(tractogram) else strata(tractogram, ends=ends)
    del ends  # before the sort's arrays
    order = np.zeros(0, np.int64) if stratum is None else order_of_strata(stratum)
    del stratum
    cumsum = display_cumsum(tractogram, order)
    meta: dict[str, Any] = {
        "version": VERSION, "identity": asdict(identity), "full_hash": full,
        "uuid": uuid.uuid4().hex, "n_streamlines": tractogram.n_streamlines,
        "n_points": tractogram.n_points, "bounds": None if bounds is None else [list(b) for b in bounds],
        "warnings": warnings[:50], "written": time.time()}
    return meta, {"order": order, "cumsum": cumsum}


def mapped_in_place(source: str | os.PathLike[str], tractogram: Tractogram, verify: bool = False,
                    identity: Identity | None = None) -> Tractogram:
    """``tractogram`` (points mapped from ``source`` as it is: a stored .trx) with an entry of
    what is derived from it (display order, bounds, and later the index), opened or written
    now; the tractogram unchanged (one warning) where the cache cannot take it.

    Why an entry without the points: a stored .trx needs no conversion, but its display order
    (seconds at 10^7) and its index (tens of seconds) would be computed on every open. The
    entry is keyed and checked like a pack (the source's ``Identity``; its counts must be the
    tractogram's), so a changed .trx is a miss and is indexed again."""
    try:
        identity = Identity.of(source) if identity is None else identity
    except OSError:
        return tractogram
    entry = open_entry(source, verify, identity, over=tractogram)
    if entry is None:
        full = full_hash(source) if verify else None
        meta, arrays = _derived(tractogram, identity, full, [])
        final = folder() / f"{entry_name(source)}.pack"
        try:
            _write_arrays(final, MAGIC, meta, arrays)
        except OSError as exc:
            warn(f"tractogram cache: the display order of {source} was not saved "
                 f"({exc.strerror or exc}); it is computed again next time")
            return tractogram
        prune(keep={final.stem})
        entry = open_entry(source, verify, identity, over=tractogram)
    return tractogram if entry is None else entry.attach(tractogram)


class PackWriter:
    """One conversion: ``allocate`` gives the reader its output array (over the temporary
    file), ``finish`` writes the rest and renames; any failure leaves no entry."""

    def __init__(self, source: str | os.PathLike[str], verify: bool = False,
                 identity: Identity | None = None) -> None:
        """``identity``: ``Identity.of(source)`` taken before the read starts (else taken here);
        ``finish`` maps the entry only where it is still the file's."""
        self.source = Path(source)
        self.identity = Identity.of(source) if identity is None else identity
        self.full_hash = full_hash(source) if verify else None
        self.final = folder() / f"{entry_name(source)}.pack"
        self._stack = contextlib.ExitStack()
        try:
            self.fd, self.tmp = self._stack.enter_context(_temporary(self.final))
        except OSError as exc:
            raise self._full(exc) from None
        self._mm: mmap.mmap | None = None
        self._points: np.ndarray | None = None
        self._rows = 0
        self._handed = POINTS_AT
        self._populated = 0
        """Bytes of the map faulted in ahead of the read (``_populate``)."""
        """Bytes of the temporary whose write-back is started (``hearing``)."""
        self._source_fd = -1
        with contextlib.suppress(OSError):
            self._source_fd = os.open(self.source, os.O_RDONLY)
            self._stack.callback(os.close, self._source_fd)

    def hearing(self, progress: Any) -> Any:
        """The read's progress callback (``progress`` too, when given), which also starts the
        write-back of the points written so far every ``WRITEBACK_BYTES`` and lets go of the
        source's pages read so far. Why: left to the kernel, 12 GB of dirty pages (10^7
        streamlines) are written when memory runs short, which throttles the read, and then
        all that is left in ``finish``'s sync (the page cache holding the source and the
        entry, 24 GB on a 23 GB machine); started as the read goes, the disk writes while the
        CPU parses, and the final sync waits for the last chunk only."""
        def hear(fraction: float) -> None:
            upto = POINTS_AT + int(fraction * self._rows) * 12  # points written <= rows read
            if self._mm is not None and self._populated < upto + WRITEBACK_BYTES:
                # two windows ahead of the read, not all at once: populated pages are dirty
                _populate(self._mm, self._populated, upto + 2 * WRITEBACK_BYTES)
                self._populated = upto + 2 * WRITEBACK_BYTES
            if self._mm is not None and (upto - self._handed >= WRITEBACK_BYTES
                                         or (fraction >= 1.0 and upto > self._handed)):
                _start_writeback(self.fd, self._handed, upto - self._handed)
                if self._source_fd >= 0:
                    _start_writeback(self._source_fd, 0, int(fraction * self.identity.size))
                self._handed = upto
            if progress is not None:
                progress(fraction)
        return hear

    def _full(self, exc: BaseException) -> CacheFull:
        self.abandon()
        detail = exc.strerror if isinstance(exc, OSError) and exc.strerror else str(exc)
        warn(f"tractogram cache: {self.source} is not cached ({detail} in {folder()}); "
                  "read from the file")
        return CacheFull(detail)

    def allocate(self, rows: int) -> np.ndarray:
        """(rows, 3) float32 over the temporary file, its blocks reserved (``CacheFull`` if not)."""
        try:
            if not hasattr(os, "posix_fallocate"):
                raise OSError(errno.EOPNOTSUPP, "no posix_fallocate on this system")
            _reserve(self.fd, POINTS_AT + rows * 12)
            self._rows = rows
            if not rows:
                return np.zeros((0, 3), np.float32)
            self._mm = mmap.mmap(self.fd, POINTS_AT + rows * 12, access=mmap.ACCESS_WRITE)
        except OSError as exc:
            raise self._full(exc) from None
        self._points = np.frombuffer(self._mm, np.float32, rows * 3, POINTS_AT).reshape(rows, 3)
        return self._points

    def finish(self, tractogram: Tractogram, warnings: list[str]) -> PackedEntry | None:
        """Write the offsets, order and header, rename, and map the entry read-only; None (one
        warning, nothing left) when that fails."""
        try:
            # the points are where the reader wrote them, unless the tractogram had to gather
            # them (empty streamlines dropped): then they are written over that
            in_place = self._points is not None and (not tractogram.n_points or (
                tractogram.points.__array_interface__["data"][0]
                == self._points.__array_interface__["data"][0]))
            meta, derived = _derived(tractogram, self.identity, self.full_hash, warnings)
            arrays = {"points": tractogram.points, "offsets": tractogram.offsets, **derived}
            total = _layout(meta, arrays, POINTS_AT)
            if meta["arrays"]["points"][0] != POINTS_AT:
                raise OSError(errno.EINVAL, "points misplaced")
            if self._mm is not None and not MAPS_SYNC_WITH_FILE:  # else the commit's sync
                self._mm.flush()
            _reserve(self.fd, total)
            for key in ("offsets", "order", "cumsum") if in_place else arrays:
                _pwrite_array(self.fd, arrays[key], meta["arrays"][key][0])
            _commit(self.fd, self.tmp, self.final, MAGIC, meta)
            # the writable map holds a dup of the fd, and with it the lock: let readers in
            _unlock(self.fd)
        except OSError as exc:
            self._full(exc)
            return None
        self.abandon()
        prune(keep={self.final.stem})
        return open_entry(self.source)

    def abandon(self) -> None:
        """Remove the temporary (a renamed entry stays); the writable map goes with its arrays."""
        self._mm = None
        self._stack.close()


# -- listing, pruning, clearing -------------------------------------------------------------


@dataclass(frozen=True)
class EntryInfo:
    name: str
    files: tuple[Path, ...]
    bytes: int
    last_used: float
    source: str | None
    streamlines: int | None
    indexed: bool

    @property
    def in_use(self) -> bool:
        """A process maps the pack (holds its shared lock)."""
        return _locked(self.files[0]) if self.files[0].suffix == ".pack" else False


def _locked(path: Path) -> bool:
    try:
        with open(path, "rb") as f:
            if not _lock(f.fileno(), exclusive=True, wait=False):
                return True
            _unlock(f.fileno())
    except OSError:
        return False
    return False


def entries() -> list[EntryInfo]:
    """Every entry of the tractogram cache (a pack and its index count as one), oldest use first."""
    base = folder()
    if not base.is_dir():
        return []
    groups: dict[str, list[Path]] = {}
    for path in base.iterdir():
        if path.suffix in (".pack", ".grid") and not path.name.startswith("."):
            groups.setdefault(path.stem, []).append(path)
    out = []
    for name, files in groups.items():
        files.sort(key=lambda p: p.suffix != ".pack")
        source = streamlines = None
        if files[0].suffix == ".pack":
            with contextlib.suppress(OSError), open(files[0], "rb") as f:
                header = _read_header(f, MAGIC) or {}
                source = header.get("identity", {}).get("path")
                streamlines = header.get("n_streamlines")
        with contextlib.suppress(OSError):
            sizes = [p.stat() for p in files]
            out.append(EntryInfo(name, tuple(files), sum(s.st_size for s in sizes),
                                 max(s.st_mtime for s in sizes), source, streamlines,
                                 any(p.suffix == ".grid" for p in files)))
    return sorted(out, key=lambda e: e.last_used)


def default_cap(found: list[EntryInfo]) -> int:
    """Bytes the cache may hold (see the module)."""
    if os.environ.get(CAP_ENV):
        return int(float(os.environ[CAP_ENV]) * 1e6)
    total = sum(e.bytes for e in found)
    largest = max((e.bytes for e in found), default=0)
    existing = next((p for p in (folder(), *folder().parents) if p.exists()), Path("."))
    try:
        free = shutil.disk_usage(existing).free
    except OSError:
        free = 0
    return int(max(2 * largest, FREE_SHARE * (free + total)))


def _remove(entry: EntryInfo) -> bool:
    """Delete an entry unless a process maps it (its shared lock held)."""
    pack = entry.files[0]
    try:
        f = open(pack, "rb")  # noqa: SIM115 - closed below, after the files go (the lock with it)
    except OSError:
        f = None
    try:
        if f is not None and not _lock(f.fileno(), exclusive=True, wait=False):
            return False
        for path in entry.files:
            path.unlink(missing_ok=True)
        return True
    finally:
        if f is not None:
            f.close()


def prune(cap: int | None = None, keep: set[str] | frozenset[str] = frozenset()) -> list[EntryInfo]:
    """Remove least recently used entries until the cache is under ``cap``; returns them."""
    found = entries()
    limit = default_cap(found) if cap is None else cap
    total = sum(e.bytes for e in found)
    removed = []
    for entry in found:
        if total <= limit:
            break
        if entry.name in keep or not _remove(entry):
            continue
        total -= entry.bytes
        removed.append(entry)
    return removed


def clear() -> tuple[int, int]:
    """Remove every entry not in use: (entries removed, bytes freed)."""
    clean_stale()
    n = freed = 0
    for entry in entries():
        if _remove(entry):
            n += 1
            freed += entry.bytes
    return n, freed


def clean_stale() -> int:
    """Remove temporaries whose writer is gone (no one holds their lock); how many."""
    base = folder()
    if not base.is_dir():
        return 0
    removed = 0
    now = time.time()
    for path in base.glob(".*.tmp"):
        try:
            st = path.stat()
            if (st.st_size == 0 and now - st.st_mtime < STALE_S) or _locked(path):
                continue
            path.unlink()
            removed += 1
        except OSError:
            continue
    return removed
