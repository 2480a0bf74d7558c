"""``touchframe bench devices``: decoded HID reports per second, and serial packets per second.

Three streams, each built before the clock starts and decoded ``--runs`` times (medians):

1. the real SMART board descriptor (``devices/hid/fixtures/smart_0b8c_0092.rdesc.hex``) with
   two fingers, the board's usual load: ``hid_reports_per_s``, the number the goal
   (>= 100 000 reports/s on one core) is about;
2. a parallel-mode 10-finger descriptor (Ilitek 222a:0015, all ten fingers in every report),
   the worst case of one report per frame;
3. the two-finger W8001 serial stream (``devices.serial.bench_packets``: framer + decoder).

Each HID figure comes with a same-run baseline — a loop that only slices every report, the
floor of any per-report Python work — and the ratio to it, because absolute rates on a
shared 2-core machine drift from run to run while the ratio barely does.
"""

from __future__ import annotations

import argparse
import statistics
import time
from collections.abc import Callable
from importlib.resources import files
from typing import Any

from touchframe.commands.bench import add_runs_and_json
from touchframe.console import UserError, print_json

HID_CASES = (
    # key, fixture, fingers, what
    ("smart", "smart_0b8c_0092.rdesc.hex", 2, "SMART 0b8c:0092, 2 fingers"),
    ("parallel10", "ilitek_222a_0015.rdesc.hex", 10, "Ilitek 222a:0015 parallel mode, 10 fingers"),
)
GOAL_REPORTS_PER_S = 100_000


def fixture(name: str) -> bytes:
    """A descriptor from ``devices/hid/fixtures`` (inside the package, so installs have it)."""
    from devices.hid.descriptor import parse_hex

    return parse_hex((files("devices.hid") / "fixtures" / name).read_text(encoding="utf-8"))


def _baseline(reports: list[bytes]) -> float:
    """Reports per second of a loop that only slices each report (no decoding at all)."""
    start = time.perf_counter()
    for report in reports:
        report[1:]
    elapsed = time.perf_counter() - start
    return len(reports) / elapsed if elapsed > 0 else float("inf")


def _median(measure: Callable[[], float], runs: int) -> float:
    return statistics.median(measure() for _ in range(runs))


def hid_case(fixture_name: str, fingers: int, reports: int, runs: int) -> dict[str, Any]:
    from devices.hid.digitizer import bench_reports, make_stream

    rdesc = fixture(fixture_name)
    stream = make_stream(rdesc, reports, fingers)
    rate = _median(lambda: bench_reports(rdesc, stream), runs)
    baseline = _median(lambda: _baseline(stream), runs)
    return {"reports_per_s": rate, "baseline_reports_per_s": baseline,
            "decode_over_baseline": baseline / rate, "reports": len(stream), "fingers": fingers,
            "report_bytes": max(len(r) for r in stream), "descriptor_bytes": len(rdesc)}


def run_benchmarks(reports: int, runs: int) -> dict[str, Any]:
    from devices.serial import bench_packets

    result: dict[str, Any] = {"reports": reports, "runs": runs}
    for key, name, fingers, _ in HID_CASES:
        result[f"hid_{key}"] = hid_case(name, fingers, reports, runs)
    result["hid_reports_per_s"] = result["hid_smart"]["reports_per_s"]
    result["hid_parallel10_reports_per_s"] = result["hid_parallel10"]["reports_per_s"]
    result["serial_packets_per_s"] = _median(lambda: bench_packets(reports), runs)
    result["goal_reports_per_s"] = GOAL_REPORTS_PER_S
    return result


def describe(result: dict[str, Any]) -> list[str]:
    lines = [f"Decoding {result['reports']:,} reports, median of {result['runs']} runs:"]
    for key, _, _, what in HID_CASES:
        case = result[f"hid_{key}"]
        lines.append(f"  HID {what} ({case['descriptor_bytes']}-byte descriptor, "
                     f"{case['report_bytes']}-byte reports): {case['reports_per_s']:,.0f} reports/s "
                     f"= {case['decode_over_baseline']:.1f}x a loop that only slices each report "
                     f"({case['baseline_reports_per_s']:,.0f}/s)")
    lines.append(f"  serial W8001, 2 fingers: {result['serial_packets_per_s']:,.0f} packets/s")
    met = result["hid_reports_per_s"] >= GOAL_REPORTS_PER_S
    lines.append(f"Goal >= {GOAL_REPORTS_PER_S:,} SMART reports/s on one core: "
                 f"{'met' if met else 'NOT met'} on this machine.")
    return lines


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--reports", type=int, default=200_000, help="reports per measurement")
    add_runs_and_json(parser, 5)


def run(args: argparse.Namespace) -> int:
    if args.reports < 100 or args.runs < 1:
        raise UserError("bench devices needs --reports >= 100 and --runs >= 1")
    result = run_benchmarks(args.reports, args.runs)
    if args.json:
        print_json(result)
    else:
        print("\n".join(describe(result)))
    return 0
