"""touchframe bench tradeoffs: the tiny configuration of the runner writes a whole, consistent report."""

from __future__ import annotations

import json

import pytest

from touchframe.atomic import check_out_dir
from touchframe.commands.bench import tradeoffs
from touchframe.commands.bench.report import write
from touchframe.commands.bench.trade import Trade, TradeSpec, num

pytestmark = pytest.mark.gl

KEYS = ["iso_stride", "ssao_samples", "supersampling", "position_bits", "selection", "simplification",
        "display_budget", "retain", "stipples", "anatomy_tone", "hatching", "moving_detail"]


@pytest.fixture(scope="module")
def report(tmp_path_factory):
    out = tmp_path_factory.mktemp("tradeoffs")
    lines: list[str] = []
    result = tradeoffs.run_trades("tiny", lines.append)
    paths = write(result, out)
    return result, out, paths, lines


def _trade(result, key):
    return next(t for t in result["trades"] if t["key"] == key)


def test_every_trade_is_there_in_order_with_progress(report):
    result, _, _, lines = report
    assert [t["key"] for t in result["trades"]] == KEYS
    assert sum(line.startswith("[") for line in lines) == 2 * len(KEYS)
    for t in result["trades"]:
        assert t["status"] == "ok", (t["key"], t["status"])  # every piece installed with the tests
        assert t["rows"] and t["reference"] and t["error"] and t["why_default"]
        assert any(str(r[t["setting"]]) == str(t["default"]) for r in t["rows"]), t["key"]
        assert "n/a" not in t["why_default"], t["key"]  # every number measured


def test_files_json_markdown_and_one_png_per_available_trade(report):
    result, out, paths, _ = report
    ok = [t for t in result["trades"] if t["status"] == "ok"]
    pngs = sorted(p.name for p in out.glob("*.png"))
    assert pngs == sorted(f"{t['key']}.png" for t in ok)
    for name in pngs:
        data = (out / name).read_bytes()
        assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 5000
    assert not list(out.glob(".*.tmp"))
    loaded = json.loads((out / "tradeoffs.json").read_text())
    assert loaded["format"] == "touchframe-tradeoffs" and loaded["mode"] == "tiny"
    assert [t["key"] for t in loaded["trades"]] == KEYS
    md = (out / "report.md").read_text()
    for i, t in enumerate(result["trades"], 1):
        assert f"## {i}. {t['title']}" in md
        if t["status"] == "ok":
            assert f"]({t['key']}.png)" in md
            assert t["why_default"] in md
        else:
            assert t["status"] in md
    assert len(paths) == len(pngs) + 2


def test_iso_stride_errors_grow_with_the_stride(report):
    t = _trade(report[0], "iso_stride")
    strides = sorted({r["stride"] for r in t["rows"]})
    assert strides[:2] == [1, 2]
    for volume in ("sphere32", "torus32"):
        rows = sorted((r for r in t["rows"] if r["volume"] == volume), key=lambda r: r["stride"])
        errors = [r["error_mean_mm"] for r in rows]
        assert errors == sorted(errors) and 0 < errors[0] < 0.05, (volume, errors)
        assert [r["triangles"] for r in rows] == sorted((r["triangles"] for r in rows), reverse=True)
    if 3 not in strides:
        assert "Stride 3 is not measured" in t["why_default"]


def test_ssao_against_the_ray_traced_reference(report):
    t = _trade(report[0], "ssao_samples")
    rows = {r["samples"]: r for r in t["rows"]}
    assert list(rows) == [4, 8, 16, 32, 64, 256]
    assert rows[256]["self_error"] == 0.0
    for n in (4, 8, 16, 32, 64, 256):
        assert 0.0 <= rows[n]["mae"] < 0.5 and -1.0 <= rows[n]["correlation"] <= 1.0
    assert rows[4]["self_error"] > rows[64]["self_error"]
    assert "ray-traced" in t["reference"]


def test_supersampling_retain_and_selection_go_the_right_way(report):
    result = report[0]
    ss = _trade(result, "supersampling")["rows"]
    assert ss[-1]["error_edges"] < ss[0]["error_edges"]
    assert [r["targets_mb"] for r in ss] == sorted(r["targets_mb"] for r in ss)
    retain = _trade(result, "retain")["rows"]
    assert retain[0]["broken_pct"] == 100.0 and retain[-1]["broken_pct"] < 10.0
    sel = _trade(result, "selection")["rows"]
    assert [r["test"] for r in sel] == ["exact 1 mm", "vertex 1 mm", "exact 5 mm", "vertex 5 mm"]
    assert sel[0]["missed"] == sel[2]["missed"] == 0
    assert sel[1]["missed"] <= sel[3]["missed"]
    bits = {r["bits"]: r for r in _trade(result, "position_bits")["rows"]}
    assert bits["16"]["jaggedness"] > bits["32"]["jaggedness"]


def test_anatomy_tone_follows_the_t1_and_beats_the_linear_map(report):
    """The default window and gamma order the cut's ink by the T1's intensity better than the
    plain min..max linear map, and give white matter more ink than gray matter."""
    t = _trade(report[0], "anatomy_tone")
    rows = {r["setting"]: r for r in t["rows"]}
    base, linear = rows[t["default"]], rows["p0-100 g1"]
    assert base["cells"] > 50 and base["dots"] > 1000
    assert base["spearman"] > 0.5 and base["spearman"] > linear["spearman"], (base, linear)
    assert base["wm_gm"] > 1.5 and base["stipple_ms"] > 0
    assert t["default_ok"] is True, t["why_default"]


def test_hatching_last_draws_its_strokes(report):
    """The last trade, after the stipples timed their pass on the shared context: AO-widened
    strokes lay at least the ink of thin ones for every distance function (a second context made
    and released by a trade once left the shared one drawing without its hatching)."""
    rows = _trade(report[0], "hatching")["rows"]
    thin = {r["distance"]: r["ink"] for r in rows if r["wide_px"] == 0.0}
    wide = {r["distance"]: r["ink"] for r in rows if r["wide_px"] > 0.0}
    assert set(thin) == set(wide) and len(thin) >= 4
    assert all(wide[d] >= thin[d] > 0.0 for d in thin), (thin, wide)
    assert len(set(thin.values())) > 1, thin  # the distance functions draw different strokes


def test_a_trade_that_raises_is_reported_not_fatal():
    def broken(gl, sizes, say):
        raise RuntimeError("half built")

    specs = (TradeSpec("broken", "Broken", broken), next(s for s in tradeoffs.REGISTRY if s.key == "retain"))
    result = tradeoffs.run_trades("tiny", trades=specs)
    first, second = result["trades"]
    assert first == {"key": "broken", "title": "Broken", "status": "failed: RuntimeError: half built",
                     "rows": [], "seconds": first["seconds"]}
    assert second["key"] == "retain" and second["status"] == "ok"


def test_a_trade_with_rows_is_plotted(tmp_path):
    rows = [{"tolerance_mm": tol, "vertices": int(1000 / (1 + 10 * tol)), "max_error_mm": tol,
             "mean_error_mm": tol / 3, "ms_per_frame": 10.0 / (1 + tol)} for tol in (0.0, 0.1, 0.5, 1.0)]
    trade = tradeoffs.simplification_trade(rows, 0.1, "the unsimplified streamlines")
    t = trade.to_json("simplification", "Streamline simplification tolerance")
    assert t["status"] == "ok" and t["default"] == 0.1 and t["default_ok"] is True
    assert "Default 0.1 mm: 500 of 1,000 vertices" in t["why_default"]
    result = {"mode": "tiny", "device": "test", "seconds": 0.0, "trades": [{**t, "seconds": 0.0}]}
    write(result, tmp_path)
    assert (tmp_path / "simplification.png").stat().st_size > 5000
    assert "| **0.100** |" in (tmp_path / "report.md").read_text()


def test_a_number_an_optional_piece_could_not_give_reads_n_a(tmp_path):
    """Without SciPy the brain's stride-2 distance is None (touchframe.commands.bench.isosurface_trade):
    the why, the table and the plot say n/a or '-' instead of crashing on a format string."""
    rows = [{"volume": "brain_mask", "stride": s, "triangles": 1000 // s, "ms": 10.0 / s,
             "error_mean_mm": 0.0 if s == 1 else None, "error_max_mm": 0.0 if s == 1 else None,
             "error_kind": "needs scipy", "area_error_pct": -2.5 * (s - 1), "skimage_ms": None}
            for s in (1, 2)]
    why, ok = tradeoffs._why_stride(rows, 1, brain=True)
    assert "vertices n/a mm (max n/a mm)" in why and ok is True
    assert num(None) == num(float("nan")) == "n/a" and num(1.234, ".1f") == "1.2"
    trade = Trade(knob="k", setting="stride", default=1, time_key="ms", time_label="ms",
                  error_key="error_mean_mm", error_label="mm", reference="r", error="e",
                  columns=[("stride", "stride"), ("error_mean_mm", "mean mm")], rows=rows,
                  why_default=why, default_ok=ok)
    result = {"mode": "tiny", "device": "test", "seconds": 0.0,
              "trades": [{**trade.to_json("iso_stride", "Iso"), "seconds": 0.0}]}
    write(result, tmp_path)
    assert "| 2 | - |" in (tmp_path / "report.md").read_text()
    assert (tmp_path / "iso_stride.png").stat().st_size > 5000


def test_out_that_is_a_file_is_one_line_error(tmp_path, cli):
    target = tmp_path / "report"
    target.write_text("not a folder")
    assert check_out_dir(target) == f"--out {target}: exists and is not a folder"
    assert check_out_dir(tmp_path / "new" / "deeper") is None
    assert check_out_dir(target / "inside") == f"--out {target / 'inside'}: {target} is not a folder"
    r = cli("bench", "tradeoffs", "--quick", "--out", str(target))
    assert r.returncode == 2
    assert r.stderr.strip() == f"touchframe: error: --out {target}: exists and is not a folder"
    assert target.read_text() == "not a folder"


def test_the_command_shows_one_bar_over_the_trades_on_a_terminal(tmp_path, monkeypatch, capsys):
    """``bench tradeoffs`` on a terminal: the bar counts the trades (1/2, 2/2) on stderr and is
    cleared; stdout keeps its one ``wrote`` line."""
    import io

    from touchframe import progress
    from touchframe.commands.main import main

    class Tty(io.StringIO):
        def isatty(self):
            return True

    def broken(gl, sizes, say):
        raise RuntimeError("half built")

    monkeypatch.setattr(tradeoffs, "REGISTRY", (TradeSpec("a", "A", broken), TradeSpec("b", "B", broken)))
    monkeypatch.setattr(progress, "DELAY_S", 0.0)
    stream = Tty()
    monkeypatch.setattr(progress.sys, "stderr", stream)
    assert main(["bench", "tradeoffs", "--tiny", "--out", str(tmp_path / "t")]) == 0
    text = stream.getvalue()
    steps = [part.split("] ")[-1] for part in text.split("\r") if part.startswith("bench tradeoffs [")]
    assert steps == ["1/2 trades", "2/2 trades"] and text.endswith("\r")
    assert capsys.readouterr().out.startswith("touchframe bench tradeoffs (tiny")


def test_moving_detail_measures_each_knob_against_the_still_styles(report):
    from renderers.illustrative import MovingStyle
    from touchframe.commands.bench.moving_trade import SETTINGS

    t = _trade(report[0], "moving_detail")
    rows = {r["setting"]: r for r in t["rows"]}
    assert list(rows) == [name for name, _ in SETTINGS] + ["default"]
    assert rows["still styles"]["mae"] == 0.0 and rows["still styles"]["ink_iou"] == 1.0
    assert all(r["mae"] > 0 for name, r in rows.items() if name not in ("still styles", "stipples x0.5"))
    assert rows["ssao 4"]["mae"] >= rows["ssao 8"]["mae"]
    assert t["default_style"] == {f: getattr(MovingStyle(), f) for f in MovingStyle.__dataclass_fields__}
    assert all(r["ms"] > 0 and r["stipple_ms"] >= 0 for r in t["rows"])
