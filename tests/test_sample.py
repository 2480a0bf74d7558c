"""The embedded sample: real MNI anatomy and DIPY bundles, small, licensed, fibers in the brain."""

from __future__ import annotations

import numpy as np

from touchframe.data.from_toml import load_scene, sample_path

SAMPLE_DIR = sample_path().parent
LIMIT_BYTES = 10 * 1024 * 1024


def test_sample_is_small_and_licensed():
    total = sum(p.stat().st_size for p in SAMPLE_DIR.iterdir() if p.is_file())
    assert total <= LIMIT_BYTES, f"sample is {total / 1e6:.1f} MB"
    mni = (SAMPLE_DIR / "LICENSE-MNI.txt").read_text()
    assert "Louis Collins, McConnell Brain Imaging Centre" in mni and "Permission to use, copy" in mni
    assert "dipy developers" in (SAMPLE_DIR / "LICENSE-DIPY.txt").read_text()
    assert (SAMPLE_DIR / "ATTRIBUTION.md").exists()


def test_sample_scene_loads_lazily():
    scene = load_scene("sample")
    assert scene.name == "sample"
    assert [c.name for c in scene.contexts] == ["brain", "t1"]
    assert scene.objects[0].name == "ventricles" and scene.objects[0].labels == (1, 2)
    assert scene.objects[0].hatching != scene.contexts[0].hatching  # its own style
    assert len(scene.tractograms) == 3 and scene.caches.empty
    bounds = scene.bounds(include_tractograms=False)
    # framed (view = "oblique"): bounded by what it shows, as a scene of files is, not by the grids
    assert bounds.ranges == ((-73.0, 73.0), (-109.0, 75.0), (-73.0, 85.0))


def test_sample_fibers_lie_in_the_brain_mask():
    scene = load_scene("sample")
    mask_volume = scene.volume(scene.contexts[0].path)
    assert mask_volume.shape == (197, 233, 189) and str(mask_volume.dtype) == "uint8"
    mask = mask_volume.data > 0.5
    inside = total = 0
    for spec in scene.tractograms:
        tractogram = scene.tractogram_file(spec.path).tractogram
        assert tractogram.n_streamlines == 250
        ijk = np.rint(mask_volume.world_to_voxel(tractogram.points)).astype(int)
        ok = np.all((ijk >= 0) & (ijk < mask.shape), axis=1)
        inside += int(mask[tuple(ijk[ok].T)].sum())
        total += tractogram.n_points
    share = inside / total
    print(f"sample: {100 * share:.1f} % of {total} fiber points inside the brain mask")
    assert share > 0.95


def test_sample_ventricles_are_two_labels_near_the_centre():
    scene = load_scene("sample")
    labels = scene.volume(scene.objects[0].path)
    data = labels.data
    for value, side in ((1, -1), (2, 1)):
        ijk = np.argwhere(data == value)
        assert 3000 < len(ijk) < 30000
        centre = labels.voxel_to_world(ijk).mean(axis=0)
        assert np.sign(centre[0]) == side and abs(centre[1]) < 40 and 0 < centre[2] < 30


def test_scene_check_sample_cli(cli):
    result = cli("scene", "check", "sample")
    assert result.returncode == 0, result.stderr
    out = result.stdout
    assert out.count("dims 197x233x189") == 5
    assert "tractogram arcuate_left: af_l.trk  TRK  250 streamlines  5000 points" in out
    assert "total: 5 volumes, 3 tractograms, 750 streamlines" in out
    assert "scene bounds x -73..73  y -109..75  z -73..86.5 mm" in out  # what it shows, fibers too
    assert "warnings: 0" in out
