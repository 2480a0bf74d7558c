"""``touchframe bench scale`` at a CI size: every key the issue asks for, ratios and goals."""

from __future__ import annotations

import pytest

from touchframe.commands.bench.scale import GOALS, _sizes, bench_scale, format_report
from touchframe.console import UserError

KEYS = {"load_s", "nibabel_load_s", "index_s", "peak_rss_mb", "nibabel_rss_mb", "gpu_mb", "still_frame_ms",
        "moving_frame_ms", "query_ms_median", "baseline_still_ms", "baseline_moving_ms", "index_warmup_s",
        "first_open_anon_mb", "first_open_file_mb", "second_open_anon_mb", "second_open_file_mb",
        "second_open_first_frame_s", "nibabel_anon_mb"}


@pytest.mark.gl
def test_bench_scale_reports_every_key_at_20000_streamlines(tmp_path):
    result = bench_scale([20_000], (160, 120), runs=1, folder=str(tmp_path))
    (row,) = result["rows"]
    assert set(row) >= KEYS and row["streamlines"] == row["nibabel_streamlines"] == 20_000
    assert all(row[k] > 0 for k in KEYS)
    assert set(row["goals"]) == set(GOALS) == set(row["ratios"])
    assert row["goals"]["query_ms_median"] and row["goals"]["second_open_first_frame_s"]
    assert GOALS["query_ms_median"] == 100 and GOALS["moving_query_ms_median"] == 16
    assert row["ratios"]["first_open_over_nibabel"] == row["load_s"] / row["nibabel_load_s"]
    assert row["drawn_streamlines"] < 20_000  # a display subset, not everything
    assert row["second_open_mapped"] and row["second_open_index_mapped"]  # from the cache, no build
    assert list(tmp_path.iterdir()) == []  # the .tck is removed
    text = format_report(result)
    assert "N = 20000 streamlines" in text and "nibabel" in text and "of our load" in text
    # ok or MISSED printed for every goal
    assert text.count("(ok") + text.count("(MISSED") == len(GOALS)


def test_sizes_are_checked():
    assert _sizes("1000,20000") == [1000, 20000]
    for bad in ("x", "0", ""):
        with pytest.raises(UserError):
            _sizes(bad)
