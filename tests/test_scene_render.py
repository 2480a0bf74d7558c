"""Data files through ``touchframe render``: every file kind draws, surfaces as meshes (with the
cut and the slices from the hidden segmentation), the framing fills 90 % of the shorter side
(measured on the image's silhouette), named views, and the illustrative renderer by default."""

from __future__ import annotations

import argparse
import math
from pathlib import Path

import nibabel as nib
import numpy as np
import pytest
from data_files import NIBABEL_GIFTI, bundle, write_fibers, write_subject
from render_rig import gl_context

from renderers import png
from renderers.base import TriangleMesh, VolumeSurface
from touchframe import quaternion as qt
from touchframe.camera import Projection
from touchframe.commands.render import add_arguments
from touchframe.commands.render import run as run_render
from touchframe.commands.scene_inputs import render_scene
from touchframe.data.from_toml import load_scene
from touchframe.data.shown import shown_points
from touchframe.view_framing import FILL, VIEWS, extent, frame, start_camera, view_rotation
from touchframe.view_names import VIEWS as VIEW_NAMES

nilearn = pytest.importorskip("nilearn")
FSAVERAGE5 = Path(nilearn.__file__).parent / "datasets" / "data" / "fsaverage5"
gl = pytest.fixture(scope="module", name="gl")(gl_context)


def _args(*argv: str) -> argparse.Namespace:
    parser = argparse.ArgumentParser()
    add_arguments(parser)
    return parser.parse_args(list(argv))


def _ink(path: Path) -> np.ndarray:
    image, _ = png.read_png(path.read_bytes())
    return np.any(image < 200, axis=2) if image.ndim == 3 else ~image


def _silhouette(ink: np.ndarray) -> tuple[float, float]:
    """Height and width of the inked region, as shares of the image's height and width."""
    rows, cols = np.flatnonzero(ink.any(axis=1)), np.flatnonzero(ink.any(axis=0))
    return (rows[-1] - rows[0] + 1) / ink.shape[0], (cols[-1] - cols[0] + 1) / ink.shape[1]


@pytest.fixture(scope="module")
def subject(tmp_path_factory):
    root = write_subject(tmp_path_factory.mktemp("subjects") / "bert")
    write_fibers(root / "af.tck", bundle())
    write_fibers(root / "cst.trk", bundle(side=1.0), reference=root / "mri" / "T1.mgz")
    t1 = nib.load(root / "mri" / "T1.mgz")
    nib.save(nib.Nifti1Image(np.asarray(t1.dataobj), t1.affine), root / "t1.nii.gz")
    import trx.trx_file_memmap as tmm
    from nibabel.streamlines import Tractogram as NibTractogram

    lines = NibTractogram([np.asarray(x, np.float32) for x in bundle()], affine_to_rasmm=np.eye(4))
    trx = tmm.TrxFile.from_tractogram(lines, reference=str(root / "t1.nii.gz"))
    tmm.save(trx, str(root / "af.trx"))
    trx.close()
    return root


def test_view_names_and_directions():
    assert VIEWS == VIEW_NAMES
    assert view_rotation("top") == pytest.approx(qt.IDENTITY)  # the start view: Camera()
    eye = {"top": (0, 0, 1), "bottom": (0, 0, -1), "left": (-1, 0, 0), "right": (1, 0, 0),
           "front": (0, 1, 0), "back": (0, -1, 0)}
    for name, want in eye.items():
        inverse = qt.conjugate(view_rotation(name))
        assert qt.rotate(inverse, (0.0, 0.0, 1.0)) == pytest.approx(want, abs=1e-12)  # towards the eye
        up = qt.rotate(inverse, (0.0, 1.0, 0.0))
        assert up == pytest.approx((0, 1, 0) if name in ("top", "bottom") else (0, 0, 1), abs=1e-12)
    with pytest.raises(ValueError, match="unknown view"):
        view_rotation("sideways")


@pytest.mark.parametrize("view", VIEWS)
def test_frame_fits_any_size_and_origin(view):
    """The fitted extent is FILL of the limiting side, centred, for data far from the origin
    and of any size (a 2 cm blob 300 mm away and a 40 cm one at the centre)."""
    rng = np.random.default_rng(1)
    for centre, size in (((300.0, -200.0, 150.0), 20.0), ((0.0, 0.0, 0.0), 400.0)):
        points = np.asarray(centre) + rng.normal(size=(2000, 3)) * size * np.array([1.0, 1.4, 0.8])
        aspect = 4 / 3
        camera = frame(points, centre, size * 3, aspect, 30.0, view)
        u0, u1, v0, v1 = extent(Projection(camera, centre, size * 3, aspect, 30.0), points)
        fill = max((u1 - u0) / (2 * aspect), (v1 - v0) / 2)
        assert fill == pytest.approx(FILL, abs=0.005)
        assert abs(u0 + u1) < 0.01 and abs(v0 + v1) < 0.01


@pytest.mark.gl
def test_surface_files_render_as_meshes_and_fill_the_frame(tmp_path):
    """nilearn's fsaverage5 pial GIfTIs as they are: two meshes; no volume, so their own inside
    (voxelized) is what the planes cut; the silhouette fills 90 % of the shorter side (the
    height at 96x72)."""
    files = [str(FSAVERAGE5 / "pial_left.gii.gz"), str(FSAVERAGE5 / "pial_right.gii.gz")]
    scene = render_scene(load_scene(files))
    assert [type(s) for s in scene.surfaces] == [TriangleMesh, TriangleMesh]
    assert len(scene.surfaces[0].vertices) == 3 * 20480
    assert isinstance(scene.slice_surface, VolumeSurface) and scene.slice_surface.name == "surfaces"
    for view in ("left", "top", "oblique"):
        out = tmp_path / f"{view}.png"
        assert run_render(_args(*files, "--out", str(out), "--size", "96x72", "--ssaa", "1",
                                "--view", view)) == 0
        height, width = _silhouette(_ink(out))
        assert height == pytest.approx(FILL, abs=0.04), view
        assert width <= FILL + 0.04


@pytest.mark.gl
def test_surfaces_and_a_bundle_are_cut_open_so_the_fibers_show(gl):
    """``render lh.pial rh.pial bundle.trk`` (the issue's command): with no volume, the meshes'
    own inside gives the slice faces (a volume texture of its own), so the planes cut the
    cortex open: the slice pass draws and an octant of the image changes."""
    from renderers.base import FrameState
    from renderers.frame import OffscreenFrame
    from renderers.gl import memory_report
    from renderers.illustrative import IllustrativeRenderer
    from touchframe.settings import Settings

    bundle_trk = Path(__file__).resolve().parents[1] / "touchframe" / "sample" / "af_l.trk"
    spec = load_scene([str(FSAVERAGE5 / "pial_left.gii.gz"), str(FSAVERAGE5 / "pial_right.gii.gz"),
                       str(bundle_trk)])
    bounds = spec.bounds(include_tractograms=False)
    scene = render_scene(spec, bounds)
    size = (128, 96)
    camera = start_camera(spec, bounds, size[0] / size[1], Settings())
    projection = Projection(camera, bounds.center, bounds.radius, size[0] / size[1], 30.0)
    renderer = IllustrativeRenderer()
    renderer.prepare(gl, scene)
    frame_ = OffscreenFrame(gl)
    uncut = frame_.render(renderer, projection, size, 1, state=FrameState(planes=None))
    cut = frame_.render(renderer, projection, size, 1, state=FrameState(planes=tuple(bounds.center)))
    assert "volume:surfaces" in {e.name for e in memory_report(gl, renderer)}
    assert renderer.slice_layer.active  # the slice faces were drawn this frame
    assert np.mean(cut != uncut) > 0.02  # the opened octant
    renderer.release()


@pytest.mark.gl
def test_freesurfer_subject_renders_cut_with_slices(tmp_path, subject, capsys):
    """The subject folder + a tractogram, one command, illustrative by default: the pial meshes
    are cut open and the hidden aseg gives the slice faces (their stipples)."""
    spec = load_scene([str(subject), str(subject / "af.tck")])
    scene = render_scene(spec)
    assert [s.name for s in scene.surfaces] == ["lh.pial", "rh.pial", "ventricles"]
    assert isinstance(scene.slice_surface, VolumeSurface) and scene.slice_surface.name == "brain"
    assert scene.gray_matter is not None and set(np.unique(scene.gray_matter.data)) == {0.0, 1.0}
    out = tmp_path / "bert.png"
    assert run_render(_args(str(subject), str(subject / "af.tck"), "--out", str(out), "--size",
                            "96x72", "--ssaa", "1")) == 0
    printed = capsys.readouterr()
    assert "renderer illustrative" in printed.out
    assert "iso" not in printed.err  # the T1 is hidden: no iso chosen for a drawn surface
    image, _ = png.read_png(out.read_bytes())
    assert np.array_equal(image[..., 0], image[..., 2])  # pen and ink: gray levels only
    height, _ = _silhouette(_ink(out))
    assert height == pytest.approx(FILL, abs=0.04)


@pytest.mark.gl
@pytest.mark.parametrize("item", ["mri/T1.mgz", "t1.nii.gz", "mri/aseg.mgz", "surf/lh.pial", "af.tck",
                                  "cst.trk", "af.trx"])
def test_each_file_kind_renders(tmp_path, subject, capsys, item):
    out = tmp_path / "one.png"
    assert run_render(_args(str(subject / item), "--out", str(out), "--size", "96x72", "--ssaa", "1")) == 0
    assert _ink(out).any()
    err = capsys.readouterr().err
    if item.lower().endswith("t1.nii.gz"):  # a continuous volume without iso: Otsu's, logged
        assert f"context {Path(item).name.split('.')[0]}: iso" in err and "Otsu" in err
    if item == "mri/T1.mgz":  # a subject's T1 alone: its aseg's brain is drawn, the T1 hidden
        assert "context T1: iso" not in err


@pytest.mark.gl
def test_render_view_frames_the_sample_too(tmp_path):
    """The sample's own view (oblique) and one --view gives are framed alike, and differ."""
    plain, framed = tmp_path / "plain.png", tmp_path / "framed.png"
    common = ("--size", "96x72", "--ssaa", "1", "--renderer", "shaded")
    run_render(_args("sample", "--out", str(plain), *common))
    run_render(_args("sample", "--out", str(framed), "--view", "top", *common))
    heights = [_silhouette(_ink(p))[0] for p in (plain, framed)]
    assert heights == pytest.approx([FILL, FILL], abs=0.04)
    assert (_ink(plain) != _ink(framed)).mean() > 0.1


def test_shown_points_cover_the_drawn_things(subject):
    spec = load_scene([str(subject), str(subject / "af.tck")])
    scene = render_scene(spec)
    points = shown_points(spec)
    lo, hi = points.min(axis=0), points.max(axis=0)
    mesh = np.concatenate([s.vertices for s in scene.surfaces if isinstance(s, TriangleMesh)])
    assert np.all(lo <= mesh.min(axis=0) + 1e-9) and np.all(hi >= mesh.max(axis=0) - 1e-9)
    assert math.isfinite(float(points.sum()))


def test_nibabel_gifti_as_an_object_surface(tmp_path):
    """A surface as an object in TOML (its own hatching), next to a surface context."""
    (tmp_path / "s.toml").write_text(
        f'[[context]]\nname = "cortex"\nfile = "{FSAVERAGE5 / "white_left.gii.gz"}"\n\n'
        f'[[object]]\nname = "cube"\nfile = "{NIBABEL_GIFTI / "external.gii"}"\nhatching = "stipple"\n')
    scene = render_scene(load_scene(tmp_path / "s.toml"))
    assert [(s.name, s.role, s.hatching) for s in scene.surfaces] == [
        ("cortex", "context", "cross"), ("cube", "object", "stipple")]


@pytest.mark.gl
def test_hidden_segmentation_gives_the_slices_of_a_surface_scene(gl, subject):
    """The planes cut the pial meshes and the hidden aseg's brain gives the slice faces (its
    volume texture, face pixels and the cortex stipples); without it nothing would be cut."""
    from renderers.base import FrameState
    from renderers.frame import OffscreenFrame
    from renderers.gl import memory_report
    from renderers.illustrative import IllustrativeRenderer
    from touchframe.settings import Settings

    spec = load_scene([str(subject)])
    bounds = spec.bounds(include_tractograms=False)
    scene = render_scene(spec, bounds)
    size = (128, 96)
    camera = start_camera(spec, bounds, size[0] / size[1], Settings())
    projection = Projection(camera, bounds.center, bounds.radius, size[0] / size[1], 30.0)
    renderer = IllustrativeRenderer()
    renderer.prepare(gl, scene)
    OffscreenFrame(gl).render(renderer, projection, size, 1, state=FrameState(planes=tuple(bounds.center)))
    names = {e.name for e in memory_report(gl, renderer)}
    assert {"volume:brain", "volume:gray_matter", "target:slice"} <= names
    assert renderer.slice_layer.count > 0
    renderer.release()


def test_start_camera_frames_files_and_keeps_the_start_view_of_scenes(subject):
    """explore and render start from the same camera: oblique and framed for data files and for
    the sample (its ``view``), the plain start view (``Camera()``) for a TOML scene without one."""
    import dataclasses

    from touchframe.camera import Camera
    from touchframe.settings import Settings

    sample = load_scene("sample")
    sample_bounds = sample.bounds(include_tractograms=False)
    assert sample.view == "oblique"
    framed = start_camera(sample, sample_bounds, 16 / 9, Settings())
    assert framed.rotation == pytest.approx(view_rotation("oblique"))
    assert start_camera(dataclasses.replace(sample, view=None), sample_bounds, 16 / 9, Settings()) == Camera()
    spec = load_scene([str(subject)])
    bounds = spec.bounds(include_tractograms=False)
    camera = start_camera(spec, bounds, 16 / 9, Settings())
    assert camera.rotation == pytest.approx(view_rotation("oblique"))
    projection = Projection(camera, bounds.center, bounds.radius, 16 / 9, 30.0)
    _, _, v0, v1 = extent(projection, shown_points(spec))
    assert v1 - v0 == pytest.approx(2 * FILL, abs=0.01)  # the height limits at 16:9
    left = start_camera(spec, bounds, 1.0, Settings(), "left")
    assert left.rotation == pytest.approx(view_rotation("left"))


@pytest.mark.gl
def test_the_researchers_one_command(tmp_path, subject, cli):
    """The README's command: a FreeSurfer subject and an MRtrix tractogram, one line, no TOML."""
    out = tmp_path / "fig.png"
    result = cli("render", str(subject), str(subject / "af.tck"), "--out", str(out), "--size", "96x72")
    assert result.returncode == 0, result.stderr
    assert result.stdout.startswith(f"wrote {out}: 96x72 px") and "renderer illustrative" in result.stdout
    assert _ink(out).any()



@pytest.mark.gl
def test_explore_headless_on_data_files(tmp_path, subject, cli):
    """The explorer's offscreen tour on a subject folder and a tractogram: it replays and writes
    its frames (its start camera is ``start_camera``'s, tested above)."""
    out = tmp_path / "explore"
    result = cli("explore", "--headless", str(subject), str(subject / "af.tck"), "--out", str(out))
    assert result.returncode == 0, result.stderr
    frames = sorted(out.glob("frame*.png"))
    assert frames and (out / "final.png").exists()
