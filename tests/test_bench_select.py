"""``touchframe bench select`` runs end to end, reports what it measured, refuses silly sizes."""

from __future__ import annotations

import json


def test_bench_select_json_reports_the_measurements(cli):
    result = cli("bench", "select", "--streamlines", "2000", "--runs", "1", "--json")
    assert result.returncode == 0, result.stderr
    report = json.loads(result.stdout)
    for key in ("streamlines", "build_s", "query_ms_median", "bruteforce_ms_median", "selected",
                "speedup", "index_mb", "query_cold_ms_median", "agrees", "vertex_only", "goals"):
        assert key in report, key
    assert report["streamlines"] == 2000
    assert 50 * 2000 <= report["points"] <= 150 * 2000
    assert report["agrees"] is True
    assert report["build_s"] > 0 and report["query_ms_median"] > 0
    assert report["bruteforce_ms_median"] > report["query_ms_median"]
    v = report["vertex_only"]
    assert v["missed_1mm"] >= 0 and v["missed_5mm"] >= 0
    assert v["selected_1mm"] + v["missed_1mm"] == report["selected"]
    c = report["clipped"]
    assert c["mode"] == "between" and c["agrees"] is True and c["pieces"] <= c["selected"]
    assert c["clip_ms_median"] > 0 and c["reference_ms"] > c["clip_ms_median"]


def test_bench_select_text_output(cli):
    result = cli("bench", "select", "--streamlines", "500", "--runs", "1")
    assert result.returncode == 0, result.stderr
    out = result.stdout
    assert "brute force" in out and "vertex-only" in out and "clipped (between)" in out


def test_bench_select_rejects_silly_sizes_with_one_line(cli):
    for args in (("--streamlines", "10"), ("--streamlines", "1000", "--runs", "0")):
        result = cli("bench", "select", *args)
        assert result.returncode == 2
        assert result.stderr.count("\n") == 1 and "Traceback" not in result.stderr
