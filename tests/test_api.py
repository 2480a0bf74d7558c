"""``touchframe.render``, the Python API, called as a script or a notebook calls it: the same
picture as the command line's files, in-memory nibabel and DIPY objects as their files, and the
command line's one-line errors."""

from __future__ import annotations

import subprocess
import sys

import nibabel as nib
import numpy as np
import pytest
from conftest import ROOT
from data_files import ball_mesh, write_gifti_surface

import touchframe
from renderers import png
from touchframe.data.from_toml import sample_path

pytestmark = pytest.mark.gl

SIZE = (96, 72)
FOLDER = sample_path().parent
MASK, ARCUATE, FORCEPS = FOLDER / "brain_mask.nii.gz", FOLDER / "af_l.trk", FOLDER / "cc_forceps_major.tck"


@pytest.fixture(scope="module")
def files_picture():
    return touchframe.render([MASK, ARCUATE], size=SIZE)


def test_import_touchframe_loads_no_renderer():
    code = ("import sys, touchframe; heavy = [m for m in sys.modules if m.split('.')[0] in "
            "('renderers', 'moderngl', 'numpy', 'nibabel') or m.startswith('touchframe.commands')]; "
            "assert not heavy, heavy; assert callable(touchframe.render); "
            "assert issubclass(touchframe.UserError, ValueError)")
    done = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, timeout=60)
    assert done.returncode == 0, done.stderr


def test_files_give_an_rgb_picture_of_the_asked_size(files_picture, tmp_path):
    assert files_picture.shape == (72, 96, 3) and files_picture.dtype == np.uint8
    dark = (files_picture < 128).all(axis=2).mean()
    assert 0.02 < dark < 0.6  # the brain's strokes and the fibers, on white paper
    out = tmp_path / "fig.png"
    again = touchframe.render([str(MASK), str(ARCUATE)], size=SIZE, out=out)
    assert np.array_equal(again, files_picture)
    written, dpi = png.read_png(out.read_bytes())
    assert np.array_equal(written, files_picture) and dpi == pytest.approx(300, abs=0.1)


def test_nibabel_objects_render_as_their_files(files_picture):
    tractogram = nib.streamlines.load(str(ARCUATE)).tractogram
    assert np.array_equal(touchframe.render([nib.load(MASK), tractogram], size=SIZE), files_picture)
    assert np.array_equal(touchframe.render([nib.load(MASK), tractogram.streamlines], size=SIZE),
                          files_picture)


def test_dipy_stateful_tractogram_renders_as_its_file(files_picture):
    streamline = pytest.importorskip("dipy.io.streamline")
    sft = streamline.load_tractogram(str(ARCUATE), "same")
    sft.to_vox()  # any space: the API moves a copy to RAS+ mm
    sft.to_corner()
    assert np.array_equal(touchframe.render([nib.load(MASK), sft], size=SIZE), files_picture)
    assert str(sft.space).endswith("VOX")  # the caller's object is left as it was


def test_a_mesh_pair_renders_as_its_gifti_file(tmp_path):
    vertices, faces = ball_mesh(-1.0, step=8.0)
    path = tmp_path / "ball.gii"
    write_gifti_surface(path, vertices, faces)
    from_file = touchframe.render(path, size=SIZE, ssaa=1)
    assert np.array_equal(touchframe.render((vertices, faces), size=SIZE, ssaa=1), from_file)
    assert (from_file < 128).all(axis=2).mean() > 0.01


def test_camera_dict_and_view_change_the_picture(files_picture):
    zoomed = touchframe.render([MASK, ARCUATE], size=SIZE,
                               camera={"camera": {"rotation": [1, 0, 0, 0], "pan": [0, 0], "zoom": 3.0}})
    left = touchframe.render([MASK, ARCUATE], size=SIZE, view="left")
    assert np.mean(zoomed != files_picture) > 0.1 and np.mean(left != files_picture) > 0.1


@pytest.mark.parametrize(("kwargs", "message"), [
    ({"source": "no/such/file.nii.gz"}, "no such file"),
    ({"source": 3.5}, "cannot render a float"),
    ({"source": "sample", "view": "sideways"}, "unknown view 'sideways'"),
    ({"source": "sample", "ssaa": 9}, "--ssaa must be"),
    ({"source": "sample", "size": (0, 10)}, "size must be positive"),
    ({"source": "sample", "camera": {"camera": {"rotation": [0, 0, 0, 0]}}}, "camera.rotation"),
])
def test_errors_are_the_command_lines_one_line_user_errors(kwargs, message):
    size = kwargs.pop("size", SIZE)
    with pytest.raises(touchframe.UserError) as caught:
        touchframe.render(**kwargs, size=size)
    assert isinstance(caught.value, ValueError)
    assert message in str(caught.value) and "\n" not in str(caught.value)
