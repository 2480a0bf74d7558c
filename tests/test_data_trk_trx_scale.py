"""Issue 14: .trk read in numpy chunks, .trx kept memory-mapped, both header-first for checks.

Every reading is compared point for point with nibabel's / trx-python's own reading of the
same real file (nibabel's packaged .trk files and files nibabel or trx-python write here).
"""

from __future__ import annotations

import itertools
import os
import zipfile
from pathlib import Path

import nibabel as nib
import numpy as np
import pytest
from nibabel.streamlines import Field
from nibabel.streamlines import Tractogram as NibTractogram
from nibabel.streamlines.trk import TrkFile, header_2_dtype
from nibabel.testing import data_path

import touchframe.data.tractogram_formats.trk as trk_module
from touchframe.commands.bench.tractogram_synth import synthetic_tractogram
from touchframe.data.errors import DataError
from touchframe.data.tractogram_files import CHECK_SAMPLE_POINTS, TractogramFile
from touchframe.data.tractogram_formats.trk import read_trk_points, record_starts, write_trk

PACKAGED = ["standard.trk", "standard.LPS.trk", "simple.trk", "complex.trk", "complex_big_endian.trk",
            "empty.trk"]


def nibabel_reading(path: Path) -> tuple[np.ndarray, np.ndarray]:
    loaded = nib.streamlines.load(path, lazy_load=False).streamlines
    return np.asarray(loaded._data, np.float32).reshape(-1, 3), np.asarray(loaded._lengths, np.int64)


def ours(path: Path, **kw) -> tuple[np.ndarray, np.ndarray]:
    header = dict(nib.streamlines.load(path, lazy_load=True).header)
    points, lengths, _ = read_trk_points(path, header, **kw)
    return points, lengths


def assert_same_as_nibabel(path: Path, **kw) -> None:
    want_points, want_lengths = nibabel_reading(path)
    points, lengths = ours(path, **kw)
    assert points.dtype == np.float32 and points.flags.c_contiguous
    np.testing.assert_array_equal(lengths, want_lengths)
    np.testing.assert_array_equal(points, want_points)  # the same float32 arithmetic: bit for bit


def write_nibabel_trk(path: Path, lines: list[np.ndarray], scalars: int = 0, properties: int = 0,
                      affine: np.ndarray | None = None, order: str = "LAS") -> Path:
    """A .trk written by nibabel, with per-point scalars and per-streamline properties."""
    rng = np.random.default_rng(1)
    per_point = ({"s": [rng.normal(size=(len(s), scalars)).astype(np.float32) for s in lines]}
                 if scalars else {})
    per_line = {"p": rng.normal(size=(len(lines), properties)).astype(np.float32)} if properties else {}
    tractogram = NibTractogram([np.asarray(s, np.float32) for s in lines], data_per_point=per_point,
                               data_per_streamline=per_line, affine_to_rasmm=np.eye(4))
    header = TrkFile.create_empty_header()
    vox = (np.array([[-1.5, 0, 0, 90], [0, 2.0, 0, -126], [0, 0, 2.5, -72], [0, 0, 0, 1]])
           if affine is None else affine)
    header[Field.VOXEL_TO_RASMM] = vox
    header[Field.VOXEL_SIZES] = np.abs(np.diag(vox)[:3])
    header[Field.DIMENSIONS] = (121, 145, 121)
    header[Field.VOXEL_ORDER] = order
    TrkFile(tractogram, header).save(path)
    return path


def big_endian_copy(src: Path, dst: Path) -> Path:
    """The same .trk in big-endian byte order: the header field by field, every data word swapped
    (the data section is all 4-byte int32 counts and float32 values)."""
    blob = src.read_bytes()
    header = np.frombuffer(blob[:1000], dtype=header_2_dtype)
    swapped = header.astype(header_2_dtype.newbyteorder(">")).tobytes()
    words = np.frombuffer(blob[1000:], dtype="<u4").astype(">u4").tobytes()
    dst.write_bytes(swapped + words)
    return dst


def lines_with(n: int, seed: int = 0) -> list[np.ndarray]:
    rng = np.random.default_rng(seed)
    return [rng.normal(0, 30, size=(int(k), 3)).astype(np.float32) for k in rng.integers(1, 40, n)]


@pytest.mark.parametrize("name", PACKAGED)
def test_nibabel_packaged_trk_files_read_as_nibabel_reads_them(name):
    path = Path(data_path) / name
    assert_same_as_nibabel(path)
    opened = TractogramFile.from_path(path)
    want_points, want_lengths = nibabel_reading(path)
    tractogram = opened.tractogram
    keep = want_lengths > 0
    assert tractogram.n_streamlines == int(keep.sum())
    np.testing.assert_array_equal(tractogram.points, want_points)


@pytest.mark.parametrize("scalars,properties", [(0, 0), (0, 2), (3, 0), (2, 5)])
def test_written_trk_with_scalars_and_properties_and_big_endian(tmp_path, scalars, properties):
    lines = [*lines_with(60), np.array([[1.0, 2.0, 3.0]], np.float32)]  # a single-point one too
    path = write_nibabel_trk(tmp_path / "a.trk", lines, scalars, properties)
    assert_same_as_nibabel(path)
    swapped = big_endian_copy(path, tmp_path / "b.trk")
    assert nib.streamlines.load(swapped, lazy_load=True).header[Field.ENDIANNESS] == ">"
    assert_same_as_nibabel(swapped)
    np.testing.assert_array_equal(ours(swapped)[0], ours(path)[0])
    # and ~equal to what was written (RAS+ mm through voxmm and back: float32 rounding)
    np.testing.assert_allclose(ours(path)[0], np.concatenate(lines), atol=1e-4)


def test_chunk_boundaries_long_streamlines_zeros_and_denormals(tmp_path, monkeypatch):
    """Tiny chunks: records straddle every boundary, one streamline is longer than a chunk
    (the buffer grows for it); +0.0 and denormal coordinates are the only words that look
    like point counts, and the chain from word 0 never takes them."""
    lines = lines_with(40, seed=3)
    lines[5][:, :] = 0.0  # 0.0 read as int32 is a count of 0
    lines[9][:, 1] = np.float32(1e-44)  # a denormal: int32 7
    lines[12] = np.random.default_rng(0).normal(size=(300, 3)).astype(np.float32)
    identity = np.diag([1.0, 1.0, 1.0, 1.0])
    for scalars, properties, affine in [(0, 0, identity), (1, 2, identity), (0, 0, None), (2, 1, None)]:
        path = write_nibabel_trk(tmp_path / f"c{scalars}{affine is None}.trk", lines, scalars, properties,
                                 affine=affine, order="RAS" if affine is not None else "LAS")
        monkeypatch.setattr(trk_module, "AFFINE_ROWS", 7)
        full = ours(path)
        monkeypatch.setattr(trk_module, "CHUNK_WORDS", 64)
        fractions: list[float] = []
        assert_same_as_nibabel(path, progress=fractions.append)
        chunked = ours(path)
        monkeypatch.undo()
        np.testing.assert_array_equal(chunked[0], full[0])
        assert len(fractions) > 20 and fractions == sorted(fractions) and fractions[-1] == 1.0


def test_record_starts_is_the_chain_from_word_zero():
    # records: n=2 (7 words), n=0 (1 word), n=1 (4 words), then a partial record (n=5)
    words = np.array([2, 0, 0, 0, 0, 0, 0, 0, 1, 0, 0, 0, 5, 9], np.int32)
    np.testing.assert_array_equal(record_starts(words, 3, 0), [0, 7, 8])
    assert record_starts(np.array([-1, 0, 0], np.int32), 3, 0).size == 0
    assert record_starts(np.array([4, 0, 0], np.int32), 3, 0).size == 0


def test_zero_streamlines_and_count_not_recorded(tmp_path):
    empty = write_nibabel_trk(tmp_path / "empty.trk", [])
    assert_same_as_nibabel(empty)
    opened = TractogramFile.from_path(empty)
    assert opened.tractogram.n_streamlines == 0 and "empty" in opened.warnings[0]
    lines = lines_with(30)
    path = write_nibabel_trk(tmp_path / "a.trk", lines)
    blob = bytearray(path.read_bytes())
    blob[988:992] = np.int32(0).tobytes()  # n_count 0: "not recorded", read to the end
    unknown = tmp_path / "unknown.trk"
    unknown.write_bytes(bytes(blob))
    assert_same_as_nibabel(unknown)
    assert TractogramFile.from_path(unknown).header_points is None  # no count: the size cannot tell


def test_bytes_after_the_header_count_are_ignored_with_a_warning(tmp_path):
    lines = lines_with(10)
    path = write_nibabel_trk(tmp_path / "a.trk", lines)
    longer = tmp_path / "longer.trk"
    longer.write_bytes(path.read_bytes() + np.array([3, 1, 2, 3], "<i4").tobytes())
    assert_same_as_nibabel(longer)
    opened = TractogramFile.from_path(longer)
    assert opened.tractogram.n_streamlines == 10
    assert any("16 bytes after the header's 10 streamlines are ignored" in w for w in opened.warnings)


def test_truncated_and_corrupt_trk_are_one_line(tmp_path):
    path = write_nibabel_trk(tmp_path / "a.trk", lines_with(10))
    blob = path.read_bytes()
    negative = bytearray(blob)
    negative[1000:1004] = np.int32(-5).tobytes()
    huge = bytearray(blob)
    huge[1000:1004] = np.int32(2**30).tobytes()
    cases = {
        "mid_record.trk": (blob[:-10], "ends too early"),
        "mid_count.trk": (blob[:1000] + blob[1000:1002], "ends too early"),
        "negative.trk": (bytes(negative), "negative point count"),
        "huge.trk": (bytes(huge), "ends too early"),
        "short_header.trk": (blob[:999], "cannot read as TRK"),
    }
    for name, (data, expected) in cases.items():
        bad = tmp_path / name
        bad.write_bytes(data)
        with pytest.raises(DataError) as info:
            TractogramFile.from_path(bad).tractogram  # noqa: B018
        message = str(info.value)
        assert message.startswith(f"{bad}: ") and expected in message and "\n" not in message, message
    nan = tmp_path / "nan.trk"
    write_nibabel_trk(nan, [np.array([[0, 0, 0], [np.nan, 1, 2]], np.float32)], affine=np.eye(4), order="RAS")
    with pytest.raises(DataError, match="1 points are not finite"):
        TractogramFile.from_path(nan).tractogram  # noqa: B018


def test_write_trk_is_read_back_by_nibabel(tmp_path):
    tractogram = synthetic_tractogram(200, seed=2)
    header = {Field.VOXEL_TO_RASMM: np.array([[-2.0, 0, 0, 90], [0, 2.0, 0, -126], [0, 0, 2.0, -72],
                                              [0, 0, 0, 1]]),
              Field.VOXEL_SIZES: (2.0, 2.0, 2.0), Field.DIMENSIONS: (91, 109, 91), Field.VOXEL_ORDER: b"LAS"}
    path = tmp_path / "w.trk"
    write_trk(path, tractogram.points, tractogram.offsets, header)
    want_points, want_lengths = nibabel_reading(path)
    np.testing.assert_array_equal(want_lengths, np.diff(tractogram.offsets))
    np.testing.assert_allclose(want_points, tractogram.points, atol=1e-4)
    assert_same_as_nibabel(path)


@pytest.mark.parametrize("walk_max", [trk_module.WALK_MAX, 100])
def test_big_trk_facts_and_check_come_from_the_header_and_a_true_sample(tmp_path, monkeypatch, walk_max):
    """Both samples (prefix walk; resynchronised spans when there are more streamlines than
    ``WALK_MAX``) hold only points of the file and nearly span its bounds, without a full read."""
    monkeypatch.setattr(trk_module, "WALK_MAX", walk_max)
    if walk_max < 1500:
        monkeypatch.setattr(trk_module, "_sample_walk", lambda *a: pytest.fail("the spans fell back"))
    tractogram = synthetic_tractogram(1500, seed=4)
    assert tractogram.n_points > CHECK_SAMPLE_POINTS
    path = tmp_path / "big.trk"
    write_trk(path, tractogram.points, tractogram.offsets,
              {Field.VOXEL_TO_RASMM: np.diag([-1.0, 1.0, 1.0, 1.0]),
               Field.VOXEL_ORDER: b"LAS", Field.VOXEL_SIZES: (1.0, 1.0, 1.0)})
    opened = TractogramFile.from_path(path)
    assert opened.header_points == tractogram.n_points and opened.reads_sample
    facts = opened.facts()
    assert not opened.loaded and not facts.exact
    assert (facts.n_streamlines, facts.n_points) == (1500, tractogram.n_points)
    sample = opened.check_points()
    assert not opened.loaded and 0.5 * CHECK_SAMPLE_POINTS < len(sample) <= CHECK_SAMPLE_POINTS
    full = opened.tractogram.points
    as_rows = np.ascontiguousarray(full).view([("", np.float32)] * 3).ravel()
    sample_rows = np.ascontiguousarray(sample).view([("", np.float32)] * 3).ravel()
    assert np.isin(sample_rows, as_rows).all()  # every sampled point is a point of the file
    for (lo, hi), (true_lo, true_hi) in zip(facts.bounds, opened.tractogram.bounds, strict=True):
        assert true_lo <= lo < hi <= true_hi and (hi - lo) > 0.8 * (true_hi - true_lo)


# --- .trx ---------------------------------------------------------------------------------


def write_trx(tmp_path: Path, name: str, lines: list[np.ndarray], compression: int = zipfile.ZIP_STORED,
              dtype: type = np.float32) -> Path:
    import trx.trx_file_memmap as tmm

    reference = tmp_path / "ref.nii.gz"
    if not reference.exists():
        nib.save(nib.Nifti1Image(np.zeros((20, 30, 10), np.float32), np.eye(4)), reference)
    written = tmm.TrxFile.from_tractogram(NibTractogram(lines, affine_to_rasmm=np.eye(4)),
                                          reference=str(reference), dtype_dict={"positions": dtype,
                                                                                "offsets": np.uint64})
    tmm.save(written, str(tmp_path / name), compression_standard=compression)
    written.close()
    return tmp_path / name


def trx_reading(path: Path) -> tuple[np.ndarray, np.ndarray]:
    import trx.trx_file_memmap as tmm

    trx = tmm.load(str(path))
    try:
        return (np.array(trx.streamlines._data, dtype=np.float32),
                np.array(trx.streamlines._lengths, dtype=np.int64))
    finally:
        trx.close()


def mapped_read_only(array: np.ndarray) -> bool:
    base = array
    while isinstance(base, np.ndarray):
        if isinstance(base, np.memmap):
            return base.mode == "r"
        base = base.base
    return False


@pytest.mark.parametrize("compression", [zipfile.ZIP_STORED, zipfile.ZIP_DEFLATED])
def test_trx_points_stay_memory_mapped_and_no_temporary_folder_outlives_the_read(
        tmp_path, monkeypatch, compression):
    pytest.importorskip("trx")
    scratch = tmp_path / "trx_tmp"
    scratch.mkdir()
    monkeypatch.setenv("TRX_TMPDIR", str(scratch))
    lines = lines_with(50, seed=5)
    path = write_trx(tmp_path, "a.trx", lines, compression)
    want_points, want_lengths = trx_reading(path)
    opened = TractogramFile.from_path(path)
    assert opened.header_count == 50 and opened.header_points == len(want_points)
    fractions: list[float] = []
    opened.progress = fractions.append
    tractogram = opened.tractogram
    assert list(scratch.iterdir()) == []  # trx-python's extraction (compressed) is gone already
    assert mapped_read_only(tractogram.points) and not tractogram.points.flags.writeable
    np.testing.assert_array_equal(tractogram.points, want_points)
    np.testing.assert_array_equal(tractogram.points, np.concatenate(lines))
    np.testing.assert_array_equal(tractogram.lengths, want_lengths)
    assert fractions[0] == 0.0 and fractions[-1] == 1.0
    # the points outlive every other reference to the file's map
    points = tractogram.points
    del tractogram, opened
    expected = float(np.concatenate(lines).astype(np.float64).sum())
    assert float(points.sum()) == pytest.approx(expected, rel=1e-5)


@pytest.mark.parametrize("dtype", [np.float16, np.float64])
def test_trx_float16_and_float64_positions_become_float32(tmp_path, dtype):
    pytest.importorskip("trx")
    lines = lines_with(20, seed=6)
    path = write_trx(tmp_path, "h.trx", lines, dtype=dtype)
    want_points, _ = trx_reading(path)
    tractogram = TractogramFile.from_path(path).tractogram
    assert tractogram.points.dtype == np.float32
    np.testing.assert_array_equal(tractogram.points, want_points)


def test_big_trx_facts_from_the_header_and_a_mapped_sample(tmp_path):
    pytest.importorskip("trx")
    synthetic = synthetic_tractogram(1200, seed=7)
    assert synthetic.n_points > CHECK_SAMPLE_POINTS
    lines = [synthetic.points[a:b] for a, b in itertools.pairwise(synthetic.offsets)]
    stored = write_trx(tmp_path, "big.trx", lines)
    opened = TractogramFile.from_path(stored)
    assert opened.reads_sample
    facts = opened.facts()
    assert not opened.loaded and not facts.exact
    assert (facts.n_streamlines, facts.n_points) == (1200, synthetic.n_points)
    sample = opened.check_points()
    assert not opened.loaded and len(sample) == pytest.approx(CHECK_SAMPLE_POINTS, rel=0.05)
    rows = [np.ascontiguousarray(a).view([("", np.float32)] * 3).ravel() for a in (sample, synthetic.points)]
    assert np.isin(rows[0], rows[1]).all()  # every sampled point is a point of the file
    for (lo, hi), (true_lo, true_hi) in zip(facts.bounds, synthetic.bounds, strict=True):
        assert true_lo <= lo < hi <= true_hi and (hi - lo) > 0.8 * (true_hi - true_lo)
    deflated = write_trx(tmp_path, "big_z.trx", lines, zipfile.ZIP_DEFLATED)
    compressed = TractogramFile.from_path(deflated)
    assert compressed.header_points == synthetic.n_points and not compressed.reads_sample


def test_bad_trx_headers_are_one_line(tmp_path):
    pytest.importorskip("trx")
    good = write_trx(tmp_path, "a.trx", lines_with(5))
    cases = {"garbage.trx": b"PK\x03\x04" + os.urandom(64), "empty.trx": b""}
    no_count = tmp_path / "no_count.trx"
    with zipfile.ZipFile(good) as src, zipfile.ZipFile(no_count, "w") as dst:
        for info in src.infolist():
            data = src.read(info)
            dst.writestr(info, b'{"NB_VERTICES": 3}' if info.filename == "header.json" else data)
    for name, blob in cases.items():
        (tmp_path / name).write_bytes(blob)
    for name in [*cases, "no_count.trx"]:
        with pytest.raises(DataError) as info:
            TractogramFile.from_path(tmp_path / name)
        message = str(info.value)
        assert "cannot read as TRX" in message and "\n" not in message, message


def test_trx_with_a_nan_point_is_one_line(tmp_path):
    """The reader's finiteness scan is the only one (the Tractogram is told the points are
    checked): a NaN in a .trx is still refused, naming the file, in one line."""
    pytest.importorskip("trx")
    path = write_trx(tmp_path, "nan.trx", [np.array([[0, 0, 0], [np.nan, 1, 2], [1, 1, 1]], np.float32)])
    with pytest.raises(DataError) as info:
        TractogramFile.from_path(path).tractogram  # noqa: B018
    message = str(info.value)
    assert message.startswith(f"{path}: ") and "1 points are not finite" in message and "\n" not in message
