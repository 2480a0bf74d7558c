"""The devices benchmark runs end to end on small streams and reports what it measured."""

from __future__ import annotations

import json

from touchframe.commands.bench.devices import HID_CASES, fixture


def test_bench_devices_json_has_every_rate(cli):
    result = cli("bench", "devices", "--reports", "500", "--runs", "1", "--json")
    assert result.returncode == 0, result.stderr
    report = json.loads(result.stdout)
    assert (report["reports"], report["runs"]) == (500, 1)
    for key in ("hid_reports_per_s", "hid_parallel10_reports_per_s", "serial_packets_per_s"):
        assert report[key] > 0
    assert report["hid_reports_per_s"] == report["hid_smart"]["reports_per_s"]
    for key, _, fingers, _ in HID_CASES:
        case = report[f"hid_{key}"]
        assert case["reports"] == 500 and case["fingers"] == fingers
        assert case["report_bytes"] > 0 and case["baseline_reports_per_s"] > 0
        assert case["decode_over_baseline"] > 1  # decoding costs more than slicing


def test_bench_devices_text_names_sizes_and_the_goal(cli):
    result = cli("bench", "devices", "--reports", "300", "--runs", "1")
    assert result.returncode == 0, result.stderr
    assert "SMART" in result.stdout and "1334-byte descriptor" in result.stdout
    assert "packets/s" in result.stdout and "Goal >= 100,000" in result.stdout


def test_bench_devices_rejects_silly_sizes_with_one_line(cli):
    result = cli("bench", "devices", "--reports", "5")
    assert result.returncode == 2
    assert result.stderr.count("\n") == 1 and "Traceback" not in result.stderr


def test_the_packaged_smart_fixture_is_found_in_the_package():
    from devices.hid import fixture as fixture_by_path

    data = fixture("smart_0b8c_0092.rdesc.hex")
    assert len(data) == 1334
    assert data == fixture_by_path("smart")  # the file tests/test_hid_descriptor.py pins
