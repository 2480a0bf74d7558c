"""The chunked .tck reader equals nibabel's reading, point for point, and fails as one line."""

from __future__ import annotations

from pathlib import Path

import nibabel as nib
import numpy as np
import pytest
from nibabel.streamlines import TckFile
from nibabel.streamlines import Tractogram as NibTractogram

from touchframe.commands.bench.tractogram_synth import synthetic_tractogram
from touchframe.data.errors import DataError
from touchframe.data.tractogram_files import TractogramFile
from touchframe.data.tractogram_formats import tck
from touchframe.data.tractogram_formats.tck import read_tck_points, write_tck

NIBABEL_DATA = Path(nib.__file__).parent / "tests" / "data"
PACKAGED = sorted(p.name for p in NIBABEL_DATA.glob("*.tck"))


def _nibabel(path: Path) -> tuple[np.ndarray, np.ndarray] | None:
    """nibabel's points and lengths, or None when nibabel refuses the file."""
    try:
        seq = nib.streamlines.load(path, lazy_load=False).streamlines
    except Exception:  # any refusal; ours must refuse too (checked by the caller)
        return None
    return np.asarray(seq.get_data(), np.float32).reshape(-1, 3), np.asarray(seq._lengths, np.int64)


@pytest.mark.parametrize("name", PACKAGED)
def test_nibabel_packaged_tck_files_read_as_nibabel_reads_them(name):
    path = NIBABEL_DATA / name
    expected = _nibabel(path)
    if expected is None:
        with pytest.raises(DataError) as info:
            TractogramFile.from_path(path).tractogram  # noqa: B018
        assert "\n" not in str(info.value)
        return
    tractogram = TractogramFile.from_path(path).tractogram
    points, lengths = expected
    assert np.array_equal(tractogram.points, points)
    assert np.array_equal(tractogram.lengths, lengths[lengths > 0])


def test_packaged_files_include_the_odd_ones():
    assert {"simple.tck", "simple_big_endian.tck", "matlab_nan.tck", "empty.tck"} <= set(PACKAGED)


def test_written_files_read_as_nibabel_reads_them_across_chunks(tmp_path, monkeypatch):
    # chunks of 7 rows: streamlines and delimiters cross chunk borders everywhere
    monkeypatch.setattr(tck, "CHUNK_ROWS", 7)
    rng = np.random.default_rng(3)
    lines = [rng.normal(size=(n, 3)).astype(np.float32) for n in (1, 2, 9, 1, 30, 6, 7, 8)]
    TckFile(NibTractogram(lines, affine_to_rasmm=np.eye(4))).save(tmp_path / "nib.tck")
    ours = TractogramFile.from_path(tmp_path / "nib.tck").tractogram
    assert np.array_equal(ours.points, np.concatenate(lines))
    assert ours.lengths.tolist() == [len(s) for s in lines]


def test_write_tck_is_read_back_by_nibabel(tmp_path):
    tractogram = synthetic_tractogram(300, seed=2, min_points=2, max_points=40)
    write_tck(tmp_path / "ours.tck", tractogram.points, tractogram.offsets)
    points, lengths = _nibabel(tmp_path / "ours.tck")
    assert np.array_equal(points, tractogram.points) and np.array_equal(lengths, tractogram.lengths)
    opened = TractogramFile.from_path(tmp_path / "ours.tck")
    assert opened.header_count == 300
    assert np.array_equal(opened.tractogram.points, tractogram.points)
    assert not (tmp_path / "ours.tck.part").exists()


def test_progress_is_reported_per_chunk(tmp_path, monkeypatch):
    monkeypatch.setattr(tck, "CHUNK_ROWS", 50)
    tractogram = synthetic_tractogram(40, seed=1, min_points=5, max_points=20)
    write_tck(tmp_path / "a.tck", tractogram.points, tractogram.offsets)
    seen: list[float] = []
    opened = TractogramFile.from_path(tmp_path / "a.tck")
    opened.progress = seen.append
    assert not opened.loaded
    _ = opened.tractogram
    assert opened.loaded and seen[0] == 0.0 and seen[-1] == 1.0 and len(seen) > 4
    assert seen == sorted(seen)


def _body(rows: list[list[float]]) -> bytes:
    return np.asarray(rows, "<f4").tobytes()


@pytest.mark.parametrize("rows, expected", [
    ([[1, 2, 3], [np.nan] * 3], "no end-of-file marker"),
    ([[1, 2, 3], [np.nan] * 3, [np.inf] * 3, [1, 2, 3]], "no end-of-file marker"),
    ([[1, 2, 3], [np.inf] * 3], "delimiter"),
    ([[1, np.nan, 3], [np.nan] * 3, [np.inf] * 3], "1 points are not finite"),
    ([[1, 2, 3], [np.inf] * 3, [np.nan] * 3, [np.inf] * 3], "1 points are not finite"),
])
def test_malformed_data_is_one_line(tmp_path, rows, expected):
    lines = [np.zeros((2, 3), np.float32)]
    TckFile(NibTractogram(lines, affine_to_rasmm=np.eye(4))).save(tmp_path / "ok.tck")
    header = TractogramFile.from_path(tmp_path / "ok.tck").header
    head = (tmp_path / "ok.tck").read_bytes()[: header["_offset_data"]]
    path = tmp_path / "bad.tck"
    path.write_bytes(head + _body(rows))
    assert _nibabel(path) is None or expected == "1 points are not finite"  # nibabel refuses too
    with pytest.raises(DataError) as info:
        TractogramFile.from_path(path).tractogram  # noqa: B018
    assert expected in str(info.value) and "\n" not in str(info.value)


def test_read_tck_points_raw_tail_bytes(tmp_path):
    path = tmp_path / "odd.tck"
    path.write_bytes(b"\0" * 10 + _body([[1, 2, 3], [np.nan] * 3, [np.inf] * 3]) + b"\0\0")
    with pytest.raises(tck.TckError, match="not whole"):
        read_tck_points(path, 10, np.dtype("<f4"))
    path.write_bytes(b"\0" * 10 + _body([[1, 2, 3], [np.nan] * 3, [np.inf] * 3]))
    points, lengths = read_tck_points(path, 10, np.dtype("<f4"))
    assert points.tolist() == [[1, 2, 3]] and lengths.tolist() == [1]


def test_scene_check_of_a_big_tck_reads_headers_and_a_sample(tmp_path, monkeypatch, capsys):
    """scene check on a .tck over CHECK_SAMPLE_POINTS points: header counts, sampled bounds, and
    the points are never read (58 s and 8.4 GB at 10^6 streamlines before, 0.5 s and 53 MB now)."""
    from touchframe.commands.main import main
    from touchframe.data import tractogram_files

    monkeypatch.setattr(tractogram_files, "CHECK_SAMPLE_POINTS", 500)
    monkeypatch.setattr(tractogram_files, "CHECK_BLOCKS", 10)
    tractogram = synthetic_tractogram(200, seed=4, min_points=20, max_points=40)
    write_tck(tmp_path / "big.tck", tractogram.points, tractogram.offsets)
    opened = TractogramFile.from_path(tmp_path / "big.tck")
    assert opened.header_points == tractogram.n_points and opened.reads_sample
    facts = opened.facts()
    assert (facts.n_streamlines, facts.n_points, facts.exact) == (200, tractogram.n_points, False)
    sample = opened.check_points()
    assert 400 <= len(sample) <= 500 and not opened.loaded
    assert np.isin(sample.view("V12"), tractogram.points.view("V12")).all()  # real points
    lo, hi = np.array(facts.bounds).T
    assert (lo >= tractogram.points.min(axis=0)).all() and (hi <= tractogram.points.max(axis=0)).all()
    assert main(["scene", "check", str(tmp_path / "big.tck")]) == 0
    out = capsys.readouterr().out
    assert f"200 streamlines  {tractogram.n_points} points" in out and "bounds of a sample" in out


def test_a_terminal_gets_a_bar_for_a_slow_read_and_it_is_cleared(tmp_path, monkeypatch):
    import io

    from touchframe import progress

    class Tty(io.StringIO):
        def isatty(self):
            return True

    stream = Tty()
    clock = iter(np.arange(0.0, 1000.0, 0.5))  # every reading of the clock half a second later
    monkeypatch.setattr(progress.sys, "stderr", stream)
    monkeypatch.setattr(progress.time, "monotonic", lambda: float(next(clock)))
    monkeypatch.setattr(tck, "CHUNK_ROWS", 100)
    tractogram = synthetic_tractogram(30, seed=1, min_points=10, max_points=20)
    write_tck(tmp_path / "a.tck", tractogram.points, tractogram.offsets)
    TractogramFile.from_path(tmp_path / "a.tck").tractogram  # noqa: B018
    text = stream.getvalue()
    assert "reading a.tck [" in text and "100 %" in text and text.endswith("\r")
    quiet = io.StringIO()  # not a terminal: nothing
    bar = progress.TerminalBar("x", stream=quiet, delay_s=0.0)
    bar(0.5)
    bar.close()
    assert quiet.getvalue() == ""


def test_blocks_writer_is_the_packed_writer(tmp_path):
    """bench scale writes 10^7 streamlines block by block (12 GB never in memory): the same
    bytes as the packed writer, and a block count that disagrees with the header is refused
    with no file left behind."""
    from touchframe.commands.bench.tractogram_synth import synthetic_blocks
    from touchframe.data.tractogram_formats.tck import write_tck_blocks

    n = 70_000  # two of synth's blocks
    tractogram = synthetic_tractogram(n, seed=4, min_points=2, max_points=6)
    write_tck(tmp_path / "packed.tck", tractogram.points, tractogram.offsets)
    write_tck_blocks(tmp_path / "blocks.tck", n, synthetic_blocks(n, seed=4, min_points=2, max_points=6))
    assert (tmp_path / "packed.tck").read_bytes() == (tmp_path / "blocks.tck").read_bytes()
    with pytest.raises(ValueError, match="header says 5"):
        write_tck_blocks(tmp_path / "bad.tck", 5, synthetic_blocks(3, seed=1))
    assert sorted(p.name for p in tmp_path.iterdir()) == ["blocks.tck", "packed.tck"]
