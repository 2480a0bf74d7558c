"""``touchframe bench app --json``: a real window replaying the tour, the numbers it promises."""

from __future__ import annotations

import gc
import weakref

import numpy as np
import pytest
from window_rig import last_json, run_offscreen

from touchframe.camera import Camera
from touchframe.commands.bench.app import FrameNumbers, TickGaps, shader_cache_dir
from touchframe.commands.explorer.loop import Snapshot
from touchframe.commands.explorer.worker import Rendered
from touchframe.gestures.overlay import Overlay
from touchframe.scene import Scene


def _rendered(seq: int, input_t: float | None) -> Rendered:
    scene = Scene(camera=Camera(zoom=1.0 + seq / 10))  # a new state per seq
    snap = Snapshot(0.0, seq, scene, Overlay("Idle", (0.05, 0.05)), "Idle", input_t)
    return Rendered(snap, np.zeros((720, 880, 3), np.uint8), (880, 720), "full detail", 0.0, 0.2,
                    {"select": 0.0, "render": 0.15, "hints+read": 0.05})


def test_frame_numbers_keep_the_numbers_not_the_frames():
    numbers, images = FrameNumbers(), []
    # (seq, newest input behind it, time on screen): a gesture (new states in a row), a still frame
    for seq, input_t, shown in ((1, None, 1.0), (2, 1.05, 1.2), (3, 1.25, 1.45), (3, 1.25, 1.6),
                                (4, 1.7, 1.9)):
        rendered = _rendered(seq, input_t)
        images.append(weakref.ref(rendered.image))
        numbers.add(rendered, shown, 0.001)
    del rendered
    gc.collect()
    assert all(ref() is None for ref in images)  # no image outlives its frame
    assert numbers.frames == 5
    assert numbers.latencies == pytest.approx([0.15, 0.2, 0.2])  # new states after the first
    assert numbers.intervals == pytest.approx([0.2, 0.25])  # a new state right after a new one
    assert numbers.frame_s == [0.2] * 5 and numbers.blit_s == [0.001] * 5
    assert numbers.parts["render"] == [0.15] * 5 and numbers.parts["hints+read"] == [0.05] * 5
    assert numbers.still_s == [0.2] * 5  # full detail, still, the window's size (None: any)


def test_a_preview_counts_for_its_state_an_overlay_change_does_not():
    numbers = FrameNumbers((880, 720))
    first = _rendered(1, None)
    numbers.add(first, 1.0, 0.001)
    moved = _rendered(2, 1.05).snapshot
    numbers.add_preview(moved, 1.07)  # the frame moved in 2-D to the new camera
    overlay_only = Snapshot(0.0, 3, moved.scene, Overlay("Translate", (0.05, 0.05)), "Translate", 1.1)
    numbers.add_preview(overlay_only, 1.12)
    assert numbers.previews == 1 and numbers.latencies == pytest.approx([0.02])
    numbers.add(_rendered(2, 1.05), 1.3, 0.001)  # the real frame of the state already shown
    assert numbers.latencies == pytest.approx([0.02]) and numbers.frames == 2


def test_tick_gaps_count_a_gap_as_busy_only_when_the_render_thread_draws_at_both_ends():
    gaps = TickGaps()
    for wall, busy in ((0.0, False), (0.016, False), (0.032, True), (0.082, True), (0.182, True),
                       (0.199, False)):
        gaps.render_busy = busy
        gaps.tick(wall)
    assert gaps.idle == pytest.approx([0.016, 0.016, 0.017])  # a gap with a waiting end is idle
    assert gaps.busy == pytest.approx([0.05, 0.1])
    numbers = gaps.numbers()
    assert numbers["tick_hz_median"] == pytest.approx(13.3)  # 1 / median(50, 100 ms)
    assert numbers["tick_gap_ms_median"] == pytest.approx(75.0)
    assert numbers["tick_gap_ms_p90"] == pytest.approx(50.0)  # index int(0.9 * 1) of the sorted gaps
    assert numbers["tick_hz_idle"] == pytest.approx(62.5)
    assert TickGaps().numbers() == {"tick_hz_median": None, "tick_gap_ms_median": None,
                                    "tick_gap_ms_p90": None, "tick_hz_idle": None}


def test_the_bench_says_where_mesa_keeps_its_shaders_or_that_it_keeps_none(tmp_path, monkeypatch):
    for key in ("MESA_SHADER_CACHE_DISABLE", "MESA_GLSL_CACHE_DISABLE", "MESA_GLSL_CACHE_DIR"):
        monkeypatch.delenv(key, raising=False)
    monkeypatch.setenv("MESA_SHADER_CACHE_DIR", str(tmp_path / "mesa"))
    assert shader_cache_dir() == str(tmp_path / "mesa")  # not made yet: its writable parent will do
    monkeypatch.delenv("MESA_SHADER_CACHE_DIR")
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    assert shader_cache_dir() == str(tmp_path / "mesa_shader_cache")
    monkeypatch.setenv("MESA_SHADER_CACHE_DISABLE", "true")
    assert shader_cache_dir() is None


@pytest.mark.display
@pytest.mark.gl
def test_bench_app_json_has_latency_fps_and_where_the_time_goes():
    out = last_json(run_offscreen(["-m", "touchframe", "bench", "app", "--json", "--seconds", "2.5",
                                   "--size", "440x360"], timeout=120))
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
    # the stages of a frame, both threads; the still frame measured in the same run
    breakdown = out["breakdown_ms"]
    assert {"input", "scene", "readback", "hints", "blit", "wait", "pass:gbuffer"} <= set(breakdown)
    assert out["still_frame_ms"] is None or out["still_frame_ms"] > 0
    # the window's ticks while the render thread draws (the GIL): a rate and its gaps
    assert out["samples"]["tick_gaps_busy"] >= 3  # the tour's first gesture is drawn in 2.5 s
    assert out["tick_hz_median"] == pytest.approx(1000 / out["tick_gap_ms_median"], abs=0.1)
    assert 0 < out["tick_gap_ms_median"] < 10_000 and 0 < out["tick_gap_ms_p90"] < 10_000
    assert out["start_ms"]["render"] > 0 and set(out["start_ms"]) == {"load", "prepare", "render"}


def test_the_bench_states_issue_23s_goals_against_its_own_still_frame():
    from touchframe.commands.bench.app import goals

    met = goals({"still_frame_ms": 200.0, "latency_ms_median": 40.0, "latency_ms_p90": 190.0,
                 "fps_median": 25.0, "first_frame_s": 0.6})
    assert {k: g["met"] for k, g in met.items()} == dict.fromkeys(met, True)
    assert met["latency_median_over_still"]["value"] == 0.2 and met["fps_over_still_rate"]["value"] == 5.0
    missed = goals({"still_frame_ms": 100.0, "latency_ms_median": 60.0, "latency_ms_p90": 120.0,
                    "fps_median": 15.0, "first_frame_s": 1.5})
    assert {k: g["met"] for k, g in missed.items()} == {
        "latency_median_over_still": False, "latency_p90_over_still": False,
        "fps_over_still_rate": False, "latency_ms_median": False, "fps_median": False,
        "first_frame_s": False}
    unknown = goals({"still_frame_ms": None, "latency_ms_median": 5.0, "latency_ms_p90": None,
                     "fps_median": None, "first_frame_s": None})
    assert unknown["latency_median_over_still"]["met"] is None and unknown["latency_ms_median"]["met"] is True
