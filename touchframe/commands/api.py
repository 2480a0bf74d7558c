"""``touchframe.render``: the picture ``touchframe render`` makes, as an array, for scripts and notebooks.

    import touchframe
    picture = touchframe.render("sample", size=(440, 360), view="left")   # (360, 440, 3) uint8

Why a function over the command's own ``RenderRequest`` (``touchframe.commands.render_job``):
a script must get the very picture the command line makes of the same scene with the same
options, and the same one-line errors (``touchframe.UserError``, a ``ValueError``), not a second
way to render.

What ``source`` may be: whatever the command line takes (a path, a list of paths, ``"sample"``,
a scene TOML), and the objects a script already holds, each written to a temporary file of its
own format before the scene is read, so it goes the files' way through ``SceneSpec`` and renders
exactly as its file does:

- a nibabel image (NIfTI-1/2, MGH/MGZ), kept in its format and, when it came from a file, under
  that file's name (a name that says ``aseg`` or ``mask`` is read as a label map, as on the
  command line);
- a nibabel ``Tractogram`` (its ``affine_to_rasmm`` applied) or ``ArraySequence`` of
  streamlines in RAS+ mm, a DIPY ``StatefulTractogram`` (any space and origin: moved to RAS+ mm,
  voxel-centre origin, on a copy), each as a ``.tck`` (float32 RAS+ mm points, as they are);
- a ``(vertices, faces)`` pair, vertices in RAS+ scanner mm, as a GIfTI surface.

DIPY is recognised by what its object offers (``to_rasmm``, ``to_center``, ``streamlines``),
not imported: it is no runtime dependency of touchframe.
"""

from __future__ import annotations

import copy
import json
import os
import tempfile
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from touchframe.commands.render_job import DEFAULT_DPI, DEFAULT_SSAA, RenderRequest, render_image
from touchframe.commands.sizes import DEFAULT_SIZE
from touchframe.console import UserError
from touchframe.data.scene_args import SceneRequest
from touchframe.style_names import override_problem
from touchframe.view_names import VIEWS

__all__ = ["render"]


def render(source: Any = "sample", *, size: tuple[int, int] = DEFAULT_SIZE, view: str | None = None,
           camera: str | os.PathLike[str] | dict | None = None, replay: str | os.PathLike[str] | None = None,
           renderer: str | None = None, ssaa: int = DEFAULT_SSAA, fibers: str | None = None,
           clip: str | None = None, labels: Any = None,
           out: str | os.PathLike[str] | None = None) -> np.ndarray:
    """The picture of ``source`` as a (H, W, 3) uint8 array; ``size`` is (W, H), as ``--size``.

    ``view``: a named view framed to fit (``--view``); ``camera``: camera JSON (a path) or the
    dict ``touchframe replay --final`` prints; ``replay``: a touch log whose final camera and
    regions are rendered; ``fibers``, ``clip``: the scene's ``[style]`` keys of the same names,
    for this picture; ``labels``: label maps (paths or nibabel images), as ``--labels``;
    ``out``: also write the PNG there (300 dpi). Raises ``touchframe.UserError`` with the
    command line's one-line message."""
    if view is not None and view not in VIEWS:
        raise UserError(f"view: unknown view {view!r} (known: {', '.join(VIEWS)})")
    if camera is not None and replay is not None:
        raise UserError("--camera and --replay exclude each other")
    width, height = _size(size)
    with tempfile.TemporaryDirectory(prefix="touchframe-api-") as folder:
        files = _Files(Path(folder))
        items = files.items(source)
        label_items = () if labels is None else files.items(labels)
        request = RenderRequest(
            out=None if out is None else Path(out),
            scene=SceneRequest(items or ("sample",), label_items, view, _style(fibers, clip)),
            size=(width, height), ssaa=int(ssaa), dpi=DEFAULT_DPI, renderer=renderer,
            camera=None if camera is None else files.camera(camera),
            replay=None if replay is None else os.fspath(replay))
        picture, _ = render_image(request, report=lambda line: None)
    return np.ascontiguousarray(picture, dtype=np.uint8)


def _style(fibers: str | None, clip: str | None) -> tuple[tuple[str, str], ...]:
    """The scene's style overrides, as ``--fibers`` / ``--clip`` give them (checked: one line)."""
    given = tuple((k, v) for k, v in (("fibers", fibers), ("clip", clip)) if v is not None)
    for key, value in given:
        problem = override_problem(key, value)
        if problem:
            raise UserError(problem.replace(f"--{key}", key, 1))
    return given


def _size(size: Any) -> tuple[int, int]:
    try:
        width, height = (int(n) for n in size)
    except (TypeError, ValueError):
        raise UserError(f"size must be (width, height) in px, got {size!r}") from None
    if width < 1 or height < 1:
        raise UserError(f"size must be positive, got {width}x{height}")
    return width, height


class _Files:
    """Turns what a script holds into the file names the command line would give."""

    def __init__(self, folder: Path) -> None:
        self.folder = folder
        self.count = 0

    def items(self, source: Any) -> tuple[str, ...]:
        if isinstance(source, str | os.PathLike) or _mesh(source) or not _sequence(source):
            return (self.item(source),)
        return tuple(self.item(one) for one in source)

    def item(self, what: Any) -> str:
        if isinstance(what, str | os.PathLike):
            return os.fspath(what)
        self.count += 1
        if _mesh(what):
            return self._surface(*what)
        if _stateful(what):
            return self._tck(_rasmm_of_stateful(what))
        import nibabel as nib

        if isinstance(what, nib.streamlines.Tractogram):
            return self._tck(what.copy().to_world().streamlines)
        if isinstance(what, nib.streamlines.ArraySequence):
            return self._tck(what)
        if isinstance(what, nib.MGHImage | nib.Nifti1Pair):
            return self._image(what)
        raise UserError(f"cannot render a {type(what).__name__}: give a path, 'sample', a nibabel image "
                        "or Tractogram, a DIPY StatefulTractogram or a (vertices, faces) pair")

    def _path(self, name: str) -> Path:
        folder = self.folder / str(self.count)  # one folder each: two images of one name stay two
        folder.mkdir()
        return folder / name

    def _image(self, image: Any) -> str:
        import nibabel as nib

        filename = image.get_filename()
        is_mgh = isinstance(image, nib.MGHImage)
        name = Path(filename).name if filename else f"volume{'.mgz' if is_mgh else '.nii.gz'}"
        if not is_mgh and not name.lower().endswith((".nii", ".nii.gz")):
            name = f"{Path(name).stem}.nii.gz"  # a pair (.img/.hdr) as one file
        if is_mgh and not name.lower().endswith((".mgz", ".mgh")):
            name = f"{name}.mgz"
        path = self._path(name)
        single = is_mgh or isinstance(image, nib.Nifti1Image | nib.Nifti2Image)
        klass = type(image) if single else nib.Nifti1Image
        klass(image.dataobj, image.affine, image.header).to_filename(path)
        return str(path)

    def _tck(self, streamlines: Any) -> str:
        import nibabel as nib

        lines = [np.asarray(line, dtype=np.float32) for line in streamlines]
        if any(line.ndim != 2 or line.shape[1:] != (3,) for line in lines):
            raise UserError("streamlines must be (N, 3) arrays of RAS+ mm points")
        path = self._path("streamlines.tck")
        nib.streamlines.TckFile(nib.streamlines.Tractogram(lines, affine_to_rasmm=np.eye(4))).save(str(path))
        return str(path)

    def _surface(self, vertices: Any, faces: Any) -> str:
        import nibabel as nib

        points = nib.gifti.GiftiDataArray(np.asarray(vertices, np.float32), intent="NIFTI_INTENT_POINTSET")
        triangles = nib.gifti.GiftiDataArray(np.asarray(faces, np.int32), intent="NIFTI_INTENT_TRIANGLE")
        path = self._path("surface.gii")
        nib.save(nib.GiftiImage(darrays=[points, triangles]), path)
        return str(path)

    def camera(self, camera: Any) -> str:
        if isinstance(camera, str | os.PathLike):
            return os.fspath(camera)
        if not isinstance(camera, dict):
            raise UserError(f"camera must be a path to camera JSON or a dict, got {type(camera).__name__}")
        path = self.folder / "camera.json"
        try:
            path.write_text(json.dumps(camera), encoding="utf-8")
        except (TypeError, ValueError) as exc:
            raise UserError(f"camera: not JSON: {exc}") from None
        return str(path)


def _sequence(what: Any) -> bool:
    return isinstance(what, list | tuple)


def _mesh(what: Any) -> bool:
    """A (vertices, faces) pair: (N, 3) numbers and (M, 3) integers."""
    if not (_sequence(what) and len(what) == 2 and all(isinstance(a, np.ndarray) for a in what)):
        return False
    vertices, faces = what
    return (vertices.ndim == 2 and vertices.shape[1] == 3 and faces.ndim == 2 and faces.shape[1] == 3
            and np.issubdtype(faces.dtype, np.integer))


def _stateful(what: Any) -> bool:
    return all(hasattr(what, name) for name in ("to_rasmm", "to_center", "streamlines", "space"))


def _rasmm_of_stateful(sft: Any) -> Sequence[np.ndarray]:
    """A DIPY ``StatefulTractogram``'s streamlines in RAS+ mm (voxel-centre origin), the caller's
    object left in its own space."""
    moved = copy.deepcopy(sft)
    moved.to_rasmm()
    moved.to_center()
    return moved.streamlines
