"""Scene files: strict TOML validation (one line naming key and file), lazy loading, bounds,
and ``touchframe scene check`` on a scene of its own."""

from __future__ import annotations

import nibabel as nib
import numpy as np
import pytest
from nibabel.streamlines import TckFile
from nibabel.streamlines import Tractogram as NibTractogram

from touchframe.data.errors import DataError
from touchframe.data.from_toml import load_scene

AFFINE = np.array([[1.0, 0, 0, -10], [0, 1.0, 0, -20], [0, 0, 2.0, -30], [0, 0, 0, 1]])

SCENE = """
[scene]
name = "tiny"

[style]
hatching = "parallel"

[[context]]
name = "head"
file = "data/t1.nii.gz"
iso = 0.5

[[object]]
name = "blob"
file = "data/labels.nii"
label = [1, 2]
hatching = "stipple"

[gray_matter]
file = "data/t1.nii.gz"

[[tractogram]]
file = "data/fibers.tck"
"""


@pytest.fixture
def scene_dir(tmp_path):
    data = tmp_path / "data"
    data.mkdir()
    nib.save(nib.Nifti1Image(np.linspace(0, 1, 20 * 30 * 10, dtype=np.float32).reshape(20, 30, 10), AFFINE),
             data / "t1.nii.gz")
    labels = np.zeros((20, 30, 10), np.uint8)
    labels[5:8, 5:8, 2:4] = 1
    labels[10:12, 5:8, 2:4] = 2
    nib.save(nib.Nifti1Image(labels, AFFINE), data / "labels.nii")
    lines = [np.array([[-5, -15, -25], [0, 0, 0], [5, 5, 5]], np.float32)] * 4
    TckFile(NibTractogram(lines, affine_to_rasmm=np.eye(4))).save(data / "fibers.tck")
    (tmp_path / "scene.toml").write_text(SCENE)
    return tmp_path


def test_scene_paths_are_relative_to_the_scene_file(scene_dir, monkeypatch):
    monkeypatch.chdir("/")
    scene = load_scene(scene_dir / "scene.toml")
    assert scene.name == "tiny" and scene.style.hatching == "parallel"
    assert scene.contexts[0].path == scene_dir.resolve() / "data" / "t1.nii.gz"
    assert scene.contexts[0].iso == 0.5 and scene.contexts[0].label is None
    assert scene.contexts[0].hatching == "parallel"  # the style default
    assert scene.objects[0].labels == (1, 2) and scene.objects[0].hatching == "stipple"
    assert scene.tractograms[0].name == "fibers"
    assert scene.gray_matter is not None and scene.gray_matter.threshold == 0.5


def test_nothing_is_read_until_used(scene_dir):
    scene = load_scene(scene_dir / "scene.toml")
    assert scene.caches.empty
    bounds = scene.bounds(include_tractograms=False)
    assert bounds.ranges == ((-10.5, 9.5), (-20.5, 9.5), (-31.0, -11.0))
    assert all("data" not in v.__dict__ for v in scene.volumes())  # headers only
    assert len(scene.volumes()) == 2  # t1 named twice is opened once
    # with the fibers (reaching z = 5): the box grows to hold them
    assert scene.bounds().ranges[2] == (-31.0, 5.0)


def _write(tmp_path, text):
    path = tmp_path / "bad.toml"
    path.write_text(text)
    return path


@pytest.mark.parametrize(("text", "expected"), [
    ('[[context]]\nname = "a"\nfile = "x.nii"\nlable = 1\n', "context[1]: unknown key 'lable'"),
    ('[colour]\nx = 1\n', "colour: unknown section"),
    ('[[context]]\nname = "a"\nfile = "x.nii"\nlabel = "Left-Lateral-Ventrikel"\n',
     "context[1].label: unknown label name 'Left-Lateral-Ventrikel'"),
    ('[[object]]\nname = "a"\nfile = "x.nii"\n', "object[1]: missing key 'label'"),
    ('[[context]]\nname = "a"\nfile = "x.nii"\niso = 1\nlabel = 2\n', "needs exactly one of"),
    ('[[context]]\nname = "a"\nfile = "x.nii"\niso = "high"\n', "context[1].iso: must be a number, got str"),
    ('[[object]]\nname = "a"\nfile = "x.nii"\nlabel = [1, 2.5]\n', "object[1].label: must be an integer or"),
    ('[[object]]\nname = "a"\nfile = "x.nii"\nlabel = 1\nhatching = "zigzag"\n',
     "object[1].hatching: unknown style 'zigzag'"),
    ('[[object]]\nname = "a"\nlabel = 1\n', "object[1]: missing key 'file'"),
    ('[[tractogram]]\nfile = "a.trk"\n[[tractogram]]\nfile = "b/a.trk"\n', "name 'a' is used twice"),
    ('[gray_matter]\nfile = "g.nii"\nthreshold = 2\n', "gray_matter.threshold: must be a probability"),
    ('[style]\nanaglyph = 1\n', "style.anaglyph: must be true or false"),
    ('[style]\nselection = "cubes"\n', "style.selection: must be one of 'boxes', 'spheres', got 'cubes'"),
    ('[style]\nselection = 2\n', "style.selection: must be a string"),
    ('context = 3\n', "context: must be an array of tables"),
    ('[scene\nname = 1\n', "not valid TOML"),
])
def test_bad_scenes_are_one_line_naming_file_and_key(tmp_path, text, expected):
    path = _write(tmp_path, text)
    with pytest.raises(DataError) as info:
        load_scene(path)
    message = str(info.value)
    assert message.startswith(f"{path}: ") and expected in message and "\n" not in message, message


def test_missing_scene_file():
    with pytest.raises(DataError, match="no such scene file"):
        load_scene("/nonexistent/scene.toml")


def test_scene_check_cli_on_a_tmp_scene(scene_dir, cli):
    result = cli("scene", "check", str(scene_dir / "scene.toml"))
    assert result.returncode == 0, result.stderr
    out = result.stdout
    assert ("context head: t1.nii.gz  NIfTI-1  dims 20x30x10  voxels 1x1x2 mm  float32  RAS  "
            "not oblique") in out
    assert "affine [[1, 0, 0, -10], [0, 1, 0, -20], [0, 0, 2, -30]]" in out
    assert "object blob: labels.nii" in out and "values 0..2" in out
    assert ("tractogram fibers: fibers.tck  TCK  4 streamlines  12 points  "
            "bounds x -5..5  y -15..5  z -25..5 mm") in out
    assert "scene bounds x -10.5..9.5  y -20.5..9.5  z -31..5 mm" in out
    # the fibers reach z = 5, beyond the volumes (z up to -11): a warning, not an error
    assert "fibers.tck: warning:" in out and "outside every volume" in out


def test_scene_check_cli_bad_scene_is_exit_2_one_line(tmp_path, cli):
    path = _write(tmp_path, '[[context]]\nname = "a"\nfile = "missing.nii"\nlabel = 1\n')
    result = cli("scene", "check", str(path))
    assert result.returncode == 2
    assert result.stdout == ""
    assert result.stderr.count("\n") == 1 and "Traceback" not in result.stderr
    assert result.stderr.startswith("touchframe: error: ") and "missing.nii: no such file" in result.stderr
    typo = _write(tmp_path, '[[object]]\nname = "a"\nfile = "x.nii"\nlabels = 1\n')
    result = cli("scene", "check", str(typo))
    assert result.returncode == 2 and "unknown key 'labels'" in result.stderr
    assert result.stderr.count("\n") == 1


def test_style_selection_spheres(tmp_path):
    assert load_scene(_write(tmp_path, '[style]\nselection = "spheres"\n')).style.selection == "spheres"
    assert load_scene(_write(tmp_path, '[scene]\nname = "x"\n')).style.selection == "boxes"
