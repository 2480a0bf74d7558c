"""NIfTI volumes: world coordinates by value, laziness, and every bad file as one line."""

from __future__ import annotations

import gzip
import io
import math

import nibabel as nib
import numpy as np
import pytest

from touchframe.data.errors import DataError
from touchframe.data.volumes import Volume


def _oblique_affine() -> np.ndarray:
    """2 × 2.5 × 3 mm voxels, rotated 30° about z, shifted: an oblique acquisition."""
    c, s = math.cos(math.radians(30)), math.sin(math.radians(30))
    rotation = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])
    affine = np.eye(4)
    affine[:3, :3] = rotation @ np.diag([2.0, 2.5, 3.0])
    affine[:3, 3] = [-90.0, -120.0, -60.0]
    return affine


def _data(shape=(6, 7, 8)) -> np.ndarray:
    return np.arange(math.prod(shape), dtype=np.float32).reshape(shape)


@pytest.mark.parametrize("klass", [nib.Nifti1Image, nib.Nifti2Image])
@pytest.mark.parametrize("suffix", [".nii", ".nii.gz"])
def test_oblique_world_coordinates_by_value(tmp_path, klass, suffix):
    path = tmp_path / f"vol{suffix}"
    nib.save(klass(_data(), _oblique_affine()), path)
    volume = Volume.from_path(path)
    assert volume.format == ("NIfTI-2" if klass is nib.Nifti2Image else "NIfTI-1")
    assert volume.shape == (6, 7, 8)
    assert volume.voxel_sizes == pytest.approx((2.0, 2.5, 3.0))
    assert volume.is_oblique and volume.obliquity_deg == pytest.approx(30.0, abs=1e-3)
    # voxel (1, 0, 0) is 2 mm along the rotated x axis: (2 cos30, 2 sin30, 0) from the origin
    world = volume.voxel_to_world(np.array([[1, 0, 0], [0, 0, 2]]))
    assert world[0] == pytest.approx([-90 + 2 * math.cos(math.radians(30)), -120 + 1.0, -60])
    assert world[1] == pytest.approx([-90, -120, -54])
    assert volume.world_to_voxel(world) == pytest.approx(np.array([[1, 0, 0], [0, 0, 2]]))
    assert volume.value_range() == (0.0, float(6 * 7 * 8 - 1))
    assert volume.warnings == []


def test_sform_wins_over_qform_as_nibabel_chooses(tmp_path):
    image = nib.Nifti1Image(_data(), np.diag([1.0, 1.0, 1.0, 1.0]))
    sform = np.diag([-2.0, 2.0, 2.0, 1.0])
    sform[:3, 3] = [100, -100, -50]
    image.set_sform(sform, code=2)
    image.set_qform(np.eye(4), code=1)
    nib.save(image, tmp_path / "s.nii")
    volume = Volume.from_path(tmp_path / "s.nii")
    assert volume.affine == pytest.approx(sform)
    assert volume.axcodes == "LAS" and not volume.is_oblique
    (xlo, xhi), _, _ = volume.world_bounds()
    assert (xlo, xhi) == pytest.approx((100 - 2 * 5.5, 101.0))


def test_voxels_are_read_only_when_asked(tmp_path, monkeypatch):
    nib.save(nib.Nifti1Image(_data(), np.eye(4)), tmp_path / "v.nii.gz")
    volume = Volume.from_path(tmp_path / "v.nii.gz")
    assert "data" not in volume.__dict__  # header only so far
    assert isinstance(volume.image.dataobj, nib.arrayproxy.ArrayProxy)
    assert volume.data.shape == (6, 7, 8) and "data" in volume.__dict__
    assert not volume.data.flags.writeable


def test_from_stream_plain_and_gzip():
    image = nib.Nifti2Image(_data(), np.eye(4))
    raw = image.to_bytes()
    for blob in (raw, gzip.compress(raw)):
        volume = Volume.from_stream(io.BytesIO(blob), "mem")
        assert volume.format == "NIfTI-2" and volume.value_range()[1] == 335.0


def test_nan_and_inf_are_background_with_one_warning(tmp_path):
    data = _data()
    data[0, 0, 0], data[1, 2, 3] = np.nan, np.inf
    nib.save(nib.Nifti1Image(data, np.eye(4)), tmp_path / "nan.nii.gz")
    volume = Volume.from_path(tmp_path / "nan.nii.gz")
    assert volume.data[0, 0, 0] == 0 and volume.data[1, 2, 3] == 0
    assert volume.warnings == [f"{tmp_path / 'nan.nii.gz'}: warning: 2 voxels are NaN/inf; "
                               "treated as background (0)"]


def test_trailing_singleton_dims_are_3d(tmp_path):
    nib.save(nib.Nifti1Image(_data().reshape(6, 7, 8, 1), np.eye(4)), tmp_path / "t.nii")
    assert Volume.from_path(tmp_path / "t.nii").data.shape == (6, 7, 8)


def _bad_files(tmp_path):
    nib.save(nib.Nifti1Image(_data(), np.eye(4)), tmp_path / "ok.nii")
    plain = (tmp_path / "ok.nii").read_bytes()
    noisy = nib.Nifti1Image(np.random.default_rng(0).random((20, 20, 20)).astype(np.float32), np.eye(4))
    gz = gzip.compress(noisy.to_bytes())  # incompressible: half the file still holds the header
    corrupt = bytearray(gz)
    corrupt[200:240] = b"x" * 40
    nib.save(nib.Nifti1Image(np.zeros((4, 4, 4, 3), np.float32), np.eye(4)), tmp_path / "four.nii.gz")
    nan_affine = bytearray(plain)  # srow_x[0] (offset 280) = NaN: no place in world space
    nan_affine[280:284] = np.float32(np.nan).tobytes()
    (tmp_path / "nan_affine.nii").write_bytes(bytes(nan_affine))
    cases = {
        "missing.nii": (None, "no such file"),
        "trunc.nii.gz": (gz[: len(gz) // 2], "ends too early"),
        "trunc.nii": (plain[:1000], "header sizes do not match the data"),
        "short.nii.gz": (gzip.compress(plain[:1000]), "header sizes do not match the data"),
        "corrupt.nii.gz": (bytes(corrupt), "corrupt gzip"),
        "garbage.nii": (b"not a nifti" * 50, "no valid NIfTI-1/2 header"),
        "garbage.nii.gz": (gzip.compress(b"not a nifti" * 50), "no valid NIfTI-1/2 header"),
        "header_only.nii.gz": (gzip.compress(plain[:200]), "no valid NIfTI-1/2 header"),
        "four.nii.gz": (..., "4-D volume (4x4x4x3) where a 3-D one is needed"),
        "nan_affine.nii": (..., "not finite or is singular"),
    }
    for name, (blob, _) in cases.items():
        if isinstance(blob, bytes):
            (tmp_path / name).write_bytes(blob)
    return cases


def test_every_bad_file_is_one_line_with_the_path(tmp_path):
    for name, (_, expected) in _bad_files(tmp_path).items():
        path = tmp_path / name
        with pytest.raises(DataError) as info:
            Volume.from_path(path).data  # noqa: B018 - reading the voxels is the point
        message = str(info.value)
        assert message.startswith(f"{path}: "), message
        assert expected in message, message
        assert "\n" not in message


def test_mgz_is_read_with_its_vox2ras(tmp_path):
    """FreeSurfer's MGH/MGZ (issue 13: it was refused although nibabel reads it)."""
    affine = np.array([[-1.0, 0, 0, 90], [0, 0, 1, -120], [0, -1, 0, 110], [0, 0, 0, 1]])
    for suffix in (".mgz", ".mgh"):
        nib.save(nib.MGHImage(_data(), affine), tmp_path / f"v{suffix}")
        volume = Volume.from_path(tmp_path / f"v{suffix}")
        want = nib.load(tmp_path / f"v{suffix}")
        assert volume.format == suffix[1:].upper() and volume.shape == (6, 7, 8)
        assert np.array_equal(volume.affine, want.affine) and volume.axcodes == "LIA"  # FreeSurfer conformed
        assert np.array_equal(volume.data, np.asarray(want.dataobj, np.float32))


def test_not_a_volume_format_is_refused(tmp_path):
    """A file nibabel reads, but not as a volume (a GIfTI surface), is one line."""
    nib.save(nib.GiftiImage(), tmp_path / "s.gii")
    with pytest.raises(DataError, match="not a NIfTI-1/2 or MGH/MGZ volume"):
        Volume.from_path(tmp_path / "s.gii")
