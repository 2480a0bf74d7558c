"""What the command line names as a scene, and the argparse lines that read it (stdlib only).

Wherever a scene is expected (``explore``, ``render``, ``scene check``, ``scene new``) the user
may give ``sample``, one ``SCENE.toml``, or data files and folders, plus ``--labels FILE`` for a
label map that its name does not give away, and (``explore``, ``render``) ``--view NAME`` for
the start view. All land in one ``SceneRequest`` on the namespace (``dest``), which
``touchframe.data.from_toml.load_scene`` takes as it is (the view becomes ``SceneSpec.view``),
so the command handlers pass it on unchanged. This module imports nothing but the standard library:
``touchframe.commands.main`` builds its parser from it without loading numpy or nibabel (the tractogram
suffixes in the help come from their format registry only when the help is printed).
"""

from __future__ import annotations

import argparse
import dataclasses
import os
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

from touchframe.style_names import OVERRIDES
from touchframe.view_names import VIEWS

SCENE_HELP = ("scene: 'sample' (default), a SCENE.toml, or data files and folders: volumes (NIfTI, "
              "MGH/MGZ), surfaces (lh.pial, .gii), tractograms ({tractograms}), a FreeSurfer subject")
"""The scene positional's help; ``{tractograms}``: the registry's suffixes (``_SceneItems.help``)."""
VERIFY_ENV = "TOUCHFRAME_CACHE_VERIFY"
"""Set (to 1) by ``--verify``: the tractogram cache hashes every byte of a file before it serves
its entry (``touchframe.data.tractogram_cache``)."""
LABELS_HELP = "a label map (e.g. aparc+aseg.mgz): its cortex labels become the stippled gray matter"


@dataclass(frozen=True)
class SceneRequest:
    """The scene items of a command line, in order, and the files given with ``--labels``."""

    items: tuple[str, ...] = ("sample",)
    labels: tuple[str, ...] = ()
    view: str | None = None
    style: tuple[tuple[str, str], ...] = ()
    """``[style]`` keys the command line sets for this scene (``--fibers``, ``--clip``:
    ``touchframe.style_names.OVERRIDES``), over the scene file's and each tractogram's."""

    @classmethod
    def of(cls, what: Any) -> SceneRequest:
        """A request from one name or path, or a sequence of them."""
        if isinstance(what, str | os.PathLike):
            return cls((os.fspath(what),))
        items = tuple(os.fspath(item) for item in what)
        return cls(items or ("sample",))

    def __str__(self) -> str:
        return " ".join([*self.items, *(f"--labels {path}" for path in self.labels)])


class _SceneItems(argparse.Action):
    """The positional scene items (``nargs='*'``), merged with ``--labels`` given before them."""

    @property
    def help(self) -> str | None:
        """The help with the tractogram suffixes filled in, asked for only when help is printed:
        the format registry imports numpy and nibabel, building the parser does not."""
        if not self._help or self._help == argparse.SUPPRESS:
            return self._help
        from touchframe.data import tractogram_formats

        return self._help.format(tractograms=tractogram_formats.suffix_text())

    @help.setter
    def help(self, value: str | None) -> None:
        self._help = value

    def __call__(self, parser: argparse.ArgumentParser, namespace: argparse.Namespace,
                 values: Any, option_string: str | None = None) -> None:
        old = getattr(namespace, self.dest, None)
        labels = old.labels if isinstance(old, SceneRequest) else ()
        items = tuple(values) if isinstance(values, list) and values else ("sample",)
        if isinstance(values, SceneRequest):
            items = values.items
        view = old.view if isinstance(old, SceneRequest) else None
        style = old.style if isinstance(old, SceneRequest) else ()
        setattr(namespace, self.dest, SceneRequest(items, labels, view, style))


class _Labels(argparse.Action):
    def __call__(self, parser: argparse.ArgumentParser, namespace: argparse.Namespace,
                 values: Any, option_string: str | None = None) -> None:
        old = getattr(namespace, self.dest, None)
        request = old if isinstance(old, SceneRequest) else SceneRequest()
        setattr(namespace, self.dest, dataclasses.replace(request, labels=(*request.labels, str(values))))


class _Verify(argparse.Action):
    """``--verify``, kept in the environment rather than the namespace: every reader of a
    tractogram in this process (and the workers it starts, a cohort's) sees it."""

    def __init__(self, option_strings: Sequence[str], dest: str, **kwargs: Any) -> None:
        super().__init__(option_strings, dest, nargs=0, **kwargs)

    def __call__(self, parser: argparse.ArgumentParser, namespace: argparse.Namespace,
                 values: Any, option_string: str | None = None) -> None:
        os.environ[VERIFY_ENV] = "1"


class _View(argparse.Action):
    def __call__(self, parser: argparse.ArgumentParser, namespace: argparse.Namespace,
                 values: Any, option_string: str | None = None) -> None:
        old = getattr(namespace, self.dest, None)
        request = old if isinstance(old, SceneRequest) else SceneRequest()
        setattr(namespace, self.dest, dataclasses.replace(request, view=str(values)))


class _Style(argparse.Action):
    """``--fibers`` / ``--clip``: one ``[style]`` key of the scene's request."""

    def __call__(self, parser: argparse.ArgumentParser, namespace: argparse.Namespace,
                 values: Any, option_string: str | None = None) -> None:
        old = getattr(namespace, self.dest, None)
        request = old if isinstance(old, SceneRequest) else SceneRequest()
        key = str(option_string).lstrip("-")
        style = (*((k, v) for k, v in request.style if k != key), (key, str(values)))
        setattr(namespace, self.dest, dataclasses.replace(request, style=style))


def add_style_arguments(parser: argparse.ArgumentParser, dest: str = "scene",
                        keys: Sequence[str] = tuple(OVERRIDES)) -> None:
    """``--fibers`` and ``--clip`` (the scene's ``[style]`` keys of those names) on one parser."""
    helps = {"fibers": "draw the streamlines as lines, their end points as dots on the surface, or both "
                       "(default: the scene's [style] fibers, else lines)",
             "clip": "in selection mode draw a selected fiber whole (none), only inside the regions, or "
                     "between its first and last point in them (default: the scene's [style] clip)"}
    for key in keys:
        parser.add_argument(f"--{key}", dest=dest, action=_Style, choices=OVERRIDES[key],
                            default=argparse.SUPPRESS, help=helps[key])


def merge_scene_items(args: argparse.Namespace, extra: Sequence[str]) -> bool:
    """Scene items that argparse left over, appended to the command's scene (True if taken).

    Why: the scene positional (``nargs='*'``) takes the files before the first option, so
    ``explore T1.nii.gz --labels aparc+aseg.mgz tracts.tck`` left ``tracts.tck`` unrecognized;
    argparse's intermixed parsing does not work with subcommands. Options left over are not
    taken (argparse's own error follows)."""
    if not extra or any(item.startswith("-") for item in extra):
        return False
    for dest, request in vars(args).items():  # the one scene a command has (add_scene_arguments)
        if isinstance(request, SceneRequest):
            items = () if request.items == ("sample",) else request.items
            setattr(args, dest, dataclasses.replace(request, items=(*items, *extra)))
            return True
    return False


def add_scene_arguments(parser: argparse.ArgumentParser, dest: str = "scene",
                        default: Sequence[str] = ("sample",), nargs: str = "*", view: bool = False) -> None:
    """The scene positional and ``--labels`` (and ``--view`` and the style keys ``--fibers``,
    ``--clip`` with ``view``: the commands that draw the scene) on one parser."""
    parser.add_argument(dest, nargs=nargs, default=SceneRequest(tuple(default)), action=_SceneItems,
                        metavar="SCENE", help=SCENE_HELP)
    parser.add_argument("--labels", dest=dest, action=_Labels, metavar="FILE", default=argparse.SUPPRESS,
                        help=LABELS_HELP)
    parser.add_argument("--verify", action=_Verify, default=argparse.SUPPRESS,
                        help="hash every byte of each tractogram before using its cache entry (an edit "
                             "that keeps a file's size and mtime is otherwise not seen)")
    if view:
        parser.add_argument("--view", dest=dest, action=_View, choices=VIEWS, default=argparse.SUPPRESS,
                            help="start from this view, framed to fit what is shown (default: oblique for "
                                 "data files, the scene's own start view for a TOML scene or the sample)")
        add_style_arguments(parser, dest)
