"""The input benchmark runs, reports what it measured, and its trade curve behaves."""

from __future__ import annotations

import json

from touchframe.commands.bench.input import RETAIN_MS, retain_trade
from touchframe.commands.bench.touch_streams import labelled_lifts, long_session
from touchframe.events import DOWN, UP


def test_bench_input_json_reports_rate_and_size(cli):
    result = cli("bench", "input", "--events", "5000", "--runs", "1", "--json")
    assert result.returncode == 0, result.stderr
    report = json.loads(result.stdout)
    assert report["events"] == 5000
    assert report["events_per_s"] > 0
    assert report["baseline_s"] < report["pipeline_s"] < report["full_s"]
    assert [row["retain_ms"] for row in report["retain_trade"]] == list(RETAIN_MS)


def test_bench_input_rejects_silly_sizes_with_one_line(cli):
    result = cli("bench", "input", "--events", "10")
    assert result.returncode == 2
    assert result.stderr.count("\n") == 1 and "Traceback" not in result.stderr


def test_long_session_is_deterministic_and_two_touch():
    a, b = long_session(20_000), long_session(20_000)
    assert a == b and len(a) == 20_000
    # both fingers are down for a large part of the log (the costly case)
    down, both = set(), 0
    for c in a:
        if c.type == DOWN:
            down.add(c.id)
        elif c.type == UP:
            down.discard(c.id)
        both += len(down) == 2
    assert both > 0.4 * len(a)


def test_retain_trade_curve():
    rows = retain_trade(episodes=150)
    broken = [r["broken"] for r in rows]
    assert broken[0] == rows[0]["accidental_lifts"] == 150  # no retain: every lift breaks
    assert broken == sorted(broken, reverse=True)  # longer retain never breaks more
    assert broken[-1] <= 0.05 * 150
    for row in rows:
        # a real release pays exactly the retain time, as the hold says
        if row["release_latency_ms"] is not None:
            assert abs(row["release_latency_ms"] - row["retain_ms"]) < 1e-6
    merged = [r["merged_with_next_touch"] for r in rows]
    assert merged == sorted(merged)  # and merges more real releases with the next touch


def test_labelled_lifts_labels_match_the_samples():
    contacts, labels = labelled_lifts(10)
    ups = {c.t for c in contacts if c.type == UP}
    assert len(labels) == 20 and all(t in ups for t, _ in labels)
