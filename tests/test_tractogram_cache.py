"""The packed tractogram cache (touchframe.data.tractogram_cache) on real files and processes:
the one cache-folder rule, a second open mapped from the entry with nibabel's points, a changed
file, a killed conversion, a full disk (a real 1 MB tmpfs), pruning, the mapped index, and
``touchframe cache list|clear``."""

from __future__ import annotations

import gc
import itertools
import mmap
import os
import subprocess
import sys
import zipfile
from pathlib import Path

import nibabel as nib
import numpy as np
import pytest
from conftest import ROOT, run_cli
from nibabel.streamlines import Tractogram as NibTractogram
from nibabel.streamlines.tck import TckFile
from nibabel.streamlines.trk import TrkFile
from test_data_trk_trx_scale import write_trx

from touchframe import cache_dir
from touchframe.data import tractogram_cache
from touchframe.data.tractogram_files import TractogramFile
from touchframe.data.tractogram_formats import tck as tck_format
from touchframe.fibers.boxes import Box
from touchframe.fibers.grid import SegmentGrid
from touchframe.fibers.index import FiberIndex
from touchframe.fibers.select import select_bruteforce


def lines(n: int = 4000, points: int = 30, seed: int = 0) -> list[np.ndarray]:
    """Random walks at 1 mm in a brain-sized box: ~1.4 MB as a .tck (above MIN_FILE_BYTES)."""
    rng = np.random.default_rng(seed)
    starts = rng.uniform(-60, 60, (n, 1, 3))
    steps = rng.normal(0, 0.6, (n, points, 3))
    return list((starts + np.cumsum(steps, axis=1)).astype(np.float32))


def write(path: Path, streamlines: list[np.ndarray]) -> Path:
    tractogram = NibTractogram(streamlines, affine_to_rasmm=np.eye(4))
    (TrkFile if path.suffix == ".trk" else TckFile)(tractogram).save(path)
    return path


def nibabel_points(path: Path) -> tuple[np.ndarray, np.ndarray]:
    seq = nib.streamlines.load(path).streamlines
    return np.asarray(seq._data, np.float32), np.asarray(seq._lengths, np.int64)


def assert_nibabel(tractogram, path: Path) -> None:
    points, lengths = nibabel_points(path)
    assert np.array_equal(tractogram.points, points)
    assert np.array_equal(np.diff(tractogram.offsets), lengths)


@pytest.fixture
def cache(tmp_path, monkeypatch) -> Path:
    monkeypatch.setenv(cache_dir.ENV, str(tmp_path / "cache"))
    monkeypatch.delenv(tractogram_cache.CAP_ENV, raising=False)
    monkeypatch.delenv(tractogram_cache.VERIFY_ENV, raising=False)
    return tractogram_cache.folder()


def packs(folder: Path) -> list[Path]:
    return sorted(folder.glob("*.pack")) if folder.is_dir() else []


def test_one_folder_rule_for_every_cache(monkeypatch, tmp_path):
    from renderers.isosurface import mesh_cache

    monkeypatch.delenv(cache_dir.ENV, raising=False)
    monkeypatch.delenv("XDG_CACHE_HOME", raising=False)
    assert cache_dir.cache_root() == cache_dir.platform_default()
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    assert cache_dir.cache_dir("tractograms") == tmp_path / "xdg" / "touchframe" / "tractograms"
    monkeypatch.setenv(cache_dir.ENV, str(tmp_path / "mine"))
    assert mesh_cache.cache_dir() == tmp_path / "mine" / "meshes"
    assert tractogram_cache.folder() == tmp_path / "mine" / "tractograms"
    with pytest.raises(ValueError):
        cache_dir.cache_dir("other")


@pytest.mark.parametrize("suffix", [".tck", ".trk"])
def test_second_open_maps_the_entry_with_nibabels_points(cache, tmp_path, suffix):
    path = write(tmp_path / f"a{suffix}", lines())
    first = TractogramFile(path)
    converted = first.tractogram
    assert first.cache_entry is not None and len(packs(cache)) == 1
    assert_nibabel(converted, path)
    again = TractogramFile(path)
    mapped = again.tractogram
    assert again.cache_entry is not None and mapped.sidecar is again.cache_entry
    assert not mapped.points.flags.writeable  # the read-only map, not a copy
    assert_nibabel(mapped, path)
    assert mapped.bounds == converted.bounds
    from touchframe.fibers.display_subset import DisplaySubset, display_order

    assert np.array_equal(DisplaySubset(mapped).order, display_order(mapped))


def test_warnings_of_the_read_come_back_with_the_entry(cache, tmp_path):
    path = write(tmp_path / "single.tck", [*lines(3000), np.zeros((1, 3), np.float32)])
    first = TractogramFile(path)
    _ = first.tractogram
    again = TractogramFile(path)
    _ = again.tractogram
    assert again.cache_entry is not None
    single = [w for w in first.warnings if "single point" in w]
    assert single and [w for w in again.warnings if "single point" in w] == single


def test_small_files_and_stored_trx_are_not_cached_a_deflated_trx_is(cache, tmp_path):
    small = write(tmp_path / "small.tck", lines(20))
    assert TractogramFile(small).tractogram.sidecar is None and not packs(cache)
    stored = write_trx(tmp_path, "stored.trx", lines())
    mapped = TractogramFile(stored)
    assert mapped.cache_entry is None and mapped.tractogram.sidecar is not None  # derived only
    (pack,) = packs(cache)
    assert pack.stat().st_size < mapped.tractogram.points.nbytes  # no copy of the points
    pack.unlink()
    deflated = write_trx(tmp_path, "deflated.trx", lines(6000), compression=zipfile.ZIP_DEFLATED)
    assert deflated.stat().st_size >= tractogram_cache.MIN_FILE_BYTES
    first = TractogramFile(deflated).tractogram
    again = TractogramFile(deflated)
    assert again.tractogram.sidecar is again.cache_entry is not None
    assert np.array_equal(again.tractogram.points, first.points)
    assert np.array_equal(again.tractogram.points, np.concatenate(lines(6000)))


def test_a_changed_file_is_never_served_from_the_old_entry(cache, tmp_path):
    path = write(tmp_path / "a.tck", lines(seed=0))
    _ = TractogramFile(path).tractogram
    write(tmp_path / "b.tck", lines(seed=1)).replace(path)  # other points, same size, new inode
    assert_nibabel(TractogramFile(path).tractogram, path)
    assert len(packs(cache)) == 1  # one entry per path: replaced, not added


def test_an_edit_keeping_size_and_mtime_needs_verify(cache, tmp_path):
    path = write(tmp_path / "a.tck", lines(9000))
    assert path.stat().st_size > 3 * tractogram_cache.BLOCK  # a middle that is not hashed
    _ = TractogramFile(path).tractogram
    st = path.stat()
    with open(path, "r+b") as f:  # one point in the middle, away from the hashed ends
        data = nib.streamlines.load(path).header["_offset_data"]
        f.seek(data + ((st.st_size - data) // 2) // 12 * 12)
        row = np.frombuffer(f.read(12), "<f4")
        assert np.isfinite(row).all()
        f.seek(-12, os.SEEK_CUR)
        f.write((row + 1).astype("<f4").tobytes())
    os.utime(path, ns=(st.st_atime_ns, st.st_mtime_ns))
    unseen = TractogramFile(path).tractogram  # the documented limit: same size, mtime, inode, ends
    points, _ = nibabel_points(path)
    assert not np.array_equal(unseen.points, points)
    verified = TractogramFile(path, verify=True)
    assert_nibabel(verified.tractogram, path)
    assert verified.cache_entry is not None and verified.cache_entry.header["full_hash"]
    assert TractogramFile(path, verify=True).tractogram.sidecar is not None  # now it matches


KILLER = """
import os, sys
from touchframe.data.tractogram_files import TractogramFile
f = TractogramFile(sys.argv[1])
at = float(sys.argv[2])
f.progress = lambda done: os.kill(os.getpid(), 9) if done >= at else None
f.tractogram
"""


@pytest.mark.parametrize("at", [0.4, 1.0])
def test_a_killed_conversion_leaves_no_entry_and_its_temporary_goes(cache, tmp_path, at):
    path = write(tmp_path / "a.tck", lines(6000))
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    done = subprocess.run([sys.executable, "-c", KILLER, str(path), str(at)], env=env, timeout=60)
    assert done.returncode == -9
    assert not packs(cache)
    temporaries = list(cache.glob(".*.tmp"))
    assert len(temporaries) == 1 and temporaries[0].stat().st_size > 0  # cut off mid-write
    opened = TractogramFile(path)
    assert_nibabel(opened.tractogram, path)
    assert opened.cache_entry is not None and not list(cache.glob(".*.tmp"))


@pytest.fixture
def full_disk(tmp_path):
    """A real 1 MB filesystem (tmpfs) as the cache root; skipped where mounting is not allowed."""
    mount = tmp_path / "small"
    mount.mkdir()
    if subprocess.run(["mount", "-t", "tmpfs", "-o", "size=1m", "tmpfs", str(mount)],
                      capture_output=True).returncode:
        pytest.skip("cannot mount a small tmpfs here (needs root)")
    try:
        yield mount
    finally:
        subprocess.run(["umount", str(mount)], check=False)


def test_a_full_disk_deletes_the_partial_and_reads_from_the_file(full_disk, tmp_path, monkeypatch, capfd):
    monkeypatch.setenv(cache_dir.ENV, str(full_disk))
    path = write(tmp_path / "a.tck", lines(6000))  # 2 MB of points: more than the disk
    opened = TractogramFile(path)
    assert_nibabel(opened.tractogram, path)
    assert opened.cache_entry is None
    err = capfd.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "not cached" in err[0] and "No space left" in err[0]
    left = [p for p in full_disk.rglob("*") if p.is_file()]
    assert not left  # the partial is deleted


@pytest.mark.gl
def test_render_on_a_full_disk_warns_once_and_exits_0(full_disk, tmp_path):
    path = write(tmp_path / "a.tck", lines(6000))
    out = tmp_path / "a.png"
    env = {**os.environ, cache_dir.ENV: str(full_disk), "PYTHONPATH": str(ROOT)}
    done = subprocess.run([sys.executable, "-m", "touchframe", "render", str(path), "--out", str(out),
                           "--size", "64x48", "--ssaa", "1"], env=env, capture_output=True, text=True,
                          timeout=120)
    assert done.returncode == 0, done.stderr
    assert out.exists()
    assert len([line for line in done.stderr.splitlines() if "not cached" in line]) == 1
    assert not [p for p in (full_disk / "tractograms").rglob("*") if p.is_file()]


def test_prune_keeps_the_cap_least_recent_first_and_never_an_entry_in_use(cache, tmp_path, monkeypatch):
    paths = [write(tmp_path / f"{i}.tck", lines(3000, seed=i)) for i in range(3)]
    held = TractogramFile(paths[0])
    _ = held.tractogram  # mapped (in use) all along, and the oldest
    for path in paths[1:]:
        _ = TractogramFile(path).tractogram
    found = tractogram_cache.entries()
    assert len(found) == 3
    one = max(e.bytes for e in found)
    removed = tractogram_cache.prune(cap=one)
    sources = {e.source for e in removed}
    assert str(paths[0].resolve()) not in sources and len(removed) == 1  # in use: skipped
    assert str(paths[1].resolve()) in sources  # the least recently used of the others
    del held
    gc.collect()
    removed = tractogram_cache.prune(cap=one)
    assert {e.source for e in removed} == {str(paths[0].resolve())}


def test_the_index_is_saved_beside_the_entry_and_mapped_next_time(cache, tmp_path):
    path = write(tmp_path / "a.tck", lines())
    first = FiberIndex(TractogramFile(path).tractogram).build()
    # built into the index's own file (file-backed pages, not private), as the in-memory build
    assert isinstance(first.grid.point.base.obj, mmap.mmap) and first.grid.point.flags.writeable
    in_memory = SegmentGrid.build(first.tractogram)
    for key in ("cell_start", "point", "count", "streamline"):
        assert np.array_equal(getattr(first.grid, key), getattr(in_memory, key)), key
    tractogram_cache.wait_commits()  # saved on a background thread
    assert [p.suffix for p in sorted(cache.iterdir())] == [".grid", ".pack"]
    tractogram = TractogramFile(path).tractogram
    index = FiberIndex(tractogram)
    grid = index.grid
    assert not grid.point.flags.writeable  # mapped, not built
    assert np.array_equal(grid.cell_start, first.grid.cell_start)
    box = Box((-10.0, -10.0, -10.0), (10.0, 10.0, 10.0))
    assert np.array_equal(index.select([box]), select_bruteforce(tractogram, [box]))
    # a converted-again pack (another uuid) does not take the old index
    write(tmp_path / "b.tck", lines(seed=3)).replace(path)
    fresh = FiberIndex(TractogramFile(path).tractogram)
    assert fresh.grid.point.flags.writeable  # built again, then saved
    assert np.array_equal(fresh.select([box]), select_bruteforce(fresh.tractogram, [box]))


def test_cache_list_and_clear(cache, tmp_path):
    path = write(tmp_path / "a.tck", lines())
    held = FiberIndex(TractogramFile(path).tractogram).build()
    (cache.parent / "meshes").mkdir(parents=True)
    (cache.parent / "meshes" / "x.mesh").write_bytes(b"0" * 1000)
    listed = run_cli("cache", "list")
    assert listed.returncode == 0, listed.stderr
    assert "meshes: 1 files" in listed.stdout and "tractograms: 1 entries" in listed.stdout
    assert f"{path.resolve()}: 4000 streamlines" in listed.stdout and "indexed" in listed.stdout
    assert "in use" in listed.stdout  # this process maps it
    cleared = run_cli("cache", "clear")
    assert cleared.returncode == 0, cleared.stderr
    assert "meshes: removed 1 files" in cleared.stdout and "(1 in use, kept)" in cleared.stdout
    assert len(packs(cache)) == 1 and not list((cache.parent / "meshes").iterdir())
    del held
    gc.collect()
    cleared = run_cli("cache", "clear", "--kind", "tractograms")
    assert "tractograms: removed 1 entries" in cleared.stdout and "meshes" not in cleared.stdout
    assert not list(cache.iterdir())


def test_verify_on_the_command_line_reaches_every_reader(monkeypatch):
    import argparse

    from touchframe.data.scene_args import add_scene_arguments

    monkeypatch.delenv(tractogram_cache.VERIFY_ENV, raising=False)
    parser = argparse.ArgumentParser()
    add_scene_arguments(parser)
    parser.parse_args(["a.tck"])
    assert not tractogram_cache.verify_requested()
    parser.parse_args(["a.tck", "--verify"])
    assert tractogram_cache.verify_requested()  # in the environment: a cohort's workers inherit it


def test_points_gathered_after_the_read_are_written_into_the_entry(cache, tmp_path):
    """A tractogram that gathered its points elsewhere (empty streamlines dropped) does not
    leave the reader's rows in the entry."""
    from touchframe.fibers.tractogram import Tractogram

    path = write(tmp_path / "a.tck", lines())
    writer = tractogram_cache.PackWriter(path)
    writer.allocate(200_000)[:] = 7.0  # what the reader wrote, then dropped
    other = Tractogram.from_arrays(lines(3000, seed=2))
    entry = writer.finish(other, [])
    assert entry is not None and np.array_equal(entry.tractogram.points, other.points)
    assert np.array_equal(tractogram_cache.open_entry(path).tractogram.offsets, other.offsets)


NO_FCNTL = """
import sys
sys.modules["fcntl"] = None  # as on Windows: importing it fails
from touchframe.data.tractogram_files import TractogramFile
for _ in range(2):
    t = TractogramFile(sys.argv[1]).tractogram
    print(t.n_streamlines, t.n_points, t.sidecar is None, float(t.points.sum()))
"""


def test_without_fcntl_the_cache_is_off_said_once_and_files_still_read(cache, tmp_path):
    """Windows has no ``fcntl``: the module imports, the cache is off (one warning per
    process, however many files), and the points are the file's."""
    path = write(tmp_path / "a.tck", lines())
    points, lengths = nibabel_points(path)
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    done = subprocess.run([sys.executable, "-c", NO_FCNTL, str(path)], env=env, capture_output=True,
                          text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    rows = [line.split() for line in done.stdout.strip().splitlines()]
    assert rows == [[str(len(lengths)), str(len(points)), "True", repr(float(points.sum()))]] * 2
    said = [line for line in done.stderr.splitlines() if "cache: off" in line]
    assert len(said) == 1 and said[0].startswith("touchframe: warning:")
    assert not packs(cache) and not (cache.is_dir() and list(cache.glob(".*.tmp")))


def test_without_fcntl_in_process_nothing_is_written(cache, tmp_path, monkeypatch, capfd):
    monkeypatch.setattr(tractogram_cache, "fcntl", None)
    monkeypatch.setattr(tractogram_cache, "_said_off", [])
    path = write(tmp_path / "a.tck", lines())
    opened = TractogramFile(path)
    assert_nibabel(opened.tractogram, path)
    assert opened.cache_entry is None and not packs(cache)
    assert tractogram_cache.open_entry(path) is None and not tractogram_cache.available()
    assert capfd.readouterr().err.count("cache: off") == 1


def test_a_stored_trx_keeps_its_order_and_index_in_the_cache_without_its_points(cache, tmp_path):
    from touchframe.fibers.display_subset import DisplaySubset, display_order

    path = write_trx(tmp_path, "a.trx", lines(6000))
    first = TractogramFile(path).tractogram
    assert first.sidecar is not None and not first.points.flags.writeable  # the zip, mapped
    built = FiberIndex(first).build()
    assert built.grid.point.flags.writeable  # built the first time, then saved
    tractogram_cache.wait_commits()
    assert [p.suffix for p in sorted(cache.iterdir())] == [".grid", ".pack"]
    assert sum(p.stat().st_size for p in cache.iterdir()) < first.points.nbytes
    again = TractogramFile(path).tractogram
    index = FiberIndex(again)
    assert not index.grid.point.flags.writeable  # mapped, not rebuilt
    assert np.array_equal(index.grid.cell_start, built.grid.cell_start)
    stored = again.sidecar.display()
    assert stored is not None and not stored[0].flags.writeable
    assert np.array_equal(DisplaySubset(again).order, display_order(again))
    assert again.bounds == first.bounds == tuple(
        (float(again.points[:, k].min()), float(again.points[:, k].max())) for k in range(3))
    box = Box((-10.0, -10.0, -10.0), (10.0, 10.0, 10.0))
    assert np.array_equal(index.select([box]), select_bruteforce(again, [box]))
    # a changed .trx (other points, other count) is a miss: derived and indexed again
    other = write_trx(tmp_path, "b.trx", lines(5000, seed=4))
    other.replace(path)
    changed = TractogramFile(path).tractogram
    assert changed.n_streamlines == 5000 and changed.sidecar is not None
    assert changed.sidecar.header["uuid"] != again.sidecar.header["uuid"]
    fresh = FiberIndex(changed)
    assert fresh.grid.point.flags.writeable
    assert np.array_equal(fresh.select([box]), select_bruteforce(changed, [box]))
    assert np.array_equal(DisplaySubset(changed).order, display_order(changed))


def test_the_write_back_of_the_points_starts_while_the_file_is_read(cache, tmp_path, monkeypatch):
    """Each window of written points is handed to the disk as the read passes it (and the
    source's read pages let go), in order, without gaps, up to the points' end; the entry
    is the file's all the same."""
    path = write(tmp_path / "a.tck", lines(6000))
    calls: list[tuple[int, int, int]] = []
    monkeypatch.setattr(tractogram_cache, "WRITEBACK_BYTES", 1 << 16)
    monkeypatch.setattr(tractogram_cache, "_start_writeback", lambda fd, at, n: calls.append((fd, at, n)))
    monkeypatch.setattr(tck_format, "CHUNK_ROWS", 1 << 12)  # many chunks
    opened = TractogramFile(path)
    assert_nibabel(opened.tractogram, path)
    assert opened.cache_entry is not None
    fds = sorted({fd for fd, _, _ in calls})
    assert len(fds) == 2  # the temporary's and the source's
    entry_fd = calls[0][0]
    entry = [(at, n) for fd, at, n in calls if fd == entry_fd]
    source = [(at, n) for fd, at, n in calls if fd != entry_fd]
    assert len(entry) > 10 and entry[0][0] == tractogram_cache.POINTS_AT
    assert all(a + n == b for (a, n), (b, _) in itertools.pairwise(entry))  # contiguous, in order
    rows = (path.stat().st_size - nib.streamlines.load(path, lazy_load=True).header["_offset_data"]) // 12 - 1
    assert entry[-1][0] + entry[-1][1] == tractogram_cache.POINTS_AT + rows * 12  # to the end
    assert all(at == 0 for at, _ in source) and source[-1][1] == path.stat().st_size
