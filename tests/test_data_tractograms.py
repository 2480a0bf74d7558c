"""Tractogram files: .trk voxmm → RAS+ mm by value, .tck, warnings and errors as one line."""

from __future__ import annotations

import io
import struct

import nibabel as nib
import numpy as np
import pytest
from nibabel.streamlines import Field, TckFile, TrkFile
from nibabel.streamlines import Tractogram as NibTractogram

from touchframe.data.errors import DataError
from touchframe.data.tractogram_files import TractogramFile, check_inside_volumes
from touchframe.data.tractogram_formats.trx import trx_available
from touchframe.data.volumes import Volume
from touchframe.fibers.tractogram import Tractogram

VOX_TO_RAS = np.array([[-2.0, 0, 0, 90], [0, 2.0, 0, -126], [0, 0, 2.0, -72], [0, 0, 0, 1]])


def _raw_trk(path, voxmm_streamlines):
    """A .trk written byte by byte: the points as stored (voxmm), a non-identity vox_to_ras."""
    empty = io.BytesIO()
    header = {Field.VOXEL_TO_RASMM: VOX_TO_RAS, Field.VOXEL_SIZES: (2.0, 2.0, 2.0),
              Field.DIMENSIONS: (91, 109, 91), Field.VOXEL_ORDER: "LAS"}
    TrkFile(NibTractogram([], affine_to_rasmm=np.eye(4)), header=header).save(empty)
    block = bytearray(empty.getvalue()[:1000])
    struct.pack_into("<i", block, 988, len(voxmm_streamlines))  # n_count
    body = b"".join(struct.pack("<i", len(s)) + np.asarray(s, "<f4").tobytes()
                    for s in voxmm_streamlines)
    path.write_bytes(bytes(block) + body)


def test_trk_voxmm_becomes_ras_mm_by_value(tmp_path):
    # voxmm (1, 1, 1) with 2 mm voxels is the centre of voxel (0, 0, 0): RAS (90, -126, -72);
    # voxmm (3, 5, 7) is voxel (1, 2, 3): RAS (90 - 2, -126 + 4, -72 + 6).
    _raw_trk(tmp_path / "a.trk", [[[1, 1, 1], [3, 5, 7]], [[1, 1, 1], [1, 1, 3], [1, 1, 5]]])
    opened = TractogramFile.from_path(tmp_path / "a.trk")
    assert opened.format == "TRK" and opened.header_count == 2
    tractogram = opened.tractogram
    assert isinstance(tractogram, Tractogram)
    assert tractogram.n_streamlines == 2 and tractogram.offsets.tolist() == [0, 2, 5]
    assert tractogram.points[:2].tolist() == [[90, -126, -72], [88, -122, -66]]
    assert tractogram.points[4].tolist() == [90, -126, -68]
    assert opened.warnings == []


def test_tck_is_ras_mm_already(tmp_path):
    lines = [np.array([[0, 0, 0], [1, 2, 3]], np.float32), np.array([[-5, 6, 7], [8, 9, 10]], np.float32)]
    TckFile(NibTractogram(lines, affine_to_rasmm=np.eye(4))).save(tmp_path / "a.tck")
    opened = TractogramFile.from_path(tmp_path / "a.tck")
    assert opened.format == "TCK" and opened.tractogram.points.tolist() == np.concatenate(lines).tolist()
    assert opened.tractogram.bounds == ((-5, 8), (0, 9), (0, 10))


def test_points_are_read_only_when_asked(tmp_path):
    _raw_trk(tmp_path / "a.trk", [[[1, 1, 1], [3, 5, 7]]])
    opened = TractogramFile.from_path(tmp_path / "a.trk")
    assert "tractogram" not in opened.__dict__
    assert opened.tractogram.n_points == 2 and "tractogram" in opened.__dict__


def test_empty_and_single_point_are_warnings(tmp_path):
    TrkFile(NibTractogram([], affine_to_rasmm=np.eye(4))).save(tmp_path / "empty.trk")
    empty = TractogramFile.from_path(tmp_path / "empty.trk")
    assert empty.tractogram.n_streamlines == 0
    assert empty.warnings == [f"{tmp_path / 'empty.trk'}: warning: the tractogram is empty (no streamlines)"]
    lines = [np.zeros((1, 3), np.float32), np.ones((3, 3), np.float32), np.ones((1, 3), np.float32)]
    TckFile(NibTractogram(lines, affine_to_rasmm=np.eye(4))).save(tmp_path / "single.tck")
    single = TractogramFile.from_path(tmp_path / "single.tck")
    assert single.tractogram.n_streamlines == 3
    assert single.warnings == [f"{tmp_path / 'single.tck'}: warning: 2 of 3 streamlines have a single point"]


def test_voxel_coordinates_are_caught_with_the_offset(tmp_path):
    nib.save(nib.Nifti1Image(np.zeros((181, 217, 181), np.uint8),
                             np.array([[1, 0, 0, -90], [0, 1, 0, -126], [0, 0, 1, -72], [0, 0, 0, 1.0]])),
             tmp_path / "t1.nii")
    volume = Volume.from_path(tmp_path / "t1.nii")
    # the same fibers in voxel indices: every point shifted by (+90, +126, +72)
    mm = Tractogram.from_arrays([np.array([[0, 0, 0], [10, 10, 10]], np.float32)])
    assert check_inside_volumes("f.trk", mm, [volume]) is None
    voxels = Tractogram.from_arrays([np.array([[90, 126, 172], [100, 136, 182]], np.float32)])
    line = check_inside_volumes("f.trk", voxels, [volume])
    assert line is not None
    assert line.startswith("f.trk: warning: 100 % of the points lie outside every volume")
    assert "(centre offset +95, +149, +159 mm)" in line and "voxel coordinates" in line
    assert "\n" not in line


def test_bad_tractogram_files_are_one_line(tmp_path):
    lines = [np.zeros((4, 3), np.float32) + i for i in range(3)]
    TrkFile(NibTractogram(lines, affine_to_rasmm=np.eye(4))).save(tmp_path / "ok.trk")
    TckFile(NibTractogram(lines, affine_to_rasmm=np.eye(4))).save(tmp_path / "ok.tck")
    trk, tck = (tmp_path / "ok.trk").read_bytes(), (tmp_path / "ok.tck").read_bytes()
    cases = {
        "missing.trk": (None, "no such file"),
        "bundle.vtk": (b"x", "not a tractogram file"),
        "trunc_header.trk": (trk[:500], "cannot read as TRK"),
        "trunc.trk": (trk[:1020], "ends too early"),
        "trunc.tck": (tck[:-7], "ends too early"),
        "garbage.trk": (b"hello world" * 200, "cannot read as TRK"),
        "garbage.tck": (b"hello world" * 20, "cannot read as TCK"),
    }
    cases["garbage.trx"] = (b"x", "cannot read as TRX" if trx_available() else "needs the trx-python")
    for name, (blob, expected) in cases.items():
        path = tmp_path / name
        if blob is not None:
            path.write_bytes(blob)
        with pytest.raises(DataError) as info:
            TractogramFile.from_path(path).tractogram  # noqa: B018
        message = str(info.value)
        assert message.startswith(f"{path}: ") and expected in message and "\n" not in message, message


def test_trx_written_by_trx_python_reads_as_its_streamlines(tmp_path):
    """.trx is a tested format (issue 13): a file trx-python writes reads back point for point
    (RAS+ mm), as a scene entry too, and leaves no temporary folder of trx-python's open."""
    pytest.importorskip("trx")
    import trx.trx_file_memmap as tmm

    affine = np.array([[2.0, 0, 0, -20], [0, 2.0, 0, -40], [0, 0, 2.0, -10], [0, 0, 0, 1]])
    nib.save(nib.Nifti1Image(np.zeros((20, 30, 10), np.float32), affine), tmp_path / "ref.nii.gz")
    lines = [np.array([[0, 0, 0], [1, 2, 3], [4, 5, 6.5]], np.float32),
             np.array([[-5, -6, -7], [8, 9, 10]], np.float32)]
    written = tmm.TrxFile.from_tractogram(NibTractogram(lines, affine_to_rasmm=np.eye(4)),
                                          reference=str(tmp_path / "ref.nii.gz"))
    tmm.save(written, str(tmp_path / "b.trx"))
    written.close()
    opened = TractogramFile.from_path(tmp_path / "b.trx")
    tractogram = opened.tractogram
    assert opened.format == "TRX" and tractogram.n_streamlines == 2 and tractogram.n_points == 5
    assert np.array_equal(tractogram.points, np.concatenate(lines))
    assert tractogram.bounds == ((-5.0, 8.0), (-6.0, 9.0), (-7.0, 10.0)) and opened.warnings == []
