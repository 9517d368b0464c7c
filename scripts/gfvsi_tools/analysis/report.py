"""Outputs of the analysis: ``summary.json``, ``report.md`` and a short console table.

``summary.json`` holds every number (keys documented in :data:`SEGMENT_KEYS` and :data:`RUN_KEYS`, also written into
the file under ``key_docs``); ``report.md`` has tables and embedded figures. The figures are independent, so with
``jobs`` > 1 they are drawn by that many forked processes, which inherit the analysed runs instead of receiving
them pickled.
"""

from __future__ import annotations

import json
import math
import multiprocessing
from collections.abc import Callable
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal, NamedTuple

from . import figures
from .pipeline import RunAnalysis, SegmentResult

SCHEMA = "gfvsi.analysis.summary/1"

#: Keys of each run in ``summary.json`` -> meaning.
RUN_KEYS: dict[str, str] = {
    "label": "run name (the run directory of <run>/bag)",
    "bag": "bag directory",
    "storage": "rosbag2 storage plugin (mcap or sqlite3)",
    "controller": "controller that ran (hinf, pr) from the voltage commands, else from the scenario",
    "scenario": "scenario file used for segmentation and set-points, or null",
    "ts_s": "control period from the recorded t and step fields, s",
    "steps": "measurement steps in the bag",
    "t_start": "first sample time, s",
    "t_end": "last sample time + Ts, s",
    "unstable": "a growing oscillation was detected in some segment",
    "trips": "list of {step, t, reason}: protection trips (first tripped step)",
    "notes": "remarks on the data and the analysis",
    "design_warnings": "where the grid left the box the controller in charge was designed for, one line each",
    "figures": "figure files, relative to the output directory",
    "segments": "list of per-segment results (keys in key_docs.segment)",
}

#: Keys of each segment in ``summary.json`` -> meaning (units in the names).
SEGMENT_KEYS: dict[str, str] = {
    "index": "segment number, 0 = start of the run",
    "event": "events applied at t_start ('start' for the first segment)",
    "t_start": "first sample time of the segment, s",
    "t_end": "end of the segment (last sample + Ts), s",
    "steps": "samples in the segment",
    "p_ref_w": "active-power set-point in force (from the scenario), W, or null",
    "q_ref_var": "reactive-power set-point in force, var, or null",
    "tracking_rms_a": "RMS of e = i_ref - i_inv over the segment (matched by step), A",
    "tracking_peak_a": "max |e| over the segment, A",
    "tracking_rms_pct": "tracking_rms_a in % of rated RMS current",
    "tracking_limit_pct": "least RMS error any controller could reach from the segment's starting state, % of "
                          "rated RMS current (analyze_bag --limit), else null",
    "tracking_peak_pct": "tracking_peak_a in % of rated RMS current",
    "thd_pct": "THD of i_inv, harmonic groups 2..50 (IEC 61000-4-7) over the fundamental, RMS-aggregated over "
    "the windows, %, or null (no full window, or fundamental < 0.5 % of rated)",
    "tdd_pct": "TDD of i_inv: harmonic groups 2..50 over rated RMS current, aggregated over the windows, %",
    "thd_max_pct": "largest per-window THD, %",
    "tdd_max_pct": "largest per-window TDD, %",
    "ieee519_pass": "every window's individual harmonics within the IEEE 519 limits (null without windows)",
    "tdd_limit_pass": "every window's TDD within the configured TDD limit (null without windows)",
    "harmonic_windows": "per window: t_start, t_end (s), cycles, iec_compliant (12-cycle), thd_pct, tdd_pct, "
    "ieee519_pass, worst_order, worst_pct (% of rated), worst_limit_pct",
    "harmonics_pct_of_rated": "aggregated harmonic group h = 1..50 (list index h - 1) in % of rated RMS current",
    "p_w": "active power, mean of the last steady_cycles per-cycle values (fundamental, from v_pcc and i_inv), W",
    "q_var": "reactive power likewise (Q > 0: current lags voltage), var",
    "p_err_w": "p_w - p_ref_w, W, or null",
    "q_err_var": "q_var - q_ref_var, var, or null",
    "p_err_pct": "p_err_w in % of rated apparent power",
    "q_err_pct": "q_err_var in % of rated apparent power",
    "power_per_cycle": "per cycle: t_start (s), p_w, q_var, v_rms (V), i_rms (A), fundamental",
    "settling_5pct_s": "time after the event until i_inv stays within 5 % of the new steady state, s, or null",
    "settling_2pct_s": "likewise within 2 %, s, or null",
    "overshoot_pct": "peak |i_inv| above the old and new steady-state peaks, % of the step scale, or null",
    "settling_note": "why settling is null, if it is",
    "tripped": "protection tripped at any sample of the segment",
    "growing_oscillation": "a growing oscillation (instability) was detected before any trip",
    "oscillation": "growth_per_cycle, freq_hz, final_error_pct and description of the oscillation check",
    "v_inv_saturated_pct": "share of steps with |v_inv| at the dc-bus limit, %, or null",
}


def _num(value: float | None) -> float | None:
    """JSON-safe number: None for missing or non-finite values."""
    return None if value is None or not math.isfinite(value) else float(value)


def _pct_of(value: float | None, base: float) -> float | None:
    return None if value is None else 100.0 * value / base


def segment_dict(analysis: RunAnalysis, segment: SegmentResult) -> dict[str, Any]:
    """Return the ``summary.json`` entry of one segment (keys in :data:`SEGMENT_KEYS`)."""
    h = segment.harmonics
    rated_i = analysis.params.i_rated_rms
    rated_s = analysis.params.s_rated
    response, osc = segment.response, segment.oscillation
    out: dict[str, Any] = {
        "index": segment.plan.index,
        "event": segment.plan.label,
        "t_start": segment.t_start,
        "t_end": segment.t_end,
        "steps": segment.steps,
        "p_ref_w": segment.plan.p_ref_w,
        "q_ref_var": segment.plan.q_ref_var,
        "tracking_rms_a": _num(segment.tracking_rms_a),
        "tracking_peak_a": _num(segment.tracking_peak_a),
        "tracking_rms_pct": _num(segment.tracking_rms_pct),
        "tracking_limit_pct": _num(segment.tracking_limit_pct),
        "tracking_peak_pct": _num(segment.tracking_peak_pct),
        "thd_pct": _num(h.thd_pct) if h else None,
        "tdd_pct": _num(h.tdd_pct) if h else None,
        "thd_max_pct": _num(h.thd_max_pct) if h else None,
        "tdd_max_pct": _num(h.tdd_max_pct) if h else None,
        "ieee519_pass": h.limits_pass if h else None,
        "tdd_limit_pass": h.tdd_pass if h else None,
        "harmonic_windows": [
            {
                "t_start": w.t_start,
                "t_end": w.t_end,
                "cycles": w.cycles,
                "iec_compliant": w.compliant,
                "thd_pct": _num(w.thd_pct),
                "tdd_pct": _num(w.tdd_pct),
                "ieee519_pass": w.limits_pass,
                "worst_order": w.worst_order,
                "worst_pct": _num(w.worst_pct),
                "worst_limit_pct": w.worst_limit_pct,
            }
            for w in segment.windows
        ],
        "harmonics_pct_of_rated": [_num(100.0 * g / rated_i) for g in h.groups_a[1:]] if h else None,
        "p_w": _num(segment.p_w),
        "q_var": _num(segment.q_var),
        "p_err_w": _num(segment.p_err_w),
        "q_err_var": _num(segment.q_err_var),
        "p_err_pct": _num(_pct_of(segment.p_err_w, rated_s)),
        "q_err_pct": _num(_pct_of(segment.q_err_var, rated_s)),
        "power_per_cycle": [
            {"t_start": float(t), "p_w": float(p), "q_var": float(q), "v_rms": float(v), "i_rms": float(i)}
            for t, p, q, v, i in zip(segment.power.t_start, segment.power.p_w, segment.power.q_var,
                                     segment.power.v_rms, segment.power.i_rms, strict=True)
        ],
        "overshoot_pct": _num(response.overshoot_pct),
        "settling_note": response.note,
        "tripped": segment.tripped,
        "growing_oscillation": osc.growing,
        "oscillation": {
            "growth_per_cycle": _num(osc.growth_per_cycle),
            "freq_hz": _num(osc.freq_hz),
            "final_error_pct": _num(osc.final_error_pct),
            "description": osc.description,
        },
        "v_inv_saturated_pct": _num(segment.v_inv_saturated_pct),
    }
    for band in analysis.config.settling_bands_pct:
        out[f"settling_{band:g}pct_s"] = _num(response.settling_s.get(band))
    return out


def run_dict(analysis: RunAnalysis, figure_files: list[str]) -> dict[str, Any]:
    """Return the ``summary.json`` entry of one run (keys in :data:`RUN_KEYS`)."""
    run = analysis.run
    return {
        "label": analysis.label,
        "bag": str(run.bag),
        "storage": run.storage,
        "controller": analysis.controller,
        "scenario": str(analysis.scenario.path) if analysis.scenario and analysis.scenario.path else None,
        "ts_s": run.ts,
        "steps": run.n_steps,
        "t_start": float(run.t[0]),
        "t_end": float(run.t[-1] + run.ts),
        "unstable": analysis.unstable,
        "trips": [{"step": tr.step, "t": tr.t, "reason": tr.reason} for tr in analysis.trips],
        "notes": analysis.notes,
        "design_warnings": [w.message for w in analysis.design_warnings],
        "figures": figure_files,
        "segments": [segment_dict(analysis, s) for s in analysis.segments],
    }


def _fmt(value: Any, digits: int = 2, scale: float = 1.0) -> str:
    if value is None:
        return "-"
    if isinstance(value, bool):
        return "pass" if value else "FAIL"
    return f"{value * scale:.{digits}f}"


def console_table(summary: dict[str, Any]) -> str:
    """Format a short fixed-width table of every run's segments."""
    head = (f"{'run':<14} {'seg':>3} {'t (s)':>15} {'e_rms A':>8} {'e_rms %':>7} {'THD %':>6} {'TDD %':>6} "
            f"{'519':>4} {'P kW':>7} {'Pref':>6} {'Q kvar':>7} {'Qref':>6} {'ts5 ms':>7} {'trip':>4}")
    lines = [head, "-" * len(head)]
    for run in summary["runs"]:
        for s in run["segments"]:
            lines.append(
                f"{run['label'][:14]:<14} {s['index']:>3} {s['t_start']:>7.3f}-{s['t_end']:<7.3f} "
                f"{_fmt(s['tracking_rms_a']):>8} {_fmt(s['tracking_rms_pct'], 1):>7} {_fmt(s['thd_pct']):>6} "
                f"{_fmt(s['tdd_pct']):>6} {_fmt(s['ieee519_pass']):>4} {_fmt(s['p_w'], 2, 1e-3):>7} "
                f"{_fmt(s['p_ref_w'], 1, 1e-3):>6} {_fmt(s['q_var'], 2, 1e-3):>7} {_fmt(s['q_ref_var'], 1, 1e-3):>6} "
                f"{_fmt(s.get('settling_5pct_s'), 1, 1e3):>7} {'yes' if s['tripped'] else 'no':>4}"
            )
        if run["unstable"]:
            lines.append(f"{run['label']}: UNSTABLE (growing oscillation)")
        for trip in run["trips"]:
            lines.append(f"{run['label']}: TRIP at step {trip['step']} (t = {trip['t']:.5f} s): {trip['reason']}")
        for warning in run["design_warnings"]:
            lines.append(f"{run['label']}: warning: {warning}")
    return "\n".join(lines)


def _markdown_run(run: dict[str, Any]) -> list[str]:
    lines = [f"## {run['label']} ({run['controller'] or 'controller unknown'})", ""]
    lines.append(f"Bag `{run['bag']}` ({run['storage']}), {run['steps']} steps of {run['ts_s'] * 1e6:.1f} us, "
                 f"t = {run['t_start']:.4f}-{run['t_end']:.4f} s; scenario: `{run['scenario'] or 'none'}`.")
    lines.append("")
    for note in run["notes"]:
        lines.append(f"- Note: {note}")
    for warning in run["design_warnings"]:
        lines.append(f"- **Off its design**: {warning}")
    for trip in run["trips"]:
        lines.append(f"- **Trip** at step {trip['step']} (t = {trip['t']:.5f} s): {trip['reason']}")
    if run["unstable"]:
        lines.append("- **Unstable**: " + "; ".join(
            f"segment {s['index']}: {s['oscillation']['description']}" for s in run["segments"]
            if s["growing_oscillation"]))
    lines += ["", "| seg | event | t (s) | e RMS (A / %) | limit % | e peak (A / %) | THD % | TDD % | IEEE 519 | "
              "P (W) / ref | Q (var) / ref | settle 5 % / 2 % (ms) | overshoot % | trip |",
              "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |"]
    for s in run["segments"]:
        lines.append(
            f"| {s['index']} | {s['event']} | {s['t_start']:.4f}-{s['t_end']:.4f} | "
            f"{_fmt(s['tracking_rms_a'])} / {_fmt(s['tracking_rms_pct'], 1)} | {_fmt(s['tracking_limit_pct'], 2)} | "
            f"{_fmt(s['tracking_peak_a'])} / {_fmt(s['tracking_peak_pct'], 1)} | {_fmt(s['thd_pct'])} | "
            f"{_fmt(s['tdd_pct'])} | {_fmt(s['ieee519_pass'])} | {_fmt(s['p_w'], 0)} / {_fmt(s['p_ref_w'], 0)} | "
            f"{_fmt(s['q_var'], 0)} / {_fmt(s['q_ref_var'], 0)} | {_fmt(s.get('settling_5pct_s'), 1, 1e3)} / "
            f"{_fmt(s.get('settling_2pct_s'), 1, 1e3)} | {_fmt(s['overshoot_pct'], 1)} | "
            f"{'yes' if s['tripped'] else 'no'} |"
        )
    lines += ["", "Harmonic windows (IEC 61000-4-7 groups; limits in % of rated current):", "",
              "| seg | window (s) | cycles | THD % | TDD % | worst h: % (limit) | IEEE 519 |",
              "| --- | --- | --- | --- | --- | --- | --- |"]
    for s in run["segments"]:
        for w in s["harmonic_windows"]:
            cycles = f"{w['cycles']}" + ("" if w["iec_compliant"] else " (short, non-IEC)")
            lines.append(
                f"| {s['index']} | {w['t_start']:.4f}-{w['t_end']:.4f} | {cycles} | {_fmt(w['thd_pct'])} | "
                f"{_fmt(w['tdd_pct'])} | {w['worst_order']}: {_fmt(w['worst_pct'], 3)} ({w['worst_limit_pct']:g}) | "
                f"{_fmt(w['ieee519_pass'])} |"
            )
    lines.append("")
    for fig in run["figures"]:
        lines += [f"![{Path(fig).stem}]({fig})", ""]
    return lines


def markdown_report(summary: dict[str, Any], overlay: str | None) -> str:
    """``report.md`` text: per-run tables and figures, the overlay, and the key glossary."""
    lines = ["# gfvsi bag analysis", ""]
    lines += ["Tracking error e = i_ref - i_inv matched by step; percentages of rated RMS current "
              f"({summary['rated']['i_rms_a']:.2f} A) or rated power ({summary['rated']['s_va']:.0f} VA).", ""]
    for run in summary["runs"]:
        lines += _markdown_run(run)
    if overlay:
        lines += ["## Overlay", "", f"![overlay]({overlay})", ""]
    lines += ["## Keys of summary.json", "", "| segment key | meaning |", "| --- | --- |"]
    lines += [f"| `{k}` | {v} |" for k, v in SEGMENT_KEYS.items()]
    return "\n".join(lines) + "\n"


@dataclass
class ReportFiles:
    """What :func:`build_report` wrote."""

    report_md: Path
    summary_json: Path
    figures: list[Path] = field(default_factory=list)
    console: str = ""


def _unique_labels(analyses: list[RunAnalysis]) -> list[str]:
    seen: dict[str, int] = {}
    labels = []
    for a in analyses:
        count = seen.get(a.label, 0)
        seen[a.label] = count + 1
        labels.append(a.label if count == 0 else f"{a.label}_{count + 1}")
    return labels


class _Drawing(NamedTuple):
    """One figure to draw: of run ``run`` (``segment`` for a spectrum; every run for the overlay) into ``path``."""

    kind: Literal["tracking", "power", "spectrum", "overlay"]
    run: int
    segment: int
    path: Path


_drawn_from: list[RunAnalysis] = []  # the runs a forked figure process draws from (set before the fork)


def _draw(drawing: _Drawing, warmup: bool, analyses: list[RunAnalysis] | None = None) -> Path | None:
    """Draw one figure; return its path, or None for a spectrum without harmonic windows."""
    runs = _drawn_from if analyses is None else analyses
    analysis = runs[drawing.run]
    if drawing.kind == "tracking":
        return figures.tracking_figure(analysis, drawing.path, warmup=warmup)
    if drawing.kind == "power":
        return figures.power_figure(analysis, drawing.path, warmup=warmup)
    if drawing.kind == "spectrum":
        return figures.spectrum_figure(analysis, analysis.segments[drawing.segment], drawing.path)
    return figures.overlay_figure(runs, drawing.path, warmup=warmup)


def _inherit(analyses: list[RunAnalysis]) -> None:
    _drawn_from[:] = analyses


def _draw_all(analyses: list[RunAnalysis], drawings: list[_Drawing], warmup: bool, jobs: int) -> list[Path | None]:
    """Draw ``drawings`` in order, in ``jobs`` forked processes when there are several and fork is available."""
    workers = min(jobs, len(drawings))
    if workers <= 1 or "fork" not in multiprocessing.get_all_start_methods():
        return [_draw(d, warmup, analyses) for d in drawings]
    # fork: the children inherit the runs and matplotlib, already imported; nothing large is pickled
    with ProcessPoolExecutor(workers, mp_context=multiprocessing.get_context("fork"), initializer=_inherit,
                             initargs=(analyses,)) as pool:
        return list(pool.map(_draw, drawings, [warmup] * len(drawings)))


def build_report(
    analyses: list[RunAnalysis], out_dir: str | Path, progress: Callable[[str], None] | None = None, *,
    warmup: bool = False, jobs: int = 1,
) -> ReportFiles:
    """Write figures, ``summary.json`` and ``report.md`` for analysed runs into ``out_dir``.

    Parameters
    ----------
    analyses : list of RunAnalysis
        One or more runs; with two or more an overlay figure of all of them is drawn.
    out_dir : str or Path
        Created if missing; figures go to ``out_dir/figures``.
    progress : callable, optional
        Called with a short message before the figures are drawn.
    warmup : bool
        Draw the warm-up (t < 0) in the time plots too; by default they start at t = 0.
    jobs : int
        Processes drawing the figures (forked; 1: in this process, as inside a worker of a pool).

    Returns
    -------
    ReportFiles
    """
    if not analyses:
        raise ValueError("build_report needs at least one analysed run")
    out = Path(out_dir)
    fig_dir = out / "figures"
    fig_dir.mkdir(parents=True, exist_ok=True)
    say = progress or (lambda _msg: None)
    drawings: list[_Drawing] = []
    for i, (analysis, label) in enumerate(zip(analyses, _unique_labels(analyses), strict=True)):
        analysis.label = label
        drawings += [_Drawing("tracking", i, 0, fig_dir / f"{label}_tracking.png"),
                     _Drawing("power", i, 0, fig_dir / f"{label}_power.png")]
        drawings += [_Drawing("spectrum", i, j, fig_dir / f"{label}_spectrum_seg{segment.plan.index}.png")
                     for j, segment in enumerate(analysis.segments)]
    if len(analyses) >= 2:
        drawings.append(_Drawing("overlay", 0, 0, fig_dir / "overlay.png"))
    say(f"drawing {len(drawings)} figures" + (f" in {min(jobs, len(drawings))} processes" if jobs > 1 else ""))
    drawn = _draw_all(analyses, drawings, warmup, jobs)
    written = [path for path in drawn if path is not None]
    runs = [run_dict(analysis, [str(path.relative_to(out)) for drawing, path in zip(drawings, drawn, strict=True)
                                if path is not None and drawing.kind != "overlay" and drawing.run == i])
            for i, analysis in enumerate(analyses)]
    overlay = str(drawn[-1].relative_to(out)) if len(analyses) >= 2 and drawn[-1] is not None else None
    params = analyses[0].params
    summary = {
        "schema": SCHEMA,
        "rated": {"i_rms_a": params.i_rated_rms, "s_va": params.s_rated, "v_rms_v": params.v_rms, "f0_hz": params.f0},
        "overlay_figure": overlay,
        "runs": runs,
        "key_docs": {"run": RUN_KEYS, "segment": SEGMENT_KEYS},
    }
    summary_path = out / "summary.json"
    summary_path.write_text(json.dumps(summary, indent=1, allow_nan=False) + "\n", encoding="utf-8")
    report_path = out / "report.md"
    report_path.write_text(markdown_report(summary, overlay), encoding="utf-8")
    return ReportFiles(report_path, summary_path, written, console_table(summary))
