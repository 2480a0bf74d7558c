"""Anatomy on the cuts: a scalar volume named alone (a T1) is stippled on the cutting planes, its
dots denser where it is brighter; a FreeSurfer subject's T1 takes its brainmask or aseg as the
brain's surface; nothing of it where the scene has gray matter or the frame no planes."""

from __future__ import annotations

import nibabel as nib
import numpy as np
import pytest
from render_rig import gl_context

from renderers.base import FrameState, RenderScene, TissueMap
from renderers.frame import OffscreenFrame
from renderers.gl import memory_report
from renderers.illustrative import IllustrativeRenderer
from renderers.illustrative.slices import AnatomyTone, slice_volume, tone_window
from renderers.view import View
from touchframe.camera import Camera, Projection
from touchframe.commands.scene_inputs import render_scene
from touchframe.data.from_files import scene_from_files
from touchframe.data.from_toml import load_scene

pytestmark = pytest.mark.gl
gl = pytest.fixture(scope="module", name="gl")(gl_context)

STEP = 3.0
N = 36
R_MM = 45.0


def head(bright: float = 160.0, dark: float = 80.0, seed: int = 3) -> tuple[np.ndarray, np.ndarray]:
    """A ball of a T1-like volume, its x < 0 half ``bright``, the other ``dark`` (plus noise),
    in air (0), centred on the origin."""
    g = (np.arange(N) - (N - 1) / 2) * STEP
    x, y, z = np.meshgrid(g, g, g, indexing="ij")
    inside = np.sqrt(x * x + y * y + z * z) < R_MM
    noise = np.random.default_rng(seed).uniform(-15.0, 15.0, x.shape)
    data = np.where(inside, np.where(x < 0, bright, dark) + noise, 0.0).astype(np.float32)
    affine = np.diag([STEP, STEP, STEP, 1.0])
    affine[:3, 3] = g[0]
    return data, affine


def face_on(scene: RenderScene, size: tuple[int, int]) -> tuple[Projection, FrameState, View]:
    """From above, the planes at the grid's low x, y corner: the whole axial cut z = 0 is paper."""
    b = scene.bounds
    state = FrameState(planes=(b.ranges[0][0] + 1.0, b.ranges[1][0] + 1.0, 0.0))
    projection = Projection(Camera(), b.center, b.radius, size[0] / size[1], 30.0)
    return projection, state, View.from_projection(projection, *size, state=state)


def stipples(gl, renderer, scene, size):
    projection, state, view = face_on(scene, size)
    renderer.prepare(gl, scene)
    image = OffscreenFrame(gl).render(renderer, projection, size, 1, state=state)
    dots = np.frombuffer(gl.targets.get("stipple").read(), np.uint8).reshape(size[1], size[0])[::-1] > 127
    return image, dots, view


def half_masks(view: View, size: tuple[int, int]) -> tuple[np.ndarray, np.ndarray]:
    """Pixels of the cut's bright (x < -8 mm) and dark (x > 8 mm) halves, 8 mm inside the ball."""
    (cx, cy), (ex, _) = view.world_to_pixel(np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0]]))
    mm = ex - cx
    yy, xx = np.mgrid[:size[1], :size[0]] + 0.5
    dx, dy = (xx - cx) / mm, (cy - yy) / mm
    ball = np.hypot(dx, dy) < R_MM - 8.0
    return ball & (dx < -8.0), ball & (dx > 8.0)


def test_a_t1_alone_inks_its_bright_half_more_than_its_dark_half(gl, tmp_path):
    """The command line's way (a NIfTI file -> SceneSpec -> RenderScene -> the renderer): the T1
    is the context and the anatomy; the cut's ink follows it, in the picture's own pixels."""
    data, affine = head()
    path = tmp_path / "T1w.nii.gz"
    nib.save(nib.Nifti1Image(data, affine), path)
    scene = render_scene(scene_from_files([str(path)]))
    assert scene.anatomy is not None and scene.gray_matter is None
    size = (160, 120)
    renderer = IllustrativeRenderer()
    image, dots, view = stipples(gl, renderer, scene, size)
    assert "stipple" in [p.name for p in renderer.passes]
    bright, dark = half_masks(view, size)
    assert bright.sum() > 400 and dark.sum() > 400
    ink_bright, ink_dark = dots[bright].mean(), dots[dark].mean()
    assert ink_bright > 0.06, ink_bright                 # dots on paper where the T1 is bright
    assert ink_bright > 4.0 * ink_dark, (ink_bright, ink_dark)
    black = np.all(image < 64, axis=2)
    assert black[bright].mean() > 3.0 * max(black[dark].mean(), 1e-3)  # the ink reaches the picture
    # a gentler tone (gamma 1, the whole range) still orders them, with less contrast
    renderer.anatomy_tone = AnatomyTone(0.0, 100.0, 1.0)
    _, flat, _ = stipples(gl, renderer, scene, size)
    assert flat[bright].mean() > flat[dark].mean() > ink_dark
    renderer.release()


def test_the_tone_window_is_taken_inside_the_cut_volume(gl):
    """Air (half the grid) does not set the window: its percentiles are those of the ball."""
    data, affine = head()
    scene = render_scene_of(data, affine)
    cut = slice_volume(scene)
    lo, hi = tone_window(scene.anatomy, cut, AnatomyTone(10.0, 90.0))
    inside = data[data >= cut.iso]
    assert abs(lo - np.percentile(inside, 10)) < 4.0 and abs(hi - np.percentile(inside, 90)) < 4.0
    assert lo > 50.0


def render_scene_of(data, affine):
    from renderers.base import AnatomyMap, VolumeSurface
    from touchframe.scene import Bounds

    return RenderScene(Bounds(((-60.0, 60.0),) * 3), (VolumeSurface("t1", data, affine, 40.0),),
                       anatomy=AnatomyMap("t1", data, affine))


def test_the_mni_t1_gives_white_matter_more_ink_than_gray_matter(gl):
    """The sample's real MNI T1 alone, its axial cut: ink ranks with intensity, white over gray."""
    from touchframe.commands.bench.anatomy_trade import trade_rows

    tone = AnatomyTone()
    (row,) = trade_rows(gl, (320, 320), ((tone.low_pct, tone.high_pct),), (tone.gamma,), runs=1)
    assert row["cells"] > 40
    assert row["spearman"] > 0.6 and row["wm_gm"] > 1.5, row


def test_nothing_of_an_anatomy_without_planes_or_with_gray_matter(gl):
    data, affine = head()
    scene = render_scene_of(data, affine)
    renderer = IllustrativeRenderer()
    renderer.prepare(gl, scene)
    size = (96, 72)
    projection, _, _ = face_on(scene, size)
    OffscreenFrame(gl).render(renderer, projection, size, 1, state=FrameState())
    names = {e.name for e in memory_report(gl, renderer)}
    assert not {n for n in names if n.startswith(("volume:", "stipple", "target:stipple"))}, names
    # gray matter wins: its stipples, no anatomy texture
    gm = TissueMap("gm", (data > 120).astype(np.float32), affine)
    gray = RenderScene(scene.bounds, scene.surfaces, gray_matter=gm, anatomy=scene.anatomy)
    stipples(gl, renderer, gray, size)
    names = {e.name for e in memory_report(gl, renderer)}
    assert "volume:gm" in names and "volume:t1" in names  # the context's texture is the t1's
    assert [v.name for v in renderer.slice_layer.volumes() if v is not None] == ["volume:t1", "volume:gm"]
    renderer.release()
    sample = render_scene(load_scene("sample"))
    assert sample.anatomy is None and sample.gray_matter is not None  # the sample's cuts stay


def _mgz(path, data, affine=None):
    nib.save(nib.MGHImage(np.asarray(data), np.eye(4) if affine is None else affine), path)


@pytest.mark.parametrize("sibling", ["brainmask.mgz", "aseg.mgz", None])
def test_a_subject_t1_takes_its_brainmask_or_aseg_as_the_brain(tmp_path, sibling):
    data, affine = head()
    mri = tmp_path / "bert" / "mri"
    mri.mkdir(parents=True)
    _mgz(mri / "T1.mgz", data.astype(np.uint8), affine)
    brain = np.zeros(data.shape, np.uint8)
    brain[8:28, 8:28, 8:28] = 1
    if sibling == "brainmask.mgz":
        _mgz(mri / sibling, np.where(brain > 0, data, 0).astype(np.uint8), affine)
    elif sibling == "aseg.mgz":
        _mgz(mri / sibling, np.where(brain > 0, 2, 0).astype(np.int32), affine)  # white matter
    spec = scene_from_files([str(mri / "T1.mgz")])
    shown = [c for c in spec.contexts if c.show]
    assert len(shown) == 1 and spec.gray_matter is None
    scene = render_scene(spec)
    assert scene.anatomy is not None and scene.anatomy.name == "T1"
    if sibling is None:
        assert shown[0].path.name == "T1.mgz"                      # the head's surface
    else:
        assert shown[0].name == "brain" and shown[0].path.name == sibling
        assert slice_volume(scene).name == "brain"                 # the cut shows the brain only


def test_a_tone_keeps_that_share_of_the_walks_ranked_dots():
    """The walk's rank fractions: keeping those below t keeps about t of the dots, spread out."""
    from renderers.stipple import default_tiles
    from renderers.stipple.walk import walk_face
    from touchframe.commands.bench.stipple_measure import frontal, nn_stats

    size = (320, 240)
    view, face = frontal(2.0, size)
    dots = walk_face(default_tiles(), face, view.mvp, size, 0.05, ranks=True)
    assert dots.shape[1] == 4 and np.all((dots[:, 3] > 0) & (dots[:, 3] < 1))
    for t in (0.25, 0.5):
        kept = dots[dots[:, 3] < t]
        assert abs(len(kept) / len(dots) - t) < 0.05
        px = view.world_to_pixel(kept[:, :3])
        inside = px[(px[:, 0] >= 0) & (px[:, 0] < size[0]) & (px[:, 1] >= 0) & (px[:, 1] < size[1])]
        assert nn_stats(inside, size, 3.0 / np.sqrt(0.05 * t)).nn_cv < 0.4  # blue noise, not random (0.52)


def test_the_tone_window_is_taken_once_per_anatomy_cut_and_percentiles(gl, monkeypatch, tmp_path):
    """One cache of the window (the uploaded anatomy's ``window_of``, holding the cut, not an
    ``id()``): frames with the same inputs take it once; new percentiles take it again and
    upload the anatomy again; a new gamma alone does neither."""
    import renderers.illustrative.slices as slices

    calls = []
    real = slices.tone_window

    def counted(anatomy, cut, tone):
        calls.append((tone.low_pct, tone.high_pct))
        return real(anatomy, cut, tone)

    monkeypatch.setattr(slices, "tone_window", counted)
    path = tmp_path / "T1w.nii.gz"
    nib.save(nib.Nifti1Image(*head()), path)
    scene = render_scene(scene_from_files([str(path)]))
    size = (64, 48)
    renderer = IllustrativeRenderer()
    stipples(gl, renderer, scene, size)
    held = renderer.slice_layer._volumes["anatomy"]
    stipples(gl, renderer, scene, size)
    assert calls == [(10.0, 90.0)]
    assert renderer.slice_layer._volumes["anatomy"] is held
    assert held.window_of[0] is slice_volume(scene) and held.window_of[1:] == (10.0, 90.0)
    renderer.anatomy_tone = AnatomyTone(10.0, 90.0, 1.0)
    stipples(gl, renderer, scene, size)
    assert calls == [(10.0, 90.0)] and renderer.slice_layer._volumes["anatomy"] is held
    renderer.anatomy_tone = AnatomyTone(0.0, 100.0, 1.0)
    stipples(gl, renderer, scene, size)
    again = renderer.slice_layer._volumes["anatomy"]
    assert calls == [(10.0, 90.0), (0.0, 100.0)]
    assert again is not held
    assert again.window == real(scene.anatomy, slice_volume(scene), AnatomyTone(0.0, 100.0))
    assert again.window != held.window
    renderer.release()
