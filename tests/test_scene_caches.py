"""A scene's caches (touchframe.data.scene_caches): each holds one kind of value, and a second
use of a scene opens, reads and derives nothing again."""

from __future__ import annotations

import dataclasses
from collections import Counter

import numpy as np
import pytest
from data_files import bundle, write_fibers, write_subject

from renderers.base import SourcedVolumeSurface
from renderers.isosurface import mesh_cache
from touchframe.commands import scene_inputs
from touchframe.data import shown, spec
from touchframe.data.from_toml import load_scene
from touchframe.data.mesh_files import SurfaceFile
from touchframe.data.scene_caches import SceneCaches
from touchframe.data.spec import ContextSpec, ObjectSpec, SceneSpec, TractogramSpec
from touchframe.data.tractogram_files import TractogramFile
from touchframe.data.volumes import Volume

KINDS = {"volumes": Volume, "surfaces": SurfaceFile, "tractograms": TractogramFile, "otsu": float,
         "label_masks": np.ndarray, "shown": np.ndarray, "file_digests": bytes, "smoothed": tuple}


@pytest.fixture()
def subject(tmp_path, monkeypatch):
    monkeypatch.setenv(mesh_cache.ENV, str(tmp_path / "cache"))  # no smoothed mask from a run before
    root = write_subject(tmp_path / "bert")
    write_fibers(root / "af.tck", bundle())
    return root


@pytest.fixture()
def made(monkeypatch) -> Counter:
    """How often each file is opened and each value derived, by (what, key)."""
    made: Counter = Counter()

    def counting(what, make, key=lambda *args: args[0]):
        def wrapper(*args, **kwargs):
            made[what, key(*args)] += 1
            return make(*args, **kwargs)
        return wrapper

    for cls in (Volume, SurfaceFile, TractogramFile):
        monkeypatch.setattr(cls, "from_path", staticmethod(counting(cls.__name__, cls.from_path)))
    monkeypatch.setattr(spec, "otsu_threshold", counting("otsu", spec.otsu_threshold, lambda d: d.shape))
    monkeypatch.setattr(shown, "label_mask", counting("mask", shown.label_mask, lambda d, labels: labels))
    monkeypatch.setattr(shown, "_anatomy", counting("anatomy", shown._anatomy, lambda s: s.name))
    monkeypatch.setattr(scene_inputs, "smooth_mask", counting("smooth", scene_inputs.smooth_mask,
                                                              lambda m, sigma: m.shape))
    monkeypatch.setattr(scene_inputs, "file_digest", counting("digest", scene_inputs.file_digest))
    return made


def _use(scene: SceneSpec) -> None:
    """Everything a render start asks of a scene: bounds, framing points, the renderer's inputs."""
    scene.bounds()
    shown.shown_points(scene)
    rendered = scene_inputs.render_scene(scene, stride=2)
    for s in (*rendered.surfaces, rendered.slice_surface):
        if isinstance(s, SourcedVolumeSurface):
            assert s.data.size


def test_each_cache_holds_one_kind_and_each_value_is_made_once(subject, made):
    scene = SceneSpec("test", "test", contexts=(
        ContextSpec("t1", subject / "mri" / "T1.mgz", None, None, "cross"),
        ContextSpec("lh", subject / "surf" / "lh.pial", None, None, "cross", surface=True)),
        objects=(ObjectSpec("ventricles", subject / "mri" / "aseg.mgz", (4, 43), "stipple"),),
        tractograms=(TractogramSpec("af", subject / "af.tck"),), from_files=True)
    assert scene.caches.empty and not made
    _use(scene)
    first = dict(made)
    assert first and all(n == 1 for n in first.values()), first
    assert {what for what, _ in first} == {"Volume", "SurfaceFile", "TractogramFile", "otsu", "mask",
                                           "anatomy", "smooth", "digest"}
    _use(scene)
    assert dict(made) == first  # the second use opens, reads and derives nothing

    assert {f.name for f in dataclasses.fields(SceneCaches)} == set(KINDS)
    for name, kind in KINDS.items():
        cache = getattr(scene.caches, name)
        assert len(cache), name
        assert all(isinstance(v, kind) for v in cache.values()), name
    assert all(m.dtype == bool and not m.flags.writeable for m in scene.caches.label_masks.values())


def test_a_scene_from_files_reuses_the_volumes_it_scanned(subject, made):
    scene = load_scene([str(subject)])
    opened = +Counter({key: n for key, n in made.items() if key[0] == "Volume"})
    assert opened and all(n == 1 for n in opened.values())
    scene.volumes()
    _use(scene)
    assert all(made[key] == 1 for key in opened)
    assert len(scene.caches.volumes) == len(opened)
