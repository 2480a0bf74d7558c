"""Label masks keyed by their source (touchframe.commands.scene_inputs, base.SourcedVolumeSurface,
renderers.voxel_cache): a cached start makes no voxels for its meshes and reads the smoothed
volume back exactly; a changed file misses both caches."""

from __future__ import annotations

import nibabel as nib
import numpy as np
import pytest
from render_rig import gl_context

from renderers import voxel_cache
from renderers.base import SourcedVolumeSurface
from renderers.isosurface import mesh_cache, release_cache
from renderers.isosurface.cpu import use_cpu
from renderers.surfaces import extract_surface
from touchframe.commands.scene_inputs import MASK_SMOOTH_VOXELS, cropped_mask, render_scene
from touchframe.data.from_toml import load_scene
from touchframe.data.shown import volume_mask
from touchframe.data.smooth import smooth_mask

gl = pytest.fixture(scope="module", name="gl")(gl_context)


@pytest.fixture(autouse=True)
def cache(tmp_path, monkeypatch):
    monkeypatch.setenv(mesh_cache.ENV, str(tmp_path / "cache"))
    return mesh_cache.cache_dir()


def _masks(scene) -> list[SourcedVolumeSurface]:
    return [s for s in scene.surfaces if isinstance(s, SourcedVolumeSurface)]


def test_a_cached_start_makes_no_voxels_for_its_meshes(gl):
    if not use_cpu(str(gl.ctx.info["GL_RENDERER"])):
        pytest.skip("the disk cache serves software rasterizers")
    first = render_scene(load_scene("sample"), stride=2)
    assert [s.name for s in _masks(first)] == ["brain", "ventricles"]
    assert not any(s.made for s in _masks(first))  # nothing is read before it is needed
    meshes = [extract_surface(gl, s).vertex_count for s in _masks(first)]
    assert all(s.made for s in _masks(first))  # an empty cache: extracted from the voxels
    release_cache(gl.ctx)  # a second launch: a new scene, nothing in memory
    spec = load_scene("sample")
    again = render_scene(spec, stride=2)
    assert [extract_surface(gl, s).vertex_count for s in _masks(again)] == meshes
    assert not any(s.made for s in _masks(again))
    assert not len(spec.caches.label_masks)  # no label mask was made
    brain = _masks(again)[0]  # the slice pass's volume: the smoothed mask, from the voxel cache
    made = brain.data
    assert not len(spec.caches.label_masks)
    path = brain_path(spec)
    mask, affine = cropped_mask(volume_mask(spec, path, (1,)), spec.volume(path).affine)
    assert np.array_equal(made, smooth_mask(mask, MASK_SMOOTH_VOXELS)) and made.dtype == np.float32
    assert np.array_equal(brain.affine, affine)
    release_cache(gl.ctx)


def brain_path(spec):
    return next(c.path for c in spec.contexts if c.name == "brain")


def _write_mask(path, radius: float) -> None:
    g = np.mgrid[:24, :24, :24] - 11.5
    mask = (np.sqrt((g ** 2).sum(axis=0)) < radius).astype(np.uint8)
    nib.save(nib.Nifti1Image(mask, np.diag([2.0, 2.0, 2.0, 1.0])), path)


def test_a_changed_file_misses_both_caches(gl, tmp_path):
    if not use_cpu(str(gl.ctx.info["GL_RENDERER"])):
        pytest.skip("the disk cache serves software rasterizers")
    _write_mask(tmp_path / "ball.nii.gz", 6.0)
    toml = tmp_path / "scene.toml"
    toml.write_text('[scene]\nname = "ball"\n\n[[context]]\nname = "ball"\nfile = "ball.nii.gz"\nlabel = 1\n')
    one = _masks(render_scene(load_scene(str(toml))))[0]
    small = extract_surface(gl, one).vertex_count
    release_cache(gl.ctx)
    _write_mask(tmp_path / "ball.nii.gz", 9.0)  # same name, same shape, other voxels
    two = _masks(render_scene(load_scene(str(toml))))[0]
    assert two.source_key != one.source_key
    assert extract_surface(gl, two).vertex_count > small and two.made  # extracted anew
    assert two.data.max() == 255.0 and (two.data > 127.5).sum() > (one.data > 127.5).sum()
    release_cache(gl.ctx)


def test_the_voxel_cache_round_trips_and_ignores_a_broken_file(cache):
    key = (b"mask", b"some file", b"labels")
    data = np.arange(2 * 3 * 4, dtype=np.float32).reshape(2, 3, 4) * 10.0
    affine = np.array([[-1.5, 0, 0, 10], [0, 1.0, 0.2, -3], [0, 0, 2.0, 4], [0, 0, 0, 1.0]])
    assert voxel_cache.read(key) is None
    path = voxel_cache.write(key, data, affine)
    back, back_affine = voxel_cache.read(key)
    assert back.dtype == np.float32 and np.array_equal(back, data) and np.array_equal(back_affine, affine)
    assert voxel_cache.read((b"mask", b"other file", b"labels")) is None
    path.write_bytes(path.read_bytes()[:-1])  # truncated
    assert voxel_cache.read(key) is None
    assert not list(cache.glob(".*.tmp"))  # written through a temporary name, nothing left over
    with pytest.raises(ValueError, match="integer values"):
        voxel_cache.write(key, data + 0.5, affine)
