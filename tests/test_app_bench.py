"""``touchframe bench app --json``: a real window replaying the tour, the numbers it promises."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import pytest
from conftest import ROOT

pytestmark = [pytest.mark.display, pytest.mark.gl]


def test_bench_app_json_has_latency_fps_and_where_the_time_goes():
    env = dict(os.environ, SDL_VIDEODRIVER="offscreen")
    result = subprocess.run([sys.executable, "-m", "touchframe", "bench", "app", "--json", "--seconds", "2.5",
                             "--size", "440x360"], cwd=ROOT, env=env, capture_output=True, text=True,
                            timeout=120)
    assert result.returncode == 0, result.stderr[-2000:]
    out = json.loads(result.stdout.strip().splitlines()[-1])
    assert out["rc"] == 0 and out["size"] == [440, 360] and out["moving_scale"] == 0.5
    # the tour's first touch (0.5 s) and its translate (0.88 s) fall inside 2.5 s: frames show them
    assert out["samples"]["latency"] >= 1 and out["frames"] >= 2
    assert 0 < out["latency_ms_median"] < 10_000
    assert out["fps_median"] is None or out["fps_median"] > 0  # None: no two changing frames in a row
    # the time of a frame is its parts; input is cheap next to it
    assert out["render_ms_median"] > 0 and out["blit_ms_median"] > 0
    assert out["render_ms_median"] <= out["frame_ms_median"]
    assert out["pipeline_ms_median"] < out["render_ms_median"]
    assert 0 < out["first_frame_s"] <= out["full_detail_s"]
