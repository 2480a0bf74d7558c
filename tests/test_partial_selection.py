"""Selection in saved and replayed states, and partial selection (``[style] clip``): a
``replay --final`` state in selection mode draws only the fibers its regions select, and
``clip = "inside" | "between"`` draws only their parts in or between the regions; the pictures
are checked pixel by pixel."""

from __future__ import annotations

import numpy as np
import pytest

import touchframe
from touchframe.data.from_toml import sample_path
from touchframe.view_framing import view_rotation

FOLDER = sample_path().parent
MASK, ARCUATE = FOLDER / "brain_mask.nii.gz", FOLDER / "af_l.trk"
SIZE = (160, 120)
OBLIQUE = {"rotation": list(view_rotation("oblique")), "pan": [0.0, 0.0], "zoom": 1.3}


def _state(selection: bool, *boxes: tuple[tuple[float, float, float], float]) -> dict:
    return {"camera": OBLIQUE, "selection_mode": selection,
            "boxes": [{"center": list(c), "size": [s, s, s]} for c, s in boxes]}


def _dark(picture: np.ndarray) -> np.ndarray:
    return (picture < 100).all(axis=2)


EMPTY = ((60.0, -100.0, 70.0), 4.0)
"""A box no arcuate streamline reaches."""
THROUGH = ((-37.0, -35.0, 27.0), 12.0)
"""A box in the middle of the arcuate: some streamlines pass it, others not."""


def _fiber_ink(picture: np.ndarray, anatomy: np.ndarray) -> np.ndarray:
    """Where the fibers (lines and dots) change the anatomy's picture of the same state."""
    return np.abs(picture.astype(int) - anatomy).max(axis=2) > 40


STATES = {"all": _state(False), "none": _state(True, EMPTY, EMPTY), "some": _state(True, THROUGH, THROUGH)}


@pytest.fixture(scope="module")
def pictures():
    """Per state: (the anatomy alone, with the arcuate): the boxes are drawn in both."""
    return {name: tuple(touchframe.render(items, size=SIZE, camera=camera, fibers="both")
                        for items in ([MASK], [MASK, ARCUATE]))
            for name, camera in STATES.items()}


@pytest.mark.gl
def test_a_saved_selection_draws_only_the_selected_fibers(pictures):
    every, nothing, some = (_fiber_ink(with_fibers, anatomy).sum()
                            for anatomy, with_fibers in (pictures[k] for k in ("all", "none", "some")))
    assert every > 300  # the arcuate, lines and dots, where the cut opens the brain
    assert nothing == 0  # nothing selected: no line, no dot
    assert 50 < some < 0.85 * every
