"""``touchframe bench input``: throughput of the interaction core, and the retain-touch trade.

Throughput: the same long two-touch log (``synth.long_session``) is pushed through
  1. a baseline loop that only unpacks each sample (the floor of any per-event Python work),
  2. the input pipeline alone,
  3. pipeline + gesture machine + scene updates (what a replay or the app does per event),
  4. the same on a five-person, ten-contact log (``synth.five_people``) with collaboration on
     (pipeline, people, one machine each, holds, scene),
``--runs`` times each; medians are reported, and the ratio to the baseline, because absolute
times on a shared 2-core machine drift from run to run while the ratio barely does.

Retain trade: ``synth.labelled_lifts`` episodes replayed with retain times 0-200 ms;
for each, how many accidental lifts broke a gesture, how many real releases were wrongly
merged with the next touch, and the latency a real release pays (its ``up`` is held).
"""

from __future__ import annotations

import argparse
import bisect
import statistics
import time
from dataclasses import replace
from typing import Any

from touchframe.commands.bench import add_runs_and_json
from touchframe.commands.bench.touch_streams import five_people, labelled_lifts, long_session
from touchframe.console import UserError, print_json
from touchframe.events import UP, Contact
from touchframe.pipeline import Pipeline
from touchframe.replay import Session
from touchframe.scene import Scene
from touchframe.settings import Settings
from touchframe.touch_surface import Surface

BOARD = Surface(1920, 1080, 1150.0, 650.0)
WALL = Surface(3840, 1440, 4000.0, 1500.0)
"""The five-person log's wall: a ten-point screen, collaboration on."""
RETAIN_MS = (0, 20, 40, 60, 80, 100, 120, 150, 200)


def _baseline(contacts: list[Contact]) -> None:
    n = 0
    for c in contacts:
        _t, _, _, x, y, _user = c
        if x > y:
            n += 1


def _pipeline_only(contacts: list[Contact]) -> None:
    p = Pipeline(Settings(), BOARD)
    push = p.push
    for c in contacts:
        push(c)


def _full(contacts: list[Contact]) -> None:
    s = Session(Settings(), BOARD, Scene(aspect=BOARD.aspect))
    push = s.push
    for c in contacts:
        push(c)


def _full_5users(contacts: list[Contact]) -> None:
    s = Session(Settings(), WALL, Scene(aspect=WALL.aspect), 10, collaborate=True)
    push = s.push
    for c in contacts:
        push(c)


def _median_seconds(fn, contacts: list[Contact], runs: int) -> float:
    times = []
    for _ in range(runs):
        start = time.perf_counter()
        fn(contacts)
        times.append(time.perf_counter() - start)
    return statistics.median(times)


def throughput(events: int, runs: int) -> dict[str, Any]:
    contacts = long_session(events)
    result: dict[str, Any] = {"events": len(contacts), "runs": runs}
    for name, fn in (("baseline", _baseline), ("pipeline", _pipeline_only), ("full", _full)):
        seconds = _median_seconds(fn, contacts, runs)
        result[f"{name}_s"] = seconds
        result[f"{name}_events_per_s"] = len(contacts) / seconds
    result["events_per_s"] = result["full_events_per_s"]
    result["full_over_baseline"] = result["full_s"] / result["baseline_s"]
    crowd = five_people(events)  # in the same run: the machine's drift cancels in the ratio
    base = _median_seconds(_baseline, crowd, runs)
    result["baseline_5users_s"] = base
    result["full_5users_s"] = _median_seconds(_full_5users, crowd, runs)
    result["full_over_baseline_5users"] = result["full_5users_s"] / base
    return result


def retain_trade(episodes: int = 400) -> list[dict[str, Any]]:
    contacts, labels = labelled_lifts(episodes)
    rows = []
    for ms in RETAIN_MS:
        settings = replace(Settings(), retain_s=ms / 1000.0)
        p = Pipeline(settings, BOARD)
        ups: list[float] = []
        for c in contacts:
            ups.extend(e.t for e in p.push(c) if e.type == UP)
        ups.extend(e.t for e in p.tick(contacts[-1].t + 10.0) if e.type == UP)
        ups.sort()
        broken = merged = 0
        latencies = []
        accidental = releases = 0
        for t, label in labels:
            i = bisect.bisect_left(ups, t - 1e-9)
            nxt = ups[i] if i < len(ups) else float("inf")
            if label == "accidental":
                accidental += 1
                broken += nxt < t + 0.25
            else:
                releases += 1
                if nxt - t <= settings.retain_s + 1e-6:
                    latencies.append(nxt - t)
                else:
                    merged += 1
        rows.append({"retain_ms": ms, "accidental_lifts": accidental, "broken": broken,
                     "releases": releases, "merged_with_next_touch": merged,
                     "release_latency_ms": 1000.0 * statistics.median(latencies)
                     if latencies else None})
    return rows


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--events", type=int, default=1_000_000, help="log length (default 10^6)")
    add_runs_and_json(parser, 5)


def run(args: argparse.Namespace) -> int:
    if args.events < 1000 or args.runs < 1:
        raise UserError("bench input needs --events >= 1000 and --runs >= 1")
    result = throughput(args.events, args.runs)
    trade = retain_trade()
    if args.json:
        print_json({**result, "retain_trade": trade, "retain_default_ms": Settings().retain_s * 1e3})
        return 0
    n = result["events"]
    print(f"touchframe bench input: {n} raw samples (two-touch session at 200 Hz, "
          f"{n / 400:.0f} s of wall time), median of {args.runs} runs")
    print(f"  {'stage':<34}{'median s':>10}{'events/s':>14}{'x baseline':>12}")
    for name, label in (("baseline", "baseline (unpack only)"), ("pipeline", "input pipeline"),
                        ("full", "pipeline + gestures + scene")):
        print(f"  {label:<34}{result[name + '_s']:>10.3f}{result[name + '_events_per_s']:>14,.0f}"
              f"{result[name + '_s'] / result['baseline_s']:>12.1f}")
    print(f"  {'five people, ten contacts (full)':<34}{result['full_5users_s']:>10.3f}"
          f"{n / result['full_5users_s']:>14,.0f}{result['full_over_baseline_5users']:>12.1f}")
    goal = "meets" if result["events_per_s"] >= 100_000 else "MISSES"
    print(f"  -> {result['events_per_s']:,.0f} events/s {goal} the 100,000 events/s goal "
          f"(a 200 Hz two-touch board sends 400/s)")
    print()
    print(f"Retain-touch trade ({trade[0]['accidental_lifts']} labelled accidental lifts, "
          f"log-normal gaps, median 40 ms; {trade[0]['releases']} real releases, each followed "
          f"by a touch nearby after 0.15-1 s):")
    print(f"  {'retain ms':>9}{'broken gestures':>17}{'wrong merges':>14}{'release latency ms':>20}")
    default_ms = Settings().retain_s * 1000.0
    for row in trade:
        mark = "  <- default" if abs(row["retain_ms"] - default_ms) < 1e-9 else ""
        lat = row["release_latency_ms"]
        print(f"  {row['retain_ms']:>9}{row['broken']:>17}{row['merged_with_next_touch']:>14}"
              f"{(f'{lat:.0f}' if lat is not None else '-'):>20}{mark}")
    return 0
