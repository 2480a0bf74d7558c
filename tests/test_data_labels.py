"""Labels by name (FreeSurfer's numbering) and the automatic iso-value (Otsu), on real files."""

from __future__ import annotations

import nibabel as nib
import numpy as np
import pytest
from data_files import NIBABEL_DATA
from skimage.filters import threshold_otsu

from touchframe.data import freesurfer_lut as lut
from touchframe.data.errors import DataError
from touchframe.data.from_toml import load_scene, sample_path
from touchframe.data.iso import otsu_threshold


def test_names_resolve_to_freesurfer_numbers():
    assert lut.resolve("Left-Lateral-Ventricle") == (4,)
    assert lut.resolve("right-lateral-ventricle") == (43,)  # case does not matter
    assert lut.resolve("Left-Thalamus-Proper") == lut.resolve("Left-Thalamus") == (10,)  # FS 6 and 7
    assert lut.resolve("ctx-lh-precentral") == (1024,) and lut.resolve("ctx-rh-insula") == (2035,)
    assert lut.resolve("Brain-Stem") == (16,) and lut.resolve("CC_Anterior") == (255,)
    cortex = lut.resolve("cortex")
    assert cortex[:2] == (3, 42) and set(range(1000, 3000)) <= set(cortex) and len(cortex) == 2002
    assert lut.resolve("lateral-ventricles") == (4, 5, 43, 44)
    assert lut.name_of(2024) == "ctx-rh-precentral" and lut.name_of(17) == "Left-Hippocampus"
    assert lut.group_of(lut.GROUPS["brain"]) == "brain" and lut.group_of((4,)) is None


def test_unknown_name_suggests_the_spelling():
    with pytest.raises(lut.UnknownLabel, match=r"did you mean 'Left-Lateral-Ventricle'"):
        lut.resolve("Left-Lateral-Ventrikel")


def test_freesurfer_segmentation_is_told_from_a_t1_and_a_mask():
    assert lut.looks_like_freesurfer({0, 2, 3, 4, 41, 42, 43, 17, 53})
    assert lut.looks_like_freesurfer({0, 2, 41, *range(1001, 1036), *range(2001, 2036)})  # aparc+aseg
    assert not lut.looks_like_freesurfer(set(range(256)))  # every value of a uint8 T1
    assert not lut.looks_like_freesurfer({0, 1})


def test_scene_labels_by_name(tmp_path):
    data = np.zeros((8, 8, 8), np.int32)
    data[1:3, 1:3, 1:3], data[5:7, 5:7, 5:7] = 4, 43
    nib.save(nib.MGHImage(data, np.eye(4)), tmp_path / "aseg.mgz")
    (tmp_path / "s.toml").write_text(
        '[[context]]\nname = "brain"\nfile = "aseg.mgz"\nlabel = "brain"\n\n'
        '[[object]]\nname = "ventricles"\nfile = "aseg.mgz"\nlabel = ["Left-Lateral-Ventricle", 43]\n\n'
        '[gray_matter]\nfile = "aseg.mgz"\nlabel = "cortex"\n')
    scene = load_scene(tmp_path / "s.toml")
    assert scene.objects[0].labels == (4, 43)
    assert scene.contexts[0].label == lut.GROUPS["brain"]
    assert scene.gray_matter is not None and scene.gray_matter.labels == lut.GROUPS["cortex"]
    (tmp_path / "bad.toml").write_text('[[object]]\nname = "v"\nfile = "aseg.mgz"\n'
                                       'label = "Left-Ventricle"\n')
    with pytest.raises(DataError, match=r"bad.toml: object\[1\].label: unknown label name 'Left-Ventricle'"):
        load_scene(tmp_path / "bad.toml")


@pytest.mark.parametrize("path", [sample_path().parent / "mni_icbm152_t1_tal_nlin_sym_09a.nii.gz",
                                  NIBABEL_DATA / "anatomical.nii"])
def test_otsu_matches_scikit_image_on_real_t1s(path):
    data = np.asarray(nib.load(path).dataobj, np.float64)
    assert otsu_threshold(data) == pytest.approx(threshold_otsu(data), rel=1e-9)


def test_otsu_on_the_sample_t1_finds_the_brain():
    """Measured: Otsu's iso on the sample's T1 (89.2) encloses the sample's brain mask as well as
    the hand-picked 100 of sample.toml (Dice 0.965 against 0.972, filled)."""
    from scipy import ndimage

    folder = sample_path().parent
    t1 = np.asarray(nib.load(folder / "mni_icbm152_t1_tal_nlin_sym_09a.nii.gz").dataobj, np.float64)
    mask = np.asarray(nib.load(folder / "brain_mask.nii.gz").dataobj) > 0
    iso = otsu_threshold(t1)
    assert 85 < iso < 95
    inside = ndimage.binary_fill_holes(t1 > iso)
    dice = 2 * np.count_nonzero(inside & mask) / (np.count_nonzero(inside) + np.count_nonzero(mask))
    assert dice > 0.96


def test_otsu_edge_cases():
    assert otsu_threshold(np.full((3, 3, 3), 7.0)) == 7.0
    assert otsu_threshold(np.array([np.nan, np.inf])) == 0.0
    two = np.r_[np.zeros(1000), np.full(1000, 30000.0)]  # a T1 scaled 0..30000
    assert 0 < otsu_threshold(two) < 30000


def test_a_scene_iso_that_draws_a_box_is_a_warning(tmp_path, cli):
    """The issue's report: a T1 scaled 0..30000 with iso = 150 renders a box. scene check says
    so (naming Otsu's value); leaving iso out uses Otsu's threshold."""
    data = np.asarray(nib.load(NIBABEL_DATA / "anatomical.nii").dataobj, np.float32)
    scaled = (data - data.min()) / (data.max() - data.min()) * 30000
    nib.save(nib.Nifti1Image(scaled, np.eye(4)), tmp_path / "t1.nii.gz")
    (tmp_path / "box.toml").write_text('[[context]]\nname = "t1"\nfile = "t1.nii.gz"\niso = 150\n')
    result = cli("scene", "check", str(tmp_path / "box.toml"))
    assert result.returncode == 0, result.stderr
    line = next(x for x in result.stdout.splitlines() if "warning:" in x)
    assert "context t1: iso 150 lies below" in line and "the surface is the volume's box" in line
    assert f"Otsu's threshold would be {otsu_threshold(scaled):.4g}" in line
    (tmp_path / "auto.toml").write_text('[[context]]\nname = "t1"\nfile = "t1.nii.gz"\n')
    auto = cli("scene", "check", str(tmp_path / "auto.toml"))
    assert "warnings: 0" in auto.stdout and "(Otsu's threshold of its histogram)" in auto.stdout
