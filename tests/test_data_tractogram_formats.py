"""The tractogram format registry: a format is found by suffix, then by its magic bytes; an
unknown file is one line; and a new format is one class in ``FORMATS``, which everything that
tells tractogram files apart (the facade, the command line's data files, its help) picks up."""

from __future__ import annotations

import argparse
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import numpy as np
import pytest
from conftest import ROOT
from data_files import bundle, write_fibers

from touchframe.data import tractogram_files, tractogram_formats
from touchframe.data.errors import DataError
from touchframe.data.from_files import kind_of, scene_from_files
from touchframe.data.scene_args import add_scene_arguments
from touchframe.data.tractogram_files import TractogramFile
from touchframe.data.tractogram_formats.base import Packed, TractogramFormat, packed_starts
from touchframe.data.tractogram_formats.tck import TckFormat
from touchframe.data.tractogram_formats.trk import TrkFormat
from touchframe.data.tractogram_formats.trx import TrxFormat, trx_available


class FibFormat(TractogramFormat):
    """A made-up format: ``FIB1``, the streamline count (int64), the lengths (int64), the points
    (float32 RAS+ mm): what a real format module would add, and nothing else."""

    name = "FIB"
    suffixes = (".fib",)
    magic = b"FIB1"

    def read_header(self) -> dict:
        with self.reading():
            raw = self.path.read_bytes()
            if not raw.startswith(self.magic):
                raise self.error("no 'FIB1' magic")
            count = int(np.frombuffer(raw, "<i8", 1, 4)[0])
            lengths = np.frombuffer(raw, "<i8", count, 12).astype(np.int64)
        return {"count": count, "lengths": lengths, "offset": 12 + 8 * count}

    def header_points(self, count: int) -> int | None:
        return int(self.header["lengths"].sum())

    def _points(self) -> np.ndarray:
        with self.reading():
            return np.fromfile(self.path, "<f4", offset=self.header["offset"]).reshape(-1, 3)

    def sample(self, n_points: int, blocks: int) -> np.ndarray:
        return self._points()[:n_points]

    def read(self, progress) -> Packed:
        lengths = self.header["lengths"]
        return self._points(), packed_starts(lengths), lengths


def write_fib(path: Path, lines: list[np.ndarray]) -> Path:
    lengths = np.array([len(line) for line in lines], "<i8")
    path.write_bytes(b"FIB1" + np.int64(len(lines)).astype("<i8").tobytes() + lengths.tobytes()
                     + np.concatenate(lines).astype("<f4").tobytes())
    return path


@pytest.fixture
def with_fib(monkeypatch):
    """The registry with the made-up format added: the one line a new format module adds."""
    monkeypatch.setattr(tractogram_formats, "FORMATS", [*tractogram_formats.FORMATS, FibFormat])


def test_a_new_format_is_one_class_in_the_registry(tmp_path, with_fib, monkeypatch):
    lines = bundle(n=5)
    path = write_fib(tmp_path / "af.fib", lines)
    assert tractogram_formats.suffixes() == (".trk", ".tck", ".trx", ".fib")
    assert tractogram_formats.format_of(path) is FibFormat and kind_of(path) == "tractogram"

    spec = scene_from_files([str(path)])  # the data files of a command line
    assert [(t.name, t.path) for t in spec.tractograms] == [("af", path.resolve())]
    opened = spec.tractogram_file(spec.tractograms[0].path)
    assert opened.format == "FIB" and repr(opened).endswith("FIB)")
    assert np.array_equal(opened.tractogram.points, np.concatenate(lines).astype(np.float32))
    assert opened.tractogram.n_streamlines == 5 and opened.warnings == []

    monkeypatch.setattr(tractogram_files, "CHECK_SAMPLE_POINTS", 10)  # a "big" file: header and sample
    big = TractogramFile(path)
    facts = big.facts()
    assert (facts.n_streamlines, facts.n_points, facts.exact) == (5, 100, False) and not big.loaded
    assert len(big.check_points()) == 10

    parser = argparse.ArgumentParser()
    add_scene_arguments(parser)
    assert "tractograms (.trk, .tck, .trx, .fib)" in " ".join(parser.format_help().split())

    unnamed = tmp_path / "tracts"  # no suffix: its magic says what it is
    shutil.copy(path, unnamed)
    assert kind_of(unnamed) == "tractogram" and TractogramFile(unnamed).format == "FIB"

    (tmp_path / "bad.fib").write_bytes(b"FIB1\x05")
    with pytest.raises(DataError, match=r"bad\.fib: cannot read as FIB: buffer is smaller"):
        TractogramFile(tmp_path / "bad.fib")
    (tmp_path / "wrong.fib").write_bytes(b"nothing")
    with pytest.raises(DataError) as info:  # the format's own wording, once
        TractogramFile(tmp_path / "wrong.fib")
    assert str(info.value) == f"{tmp_path / 'wrong.fib'}: cannot read as FIB: no 'FIB1' magic"


def test_a_suffix_two_formats_claim_goes_by_content(tmp_path, monkeypatch):
    class OtherFib(FibFormat):
        name = "FIB0"
        magic = b"FIB0"

    monkeypatch.setattr(tractogram_formats, "FORMATS", [OtherFib, FibFormat])
    path = write_fib(tmp_path / "af.fib", bundle(n=2))
    assert tractogram_formats.format_of(path) is FibFormat
    assert tractogram_formats.format_of(tmp_path / "missing.fib") is OtherFib  # unreadable: the first


def test_each_format_is_found_by_its_magic_without_a_suffix(tmp_path):
    lines = bundle(n=4)
    written = [write_fibers(tmp_path / "a.trk", lines), write_fibers(tmp_path / "a.tck", lines)]
    formats = [TrkFormat, TckFormat]
    if trx_available():
        from test_data_trk_trx_scale import write_trx

        written.append(write_trx(tmp_path, "a.trx", [line.astype(np.float32) for line in lines]))
        formats.append(TrxFormat)
    for path, expected in zip(written, formats, strict=True):
        unnamed = tmp_path / f"tracts_{expected.name.lower()}"
        shutil.copy(path, unnamed)
        assert tractogram_formats.by_suffix(unnamed) is None
        assert tractogram_formats.format_of(unnamed) is expected and kind_of(unnamed) == "tractogram"
        opened, named = TractogramFile(unnamed), TractogramFile(path)
        assert opened.format == expected.name
        assert np.array_equal(opened.tractogram.points, named.tractogram.points)
        assert np.array_equal(opened.tractogram.offsets, named.tractogram.offsets)


def test_an_unknown_file_is_one_line_naming_the_suffixes(tmp_path):
    with pytest.raises(DataError) as info:
        tractogram_formats.format_of(tmp_path / "bundle.vtk")  # need not exist: the suffix says
    assert str(info.value) == (f"{tmp_path / 'bundle.vtk'}: not a tractogram file (.trk, .tck or .trx "
                               "expected, got '.vtk')")
    notes = tmp_path / "notes"
    notes.write_text("TRAC is not TRACK\n")
    with pytest.raises(DataError, match="expected, got 'no extension'"):
        TractogramFile(notes)
    with pytest.raises(DataError, match=r"a tractogram \(\.trk, \.tck, \.trx\), a FreeSurfer"):
        kind_of(notes)
    archive = tmp_path / "archive"  # a zip, but no header.json: not a .trx
    with zipfile.ZipFile(archive, "w") as zf:
        zf.writestr("positions.3.float32", b"")
    assert tractogram_formats.by_content(archive) is None
    assert tractogram_formats.by_content(tmp_path) is None  # a folder: nothing to sniff


def test_building_the_parser_leaves_the_formats_unimported():
    """The help names the registry's suffixes, but only ``--help`` imports the registry (numpy,
    nibabel): every command line builds the parser first (the table's, and each scene-taking
    command's own flags)."""
    for words in ((), ("render",), ("explore",), ("batch",)):
        code = ("import sys; from touchframe.commands.main import build_parser; "
                f"build_parser({words!r}); "
                "print(sorted(m for m in ('numpy', 'nibabel', 'touchframe.data.tractogram_formats') "
                "if m in sys.modules))")
        out = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True,
                             check=True)
        assert out.stdout.strip() == "[]", (words, out.stderr)


def test_a_format_error_names_the_file_once(tmp_path):
    """The format's own line, raised while reading, is not wrapped in a second one."""
    path = tmp_path / "garbage.trk"
    path.write_bytes(b"hello world" * 200)
    with pytest.raises(DataError) as info:
        TractogramFile(path)
    assert str(info.value) == f"{path}: cannot read as TRK: no 'TRACK' magic number (not a TrackVis file?)"
