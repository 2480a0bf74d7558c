"""The explorer with a tractogram of its own (issue 14): the read reports progress on the
progress line, the selection index builds in the background after the first frame, and a
selection asked for meanwhile waits for that build and is exact."""

from __future__ import annotations

import numpy as np
import pytest

from touchframe.commands.bench.tractogram_synth import synthetic_tractogram
from touchframe.commands.explorer.frames import FrameMaker
from touchframe.commands.explorer.loop import Snapshot
from touchframe.data.from_toml import load_scene
from touchframe.data.tractogram_formats import tck
from touchframe.data.tractogram_formats.tck import write_tck
from touchframe.fibers import index as index_module
from touchframe.fibers.select import select_bruteforce
from touchframe.scene import Box, Scene

pytestmark = pytest.mark.gl
SAMPLE = __import__("pathlib").Path(__file__).resolve().parents[1] / "touchframe" / "sample"


def test_reads_with_progress_then_builds_the_index_behind_the_first_frame(tmp_path, monkeypatch):
    monkeypatch.setattr(tck, "CHUNK_ROWS", 50_000)  # a few progress steps for 20 000 streamlines
    tractogram = synthetic_tractogram(20_000, seed=6, min_points=30, max_points=60)
    write_tck(tmp_path / "whole_brain.tck", tractogram.points, tractogram.offsets)
    spec = load_scene([str(SAMPLE / "brain_mask.nii.gz"), str(tmp_path / "whole_brain.tck")])
    bounds = spec.bounds(include_tractograms=False)
    said: list[str] = []
    maker = FrameMaker(spec, bounds, stages=(2,))
    maker.on_progress = said.append
    maker.open()
    try:
        maker.prepare_next()
        reads = [s for s in said if s.startswith("reading whole_brain.tck")]
        assert reads[0].endswith(": 0 %") and reads[-1].endswith(": 100 %") and len(reads) > 3
        name = maker.render_scene.fibers[0].name
        assert name not in maker._indexes  # nothing built before the first frame
        scene = Scene(bounds=bounds, aspect=4 / 3)
        maker.frame(Snapshot(0.0, 0, scene, None, "Idle"), (160, 120))
        assert name in maker._indexes  # started behind the first frame
        boxes = (Box((-20.0, -18.0, 18.0), (30.0, 30.0, 30.0)), Box((20.0, -18.0, 18.0), (30.0, 30.0, 30.0)))
        selecting = Scene(bounds=bounds, aspect=4 / 3, boxes=boxes, selection_mode=True)
        state = maker.state(Snapshot(1.0, 1, selecting, None, "Idle"))  # waits for the build if needed
        loaded = spec.tractogram_file(tmp_path / "whole_brain.tck").tractogram
        assert np.array_equal(state.selected[name], select_bruteforce(loaded, list(boxes)))
        maker._index_threads[name].join(30)
        assert maker.index_progress is None and maker._indexes[name].built
        # a big set while a box moves (thresholds scaled down): the display prefix, said once,
        # then exact on release
        monkeypatch.setattr(index_module, "PREFIX_MIN_STREAMLINES", 10_000)
        monkeypatch.setattr(index_module, "PREFIX_STREAMLINES", 4_000)
        exact = state.selected[name]
        said.clear()
        moving = [maker.state(Snapshot(2.0 + i, 2 + i, selecting, None, "MoveBox")) for i in range(2)]
        assert all(np.array_equal(m.selected[name], moving[0].selected[name]) for m in moving)
        assert not (moving[0].selected[name] & ~exact).any() and moving[0].selected[name].sum() < exact.sum()
        assert [s for s in said if "approximate" in s] == [said[0]] and len(said) == 1
        released = maker.state(Snapshot(5.0, 5, selecting, None, "Idle"))
        assert np.array_equal(released.selected[name], exact) and said[-1] == "selection exact"
    finally:
        maker.release()
