"""The anatomy's framing points kept on disk: a second launch frames exactly as the first
without building label masks, a changed file is not served, a damaged entry is made again."""

from __future__ import annotations

import os

import nibabel as nib
import numpy as np

from touchframe.cache_dir import cache_dir
from touchframe.data import shown
from touchframe.data.from_toml import load_scene


def _scene(tmp_path, radius: float):
    g = np.mgrid[:20, :20, :20] - 9.5
    mask = (np.sqrt((g ** 2).sum(axis=0)) < radius).astype(np.uint8)
    nib.save(nib.Nifti1Image(mask, np.diag([2.0, 2.0, 2.0, 1.0])), tmp_path / "ball.nii.gz")
    toml = tmp_path / "scene.toml"
    toml.write_text('[scene]\nname = "ball"\nview = "oblique"\n\n'
                    '[[context]]\nname = "ball"\nfile = "ball.nii.gz"\nlabel = 1\n')
    return str(toml)


def test_a_second_launch_frames_from_the_stored_points(tmp_path):
    first = load_scene(_scene(tmp_path, 6.0))
    cold = shown.shown_points(first)
    assert len(first.caches.label_masks) == 1  # made once, for the points
    again = load_scene(str(tmp_path / "scene.toml"))
    assert np.array_equal(shown.shown_points(again), cold)
    assert np.array_equal(again.bounds(), first.bounds())
    assert not len(again.caches.label_masks)  # served from disk: no mask built


def test_a_changed_file_is_made_again_and_a_damaged_entry_replaced(tmp_path):
    small = shown.shown_box(load_scene(_scene(tmp_path, 4.0)))
    path = tmp_path / "ball.nii.gz"
    _scene(tmp_path, 8.0)
    os.utime(path, ns=(1, 1))  # another size and mtime: another key
    big = load_scene(str(tmp_path / "scene.toml"))
    assert (shown.shown_box(big)[:, 1] - shown.shown_box(big)[:, 0] > small[:, 1] - small[:, 0]).all()
    entry = cache_dir("meshes") / f"{shown._anatomy_key(big)}.shown.npy"
    expected = shown.shown_points(big)
    entry.write_bytes(b"not an array")
    fresh = load_scene(str(tmp_path / "scene.toml"))
    assert np.array_equal(shown.shown_points(fresh), expected)
    assert np.array_equal(np.load(entry), shown._anatomy(fresh))  # replaced by a whole one
