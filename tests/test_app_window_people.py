"""A multi-user log replayed in a real kivy window (SDL offscreen, llvmpipe): every person's
touch marks on screen at once, each in their own pattern, the refused one struck through.

``moving_scale=1``: the window shows frames at its own size during a gesture too, so a mark's
pixels are the overlay's (at 0.5 they are drawn half size and stretched).

``people_camera_conflict``: user 1 translates from the left edge while user 2's trackball in
the middle (0.9-2.2 s) is refused (user 1 holds the camera). At 1.5 s both have a finger down.
The finger positions come from the same replay through the core (``Session``), so the check
is on the pixels at the fingers, not on numbers copied here.
"""

from __future__ import annotations

import json

import numpy as np
import pytest
from conftest import RECORDINGS
from test_app_window import WATCH
from test_overlay_people import CONFLICT, ink_of, pattern_seen, replay_to, ring_stats, struck
from window_rig import run_offscreen

from renderers.png import read_png

pytestmark = [pytest.mark.display, pytest.mark.gl]

W, H = 640, 240  # the wall's 4 x 1.5 m
T = 1.5
CHILD = WATCH + """
rc = run_window(ExploreOptions(replay=sys.argv[1], size=({w}, {h}), speed=2.0, snapshots=({t},),
                               moving_scale=1.0, snapshot_dir=sys.argv[2], quit_after_replay=True,
                               observer=Watch(lambda app: None)))
print(json.dumps({{"rc": rc}}))
"""


@pytest.fixture(scope="module")
def shot(tmp_path_factory):
    folder = tmp_path_factory.mktemp("people")
    result = run_offscreen(["-c", CHILD.format(w=W, h=H, t=T), str(CONFLICT), str(folder)], timeout=120)
    image, _ = read_png((folder / f"snap-{T:06.2f}.png").read_bytes())
    scene = json.loads((folder / f"snap-{T:06.2f}.json").read_text())
    return json.loads(result.stdout.strip().splitlines()[-1]), image, scene


def test_the_replay_ends_cleanly(shot):
    status, _, _ = shot
    assert status == {"rc": 0}


def test_each_persons_marks_at_their_fingers_in_their_pattern(shot):
    _, image, scene = shot
    assert image.shape == (H, W, 3)
    assert CONFLICT.parent == RECORDINGS
    ov = replay_to(T).overlay()
    assert [p.user for p in (ov, *ov.others)] == [1, 2]
    first, second = ((p.fingers[0][0] * W, p.fingers[0][1] * H) for p in (ov, *ov.others))
    ink = ink_of(image)
    assert ring_stats(ink, first)["on"][0] > 0.9  # user 1: a solid ring (its edge icon beside it)
    assert pattern_seen(ring_stats(ink, second)) == "dashed"  # user 2, over the brain
    assert struck(ink, second) > 0.9 and struck(ink, first) == 0.0  # the refused trackball
    assert scene["camera"]["rotation"] == [1.0, 0.0, 0.0, 0.0]  # and it turned nothing
    assert np.any(ink[:, :W // 4]) and np.any(ink[:, W // 2:])
