"""Data files as a scene (``touchframe.data.from_files``): recognition, what each file kind
becomes, the FreeSurfer subject folder, one-line errors, and ``scene new`` / ``scene check``
sharing the one files -> SceneSpec path."""

from __future__ import annotations

import gzip
import shutil

import nibabel as nib
import numpy as np
import pytest
from data_files import CRAS, NIBABEL_DATA, NIBABEL_GIFTI, bundle, write_fibers, write_subject

from touchframe.data import freesurfer_lut as lut
from touchframe.data.errors import DataError
from touchframe.data.from_files import kind_of, scene_from_files
from touchframe.data.from_toml import load_scene, sample_path
from touchframe.data.scene_args import SceneRequest
from touchframe.data.to_toml import scene_toml

SAMPLE = sample_path().parent


@pytest.fixture
def subject(tmp_path):
    return write_subject(tmp_path / "bert")


def test_kinds_by_extension_and_content(tmp_path, subject):
    shutil.copy(NIBABEL_DATA / "anatomical.nii", tmp_path / "anat")  # no extension: the NIfTI magic
    (tmp_path / "anat.gz").write_bytes(gzip.compress((NIBABEL_DATA / "anatomical.nii").read_bytes()))
    shutil.copy(subject / "surf" / "lh.pial", tmp_path / "mesh")  # no extension: FreeSurfer's magic
    kinds = {
        NIBABEL_DATA / "anatomical.nii": "volume", NIBABEL_DATA / "test.mgz": "volume",
        tmp_path / "anat": "volume", tmp_path / "anat.gz": "volume",
        NIBABEL_GIFTI / "external.gii": "surface", subject / "surf" / "rh.pial": "surface",
        tmp_path / "mesh": "surface",
        NIBABEL_DATA / "standard.trk": "tractogram", NIBABEL_DATA / "standard.tck": "tractogram",
        subject: "folder",
    }
    for path, kind in kinds.items():
        assert kind_of(path) == kind, path
    (tmp_path / "notes.txt").write_text("hello")
    with pytest.raises(DataError) as info:
        kind_of(tmp_path / "notes.txt")
    assert str(info.value).startswith(f"{tmp_path / 'notes.txt'}: unknown kind of file")


def test_freesurfer_subject_folder(subject):
    """A subject folder opens as its pial surfaces (shown), aseg (the slices' brain, the
    ventricles, the cortex as gray matter) and T1 (hidden, Otsu's iso)."""
    spec = scene_from_files([str(subject)])
    assert spec.from_files and spec.name == "bert"
    by_name = {c.name: c for c in spec.contexts}
    assert [c.name for c in spec.contexts] == ["lh.pial", "rh.pial", "brain", "T1"]
    assert by_name["lh.pial"].surface and by_name["lh.pial"].show
    assert by_name["brain"].label == lut.GROUPS["brain"] and not by_name["brain"].show
    assert by_name["T1"].iso is None and by_name["T1"].label is None and not by_name["T1"].show
    assert [(o.name, o.labels, o.hatching) for o in spec.objects] == [
        ("ventricles", (4, 5, 43, 44), "stipple")]
    assert spec.gray_matter is not None and spec.gray_matter.labels == lut.GROUPS["cortex"]
    assert spec.gray_matter.path.name == "aseg.mgz"
    iso, how = spec.iso_of(by_name["T1"])
    assert 30 < iso < 110 and how.startswith("Otsu")
    # the surfaces (tkregister + c_ras) land on the volumes' scanner RAS
    lh = spec.surface_file(by_name["lh.pial"].path)
    assert np.allclose(lh.offset, CRAS)
    brain = np.asarray(spec.volume(by_name["brain"].path).world_bounds())
    assert np.all(np.asarray(lh.world_bounds())[:, 0] > brain[:, 0])
    assert np.all(np.asarray(lh.world_bounds())[:, 1] < brain[:, 1])


def test_volumes_tractograms_and_labels_option(tmp_path, subject):
    """``T1 tracts.tck --labels aseg``: the T1 (Otsu) is hidden behind the segmentation's brain."""
    tck = write_fibers(tmp_path / "af.tck", bundle())
    trk = write_fibers(tmp_path / "cst.trk", bundle(side=1.0), reference=subject / "mri" / "T1.mgz")
    spec = load_scene(SceneRequest((str(subject / "mri" / "T1.mgz"), str(tck), str(trk)),
                                   (str(subject / "mri" / "aseg.mgz"),)))
    assert [c.name for c in spec.contexts] == ["brain", "T1"] and spec.contexts[0].show
    assert [t.name for t in spec.tractograms] == ["af", "cst"]
    for t, lines in zip(spec.tractograms, (bundle(), bundle(side=1.0)), strict=True):
        assert np.allclose(spec.tractogram_file(t.path).tractogram.points, np.concatenate(lines), atol=1e-3)
    only_t1 = load_scene(str(subject / "mri" / "T1.mgz"))  # one path, as a string: its aseg's brain
    assert [(c.name, c.show, c.iso) for c in only_t1.contexts] == [("brain", True, None), ("T1", False, None)]
    assert only_t1.gray_matter is None and not only_t1.objects  # the T1 is what the cuts stipple


def test_mgz_written_from_a_nifti_keeps_the_affine(tmp_path):
    nifti = nib.load(NIBABEL_DATA / "anatomical.nii")
    nib.save(nib.MGHImage(np.asarray(nifti.dataobj, np.float32), nifti.affine), tmp_path / "anat.mgz")
    spec = scene_from_files([str(tmp_path / "anat.mgz")])
    volume = spec.volume(spec.contexts[0].path)
    assert volume.format == "MGZ" and np.allclose(volume.affine, nifti.affine)
    assert spec.iso_of(spec.contexts[0])[0] == pytest.approx(
        spec.iso_of(scene_from_files([str(NIBABEL_DATA / "anatomical.nii")]).contexts[0])[0])


def test_plain_label_maps_and_masks():
    """The sample's files as a researcher names them: its brain mask (one label) is the context,
    the T1 hidden behind it, the ventricles (1, 2) an object, as sample.toml has them."""
    ventricles = scene_from_files([str(SAMPLE / "ventricles.nii.gz")])
    assert ventricles.contexts == () and [(o.labels, o.hatching) for o in ventricles.objects] == [
        ((1, 2), "stipple")]
    spec = scene_from_files([str(SAMPLE / "mni_icbm152_t1_tal_nlin_sym_09a.nii.gz"),
                             str(SAMPLE / "ventricles.nii.gz"), str(SAMPLE / "brain_mask.nii.gz")])
    assert [(c.name, c.label, c.show) for c in spec.contexts] == [
        ("brain_mask", (1,), True), ("mni_icbm152_t1_tal_nlin_sym_09a", None, False)]
    assert [(o.name, o.labels) for o in spec.objects] == [("ventricles", (1, 2))]


def test_nibabel_tractograms_in_odd_headers_share_one_world():
    """nibabel's standard.trk (RAS), standard.LPS.trk and standard.tck hold the same streamlines
    in RAS+ mm, next to standard.nii.gz: one scene, no outside-warning."""
    names = ("standard.trk", "standard.LPS.trk", "standard.tck")
    spec = scene_from_files([str(NIBABEL_DATA / "standard.nii.gz"), *(str(NIBABEL_DATA / n) for n in names)])
    points = [spec.tractogram_file(t.path).tractogram.points for t in spec.tractograms]
    assert all(np.allclose(p, points[0], atol=1e-4) for p in points[1:])
    assert spec.tractogram_warnings() == []
    assert [t.name for t in spec.tractograms] == ["standard", "standard.LPS", "standard_2"]


def test_one_line_errors_name_the_file(tmp_path, subject):
    far = tmp_path / "far.nii.gz"
    nib.save(nib.Nifti1Image(np.ones((4, 4, 4), np.float32), np.diag([1.0, 1, 1, 1]) + np.array(
        [[0, 0, 0, 900.0], [0, 0, 0, 0], [0, 0, 0, 0], [0, 0, 0, 0]])), far)
    voxels = write_fibers(tmp_path / "voxels.tck", [np.array([[300.0, 300, 300], [320, 330, 340]])])
    (tmp_path / "empty").mkdir()
    cases = [
        ([str(subject / "mri" / "T1.mgz"), str(far)], far, "does not overlap T1.mgz"),
        ([str(subject), str(voxels)], voxels, "voxel coordinates instead of mm"),
        ([str(tmp_path / "empty")], tmp_path / "empty", "not a FreeSurfer subject"),
        ([str(tmp_path / "nope.nii.gz")], tmp_path / "nope.nii.gz", "no such file"),
        (["sample", str(voxels)], "sample", "stands alone"),
    ]
    for items, path, expected in cases:
        with pytest.raises(DataError) as info:
            scene_from_files(items)
        message = str(info.value)
        assert message.startswith(f"{path}: ") and expected in message and "\n" not in message, message
    with pytest.raises(DataError, match="--labels needs a label volume"):
        scene_from_files([str(subject / "mri" / "T1.mgz")], [str(voxels)])


def test_scene_new_writes_the_toml_the_files_make(tmp_path, subject):
    """The TOML that ``scene new`` writes reads back as the same scene (one path, two forms)."""
    tck = write_fibers(subject / "af.tck", bundle())
    spec = scene_from_files([str(subject), str(tck)])
    text = scene_toml(spec, subject)
    assert 'label = "brain"' in text and 'label = "cortex"' in text and "Otsu" in text
    assert 'file = "surf/lh.pial"' in text  # relative to the TOML's folder
    assert 'view = "oblique"' in text  # the TOML starts where the files do
    (subject / "scene.toml").write_text(text)
    back = load_scene(subject / "scene.toml")
    iso = spec.iso_of(spec.contexts[3])[0]
    assert back.contexts[:3] == spec.contexts[:3]
    assert back.contexts[3].iso == pytest.approx(iso, rel=1e-5)  # written as the number it was
    assert (back.objects, back.gray_matter, back.tractograms) == (spec.objects, spec.gray_matter,
                                                                spec.tractograms)
    assert back.view == "oblique" and not back.from_files


def test_command_line_scene_arguments():
    """The scene positional, --labels and --view land in one SceneRequest (any order of options)."""
    import argparse

    from touchframe.data.scene_args import add_scene_arguments

    parser = argparse.ArgumentParser()
    add_scene_arguments(parser, view=True)
    parse = parser.parse_args
    assert parse([]).scene == SceneRequest()
    assert parse(["x.toml"]).scene == SceneRequest(("x.toml",))
    want = SceneRequest(("a", "b"), ("c",), "left")
    assert parse(["a", "b", "--labels", "c", "--view", "left"]).scene == want
    assert parse(["--view", "top", "--labels", "c", "a"]).scene == SceneRequest(("a",), ("c",), "top")
    with pytest.raises(SystemExit):
        parse(["a", "--view", "sideways"])


def test_view_from_the_command_line_or_the_toml(tmp_path):
    spec = load_scene(SceneRequest(("sample",), view="left"))
    assert spec.view == "left" and spec.name == "sample"
    (tmp_path / "v.toml").write_text('[scene]\nview = "front"\n')
    assert load_scene(tmp_path / "v.toml").view == "front"
    (tmp_path / "bad.toml").write_text('[scene]\nview = "sideways"\n')
    with pytest.raises(DataError, match=r"bad.toml: scene.view: unknown view 'sideways'"):
        load_scene(tmp_path / "bad.toml")


def test_scene_new_and_check_on_the_command_line(tmp_path, subject, cli):
    tck = write_fibers(subject / "af.tck", bundle())
    out = subject / "bert.toml"
    made = cli("scene", "new", str(subject), str(tck), "--out", str(out))
    assert made.returncode == 0, made.stderr
    assert made.stdout.startswith(f"wrote {out}: 4 contexts, 1 objects, 1 tractograms")
    on_files = cli("scene", "check", str(subject), str(tck))
    on_toml = cli("scene", "check", str(out))
    assert on_files.returncode == on_toml.returncode == 0, on_files.stderr + on_toml.stderr
    files_lines, toml_lines = on_files.stdout.splitlines(), on_toml.stdout.splitlines()
    assert files_lines[1:] == [line.replace("from the scene", "Otsu's threshold of its histogram")
                               if line.startswith("  iso") else line for line in toml_lines[1:]]
    assert "context lh.pial: lh.pial  FreeSurfer surface" in on_files.stdout
    assert "c_ras 2, -18, 12 mm added" in on_files.stdout
    assert "total: 4 volumes, 2 surfaces, 1 tractograms, 12 streamlines" in on_files.stdout
    bad = cli("scene", "check", str(subject), str(tmp_path / "what.xyz"))
    assert bad.returncode == 2 and bad.stdout == "" and bad.stderr.count("\n") == 1
    assert bad.stderr.startswith(f"touchframe: error: {tmp_path / 'what.xyz'}: no such file")


def test_scene_new_prints_without_out_and_refuses_a_scene(subject, cli):
    printed = cli("scene", "new", str(subject / "mri" / "T1.mgz"))
    assert printed.returncode == 0, printed.stderr
    assert printed.stdout.startswith("# touchframe scene, written by 'touchframe scene new'")
    assert "[[context]]" in printed.stdout and "iso = " in printed.stdout and "Otsu" in printed.stdout
    refused = cli("scene", "new", "sample")
    assert refused.returncode == 2 and refused.stderr.count("\n") == 1
    assert "scene new takes data files and folders" in refused.stderr


def test_scene_new_reads_every_file_first_and_writes_nothing_for_a_bad_one(tmp_path, subject, cli):
    """``scene new junk.gii``: the file is checked as ``scene check`` checks it, so a file that is
    not what its name claims is one line, exit 2, and no scene (neither printed nor written)."""
    junk = tmp_path / "junk.gii"
    junk.write_text("not a GIfTI at all\n")
    out = tmp_path / "junk.toml"
    for argv in (["scene", "new", str(junk)], ["scene", "new", str(subject), str(junk), "--out", str(out)]):
        made = cli(*argv)
        assert made.returncode == 2 and made.stdout == "", made.stdout
        assert made.stderr.count("\n") == 1 and "Traceback" not in made.stderr
        assert made.stderr.startswith(f"touchframe: error: {junk}: cannot read as a GIfTI surface")
    assert not out.exists() and list(tmp_path.glob(".junk.toml*")) == []


def test_scene_new_header_names_a_labels_file_as_the_option(subject, cli):
    t1, aseg = subject / "mri" / "T1.mgz", subject / "mri" / "aseg.mgz"
    printed = cli("scene", "new", str(t1), "--labels", str(aseg))
    assert printed.returncode == 0, printed.stderr
    assert printed.stdout.splitlines()[0] == (
        f"# touchframe scene, written by 'touchframe scene new' from: {t1} --labels {aseg}")


def test_labels_between_the_files_on_the_command_line(tmp_path, subject, capsys):
    """``scene check T1.mgz --labels aseg.mgz tracts.tck``: the files after the option belong to
    the scene too (argparse alone left them unrecognized); an unknown option is still one error."""
    from touchframe.commands.main import build_parser, main
    from touchframe.data.scene_args import merge_scene_items

    tck = write_fibers(tmp_path / "af.tck", bundle())
    t1, aseg = str(subject / "mri" / "T1.mgz"), str(subject / "mri" / "aseg.mgz")
    args, extra = build_parser().parse_known_args(["scene", "check", t1, "--labels", aseg, str(tck)])
    assert extra == [str(tck)] and merge_scene_items(args, extra)
    assert args.scene_file == SceneRequest((t1, str(tck)), (aseg,))
    assert main(["scene", "check", t1, "--labels", aseg, str(tck)]) == 0
    assert "tractogram af" in capsys.readouterr().out
    with pytest.raises(SystemExit) as stop:
        main(["scene", "check", t1, "--labels", aseg, str(tck), "--bogus"])
    assert stop.value.code == 2 and "unrecognized arguments: " in capsys.readouterr().err
