"""The comparison verdict and its figures on synthetic runs with known errors, and on a real recorded pair."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import yaml
from matplotlib import image
from matplotlib.backends.backend_agg import RendererAgg
from matplotlib.figure import Figure
from matplotlib.font_manager import FontProperties
from PIL import Image

from gfvsi_bringup.scenario import Scenario, load_scenario, shipped_scenario
from gfvsi_tools.analysis import figures
from gfvsi_tools.analysis.bag_reader import RunData
from gfvsi_tools.analysis.pipeline import RunAnalysis, analyse_bag, analyse_run
from gfvsi_tools.analysis.report import build_report
from gfvsi_tools.analysis.verdict import METRICS, compare, write_comparison
from inverter_plant import load_parameters

P = load_parameters()
W = 2 * np.pi * P.f0
PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"
WARMUP_S, SEGMENT_S = 0.05, 0.03  # three segments of 600 samples after a warm-up of 1000
# A DC error e = i_ref - i_inv of c amperes has RMS and peak |c| exactly, whatever the segment's length.
ERRORS_A = {"hinf": (0.5, 0.5, 4.0), "pr": (2.0, 1.0, 0.8)}  # per segment: hinf wins the first two, pr the third
WARMUP_ERROR_A = {"hinf": 9.0, "pr": 3.0}


def _scenario(tmp_path: Path) -> Scenario:
    path = tmp_path / "scenario.yaml"
    path.write_text(yaml.safe_dump({
        "duration_s": 3 * SEGMENT_S, "controller": "hinf", "warmup_s": WARMUP_S,
        "initial": {"inverter_plant": {"l_th": 1.0e-4, "r_th": 0.0}, "pll_refgen": {"p_ref": 11000.0, "q_ref": 0.0}},
        "events": [
            {"t_s": SEGMENT_S, "node": "inverter_plant", "parameter": "l_th", "value": 5.3e-4},
            {"t_s": 2 * SEGMENT_S, "node": "pll_refgen", "parameter": "p_ref", "value": 16500.0},
        ]}), encoding="utf-8")
    return load_scenario(path)


def _run(controller: str, trip_at_s: float | None = None) -> RunData:
    n_warm, n_seg = round(WARMUP_S / P.ts), round(SEGMENT_S / P.ts)
    step = np.arange(n_warm + 3 * n_seg)
    t = step * P.ts - WARMUP_S
    i_ref = np.where(t < 2 * SEGMENT_S, 1.0, 1.5) * P.i_rated_peak * np.sin(W * t)
    error = np.concatenate([np.full(n_warm, WARMUP_ERROR_A[controller]),
                            *[np.full(n_seg, c) for c in ERRORS_A[controller]]])
    tripped = np.zeros(step.size, dtype=bool) if trip_at_s is None else t >= trip_at_s
    return RunData(bag=Path(f"synthetic-{controller}"), storage="in-memory", step=step, t=t, ts=P.ts,
                   i_inv=i_ref - error, v_pcc=np.sqrt(2) * P.v_rms * np.sin(W * t), i_ref=i_ref,
                   v_inv=np.zeros(step.size), i_l=None, tripped=tripped, controller=controller)


@pytest.fixture
def synthetic(tmp_path: Path) -> dict[str, dict[str, RunAnalysis]]:
    scenario = _scenario(tmp_path)
    return {"caseX": {name: analyse_run(_run(name, 0.08 if name == "pr" else None), scenario, label=f"caseX-{name}")
                      for name in ("hinf", "pr")}}


def test_best_and_the_verdict_line_name_the_controller_with_the_least_known_error(
        synthetic: dict[str, dict[str, RunAnalysis]], tmp_path: Path) -> None:
    comparison = compare(synthetic, limit=False)
    rms = [e for e in comparison.verdict if e["metric"] == "tracking_rms_pct"]
    peak = [e for e in comparison.verdict if e["metric"] == "tracking_peak_a"]
    assert [e["segment"]["event"] for e in rms] == ["start", "L_Th 0.53 mH", "150 % load"]
    assert [e["segment"]["t_start"] for e in rms] == pytest.approx([0.0, SEGMENT_S, 2 * SEGMENT_S], abs=P.ts / 2)
    for number, (r, p) in enumerate(zip(rms, peak, strict=True)):
        for name, errors in ERRORS_A.items():
            # RMS of a constant: the constant, to the rounding of the mean of 600 equal squares (1e-12 relative).
            assert r["values"][name] == pytest.approx(100.0 * errors[number] / P.i_rated_rms, rel=1e-12)
            assert p["values"][name] == pytest.approx(errors[number], rel=1e-12)
        assert r["limit"] is None and p["limit"] is None
    assert [e["best"] for e in rms] == ["hinf", "hinf", "pr"] == [e["best"] for e in peak]
    assert comparison.trips == {"caseX": {"hinf": False, "pr": True}}
    line = comparison.lines["caseX"]
    assert line.startswith("caseX: hinf has the least RMS error in 2 of 3 segments (pr in 1)")
    assert "pr tripped at t = 0.0800 s" in line and "hinf tripped" not in line
    # The warm-up is kept apart: no verdict entry before t = 0, its own numbers once per scenario.
    assert all(e["segment"]["t_start"] >= 0.0 for e in comparison.verdict)
    assert len(comparison.verdict) == 3 * len(METRICS)
    warm = comparison.warmup["caseX"]
    assert warm["hinf"]["tracking_rms_pct"] == pytest.approx(100.0 * 9.0 / P.i_rated_rms, rel=1e-12)
    assert warm["pr"]["tracking_peak_a"] == pytest.approx(3.0, rel=1e-12)

    files = write_comparison(comparison, synthetic, tmp_path / "comparison")
    summary = json.loads(files.summary_json.read_text())
    assert summary["trips"] == comparison.trips and summary["verdict_lines"] == comparison.lines
    for entry in summary["verdict"]:
        assert set(entry) == {"scenario", "segment", "metric", "values", "best", "limit"}
        assert set(entry["segment"]) == {"t_start", "t_end", "event"} and entry["metric"] in METRICS
        assert set(entry["values"]) == {"hinf", "pr"}
    report = files.report_md.read_text()
    assert report.count("| segment | t (s) | hinf | pr | limit |") == 1 and line in report
    assert report.count("Warm-up (") == 1
    # The best cell of the first segment's RMS error is hinf's, in bold; pr's is not.
    first_row = next(row for row in report.splitlines() if row.startswith("| start |"))
    hinf_cell, pr_cell = first_row.split(" | ")[2:4]
    assert hinf_cell.startswith("**1.09 %**") and pr_cell.startswith("4.36 %")
    assert files.lines == [line]
    for png in files.figures:
        _check_png(png)


@pytest.mark.slow
def test_the_physical_limit_bounds_the_best_rms_error_from_below(synthetic: dict[str, dict[str, RunAnalysis]]) -> None:
    comparison = compare(synthetic, limit=True)
    for entry in comparison.verdict:
        if entry["metric"] != "tracking_rms_pct":
            assert entry["limit"] is None
        elif entry["best"] == "pr" and entry["segment"]["t_end"] > 0.08:
            assert entry["limit"] is None  # the pr run tripped in this segment: no plant to optimise
        else:
            # dv = 0 is feasible, so the limit never exceeds the run's own error; it is kept out of values.
            assert 0.0 <= entry["limit"] <= entry["values"][entry["best"]] * (1 + 1e-9)
            assert entry["limit"] not in entry["values"].values()


def _check_png(path: Path) -> None:
    assert path.read_bytes()[:8] == PNG_SIGNATURE
    pixels = image.imread(path)
    assert pixels.ndim == 3 and pixels.shape[0] > 100 and pixels.shape[1] > 100
    assert np.ptp(pixels) > 0  # not a blank canvas


def test_default_figures_start_at_t0_label_their_events_and_say_when_a_window_is_short(
        synthetic: dict[str, dict[str, RunAnalysis]], tmp_path: Path) -> None:
    hinf = synthetic["caseX"]["hinf"]
    fig = figures.tracking_plot(hinf)
    top = fig.axes[0]
    assert top.get_xlim()[0] == 0.0  # the warm-up (t < 0) is not drawn by default
    assert min(float(np.min(line.get_xdata())) for line in top.get_lines() if len(line.get_xdata()) > 2) >= 0.0
    assert {"L_Th 0.53 mH", "150 % load"} <= {text.get_text() for text in top.texts}
    zooms = [ax for ax in fig.axes if ax.get_xlabel() == "time from event (ms)"]
    half_ms = 1e3 * figures.ZOOM_CYCLES / P.f0
    assert len(zooms) == 2
    t_last = hinf.run.t[-1]
    for ax, event_s in zip(zooms, (SEGMENT_S, 2 * SEGMENT_S), strict=True):
        data = np.concatenate([line.get_xdata() for line in ax.get_lines() if len(line.get_xdata()) > 2])
        # +-2 cycles on the sample grid (within one Ts), cut at the end of the run.
        assert data.min() == pytest.approx(-half_ms, abs=1e3 * P.ts)
        assert data.max() == pytest.approx(min(half_ms, 1e3 * (t_last - event_s)), abs=1e3 * P.ts)
    assert all(ax.get_xlabel() or ax.get_ylabel() for ax in fig.axes)
    with_warmup = figures.tracking_plot(hinf, warmup=True)
    assert with_warmup.axes[0].get_xlim()[0] == pytest.approx(-WARMUP_S)
    assert "t = 0 (end of warm-up)" in {text.get_text() for text in with_warmup.axes[0].texts}
    # The 0.05 s warm-up holds one window of 3 cycles (a whole number of samples), short of IEC's 12: the title says so.
    segment = hinf.segments[0]
    assert segment.windows and not any(w.compliant for w in segment.windows)
    spectrum = figures.spectrum_plot(hinf, segment)
    assert spectrum is not None
    assert "short window" in spectrum.axes[0].get_title() and "non-IEC" in spectrum.axes[0].get_title()
    path = figures.spectrum_figure(hinf, segment, tmp_path / "spectrum.png")
    assert path is not None
    _check_png(path)
    files = [figures.tracking_figure(hinf, tmp_path / "tracking.png"), figures.power_figure(hinf, tmp_path / "p.png"),
             figures.overlay_figure(list(synthetic["caseX"].values()), tmp_path / "overlay.png")]
    for png in files:
        _check_png(png)


def _offset_plot() -> Figure:
    """A figure whose axes carry offset texts ("+1e5" below the x labels, "1e-6" above the y ones)."""
    fig = Figure(figsize=(6, 4))
    ax = fig.add_subplot()
    ax.plot([1e5, 1e5 + 1.0], [2e-6, 3e-6])
    ax.set_xlabel("x")
    return fig


def test_written_figures_are_matplotlibs_own_agg_rendering_to_the_pixel(
        synthetic: dict[str, dict[str, RunAnalysis]], tmp_path: Path) -> None:
    # The written figures skip ticks outside the view, tick label measurement, per-glyph font sizing and Pillow's
    # filter search; matplotlib's savefig of the same figure (labels placed as the module places them) is the reference.
    hinf, pr = synthetic["caseX"]["hinf"], synthetic["caseX"]["pr"]  # pr trips: a dashed line and a label
    plots = {"tracking": lambda: figures.tracking_plot(pr),
             "tracking_warmup": lambda: figures.tracking_plot(hinf, warmup=True),
             "power": lambda: figures.power_plot(pr, warmup=True),
             "spectrum": lambda: figures.spectrum_plot(hinf, hinf.segments[0]),
             "overlay": lambda: figures.overlay_plot([hinf, pr], title="caseX"), "offsets": _offset_plot}
    for name, plot in plots.items():
        written, stock = tmp_path / f"{name}.png", tmp_path / f"{name}_stock.png"
        figures._save(plot(), written)
        reference = plot()
        figures._place_labels(reference, figures._XLABEL_IN)
        reference.savefig(stock, dpi=figures.DPI)
        with Image.open(written) as ours, Image.open(stock) as theirs:
            assert ours.info["dpi"] == pytest.approx(theirs.info["dpi"])
            assert np.array_equal(np.asarray(ours), np.asarray(theirs)), name


def test_the_figures_text_renderer_draws_matplotlibs_pixels() -> None:
    texts = [("\u22120.25", 10.0, 0.0), ("L_Th 0.53 mH", 8.3, 20.0), ("error i_ref - i_inv (A)", 10.0, 90.0),
             ("case3 (hinf): output current and reference", 12.0, 0.0), (r"$\alpha_2 \sqrt{x}$ mathtext", 10.0, 15.0)]
    canvases = [RendererAgg(600, 400, figures.DPI), figures._Renderer(600, 400, figures.DPI)]
    for renderer in canvases:
        gc = renderer.new_gc()
        for i, (text, size, angle) in enumerate(texts):
            renderer.draw_text(gc, 20.0 + 90 * i, 200.0, text, FontProperties(size=size), angle,
                               ismath=text.startswith("$"))
    stock, ours = (np.asarray(renderer.buffer_rgba()) for renderer in canvases)
    assert np.ptp(stock) > 0 and np.array_equal(ours, stock)


@pytest.mark.graph
def test_on_a_recorded_pair_the_verdict_values_are_the_per_run_analysis_figures(tmp_path: Path) -> None:
    from gfvsi_bringup.runner import run_scenario

    runs: dict[str, RunAnalysis] = {}
    summaries = {}
    for name in ("hinf", "pr"):
        result = run_scenario(shipped_scenario("case2.yaml"), tmp_path / f"case2-{name}", name,
                              show=lambda _line: None, udp_only=True)
        runs[name] = analyse_bag(result.out)
        files = build_report([runs[name]], result.out / "analysis")
        summaries[name] = json.loads(files.summary_json.read_text())["runs"][0]["segments"]
    comparison = compare({"case2": runs}, limit=False)
    keys = {"tracking_rms_pct": ("tracking_rms_pct", 1.0), "tracking_peak_a": ("tracking_peak_a", 1.0),
            "settling_5pct_ms": ("settling_5pct_s", 1e3), "thd_pct": ("thd_pct", 1.0), "tdd_pct": ("tdd_pct", 1.0)}
    compared = [s for s in summaries["hinf"] if s["event"] != "warm-up"]
    assert len(comparison.verdict) == len(compared) * len(METRICS) == 2 * len(METRICS)
    for entry in comparison.verdict:
        key, scale = keys[entry["metric"]]
        for name, value in entry["values"].items():
            [segment] = [s for s in summaries[name] if s["t_start"] == entry["segment"]["t_start"]]
            expected = segment[key]
            assert value == (None if expected is None else expected * scale)  # the same numbers, not re-derived
    # CASE-2 on the stiff grid and at L_Th 0.53 mH: hinf's internal model tracks with less error than PR (README).
    assert [e["best"] for e in comparison.verdict if e["metric"] == "tracking_rms_pct"] == ["hinf", "hinf"]
    assert comparison.trips == {"case2": {"hinf": False, "pr": False}}
