"""The comparison verdict: which controller does best in each segment of each scenario, against the physical limit.

:func:`compare` takes the analysed runs of several scenarios, each with several controllers, and gives one entry per
(scenario, segment, metric) for the segments from t = 0 on (the warm-up is kept apart, once per scenario): the
controllers' values, the best (least) of them and, for the RMS error, the physical limit
(:mod:`gfvsi_tools.analysis.limit`). The values are those of each run's own analysis (``summary.json`` of
:func:`gfvsi_tools.analysis.report.build_report`, the same :func:`~gfvsi_tools.analysis.report.segment_dict`).
:func:`write_comparison` writes ``report.md`` (one table per scenario, the best cell of each metric in bold, a
one-line verdict per scenario), ``summary.json`` (``verdict``, ``trips``) and the figures.
"""

from __future__ import annotations

import json
from collections import Counter
from collections.abc import Callable
from concurrent.futures import Executor, Future
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from . import figures
from .events import segment_text
from .pipeline import RunAnalysis, SegmentResult
from .report import segment_dict

__all__ = ["METRICS", "SCHEMA", "Comparison", "ComparisonFiles", "compare", "write_comparison"]

SCHEMA = "gfvsi.comparison/1"

#: The compared metrics (less is better for each) -> meaning with unit.
METRICS: dict[str, str] = {
    "tracking_rms_pct": "RMS of e = i_ref - i_inv over the segment, % of rated RMS current",
    "tracking_peak_a": "largest abs(e) over the segment, A",
    "settling_5pct_ms": "time after the segment's event until i_inv stays within 5 % of its new steady state, ms "
                        "(null: no step, or not settled within the segment)",
    "thd_pct": "THD of i_inv (IEC 61000-4-7 groups 2..50 over the fundamental), %",
    "tdd_pct": "TDD of i_inv (groups 2..50 over rated RMS current), %",
}
#: The metric the physical limit bounds.
LIMITED = "tracking_rms_pct"


def _metrics(analysis: RunAnalysis, segment: SegmentResult) -> dict[str, float | None]:
    """Return the compared metrics of one segment, read from its ``summary.json`` entry."""
    entry = segment_dict(analysis, segment)
    settling = entry.get("settling_5pct_s")
    return {"tracking_rms_pct": entry["tracking_rms_pct"], "tracking_peak_a": entry["tracking_peak_a"],
            "settling_5pct_ms": None if settling is None else 1e3 * settling, "thd_pct": entry["thd_pct"],
            "tdd_pct": entry["tdd_pct"]}


def _best(values: dict[str, float | None]) -> str | None:
    """Return the controller with the least value; None when none has one or two share the least."""
    known = {name: v for name, v in values.items() if v is not None}
    if not known:
        return None
    least = min(known.values())
    winners = [name for name, v in known.items() if v == least]
    return winners[0] if len(winners) == 1 else None


@dataclass
class Comparison:
    """The verdict of several scenarios, each run with several controllers.

    Attributes
    ----------
    controllers : dict of str to list of str
        Scenario -> its controllers, in the order given.
    verdict : list of dict
        ``{scenario, segment: {t_start, t_end, event}, metric, values: {controller: number or None}, best, limit}``
        per (scenario, segment from t = 0, metric of :data:`METRICS`); ``best`` is None when no controller or two
        share the least value, ``limit`` the physical limit (% of rated RMS) for ``tracking_rms_pct``, else None.
    trips : dict
        Scenario -> controller -> the protection tripped in the run.
    warmup : dict
        Scenario -> controller -> ``{t_start, t_end, tracking_rms_pct, tracking_peak_a}`` of the warm-up (t < 0),
        absent when the scenario has none.
    lines : dict of str to str
        Scenario -> its one-line verdict.
    """

    controllers: dict[str, list[str]]
    verdict: list[dict[str, Any]]
    trips: dict[str, dict[str, bool]]
    warmup: dict[str, dict[str, dict[str, float | None]]]
    lines: dict[str, str] = field(default_factory=dict)


def _segment_label(analysis: RunAnalysis, segment: SegmentResult) -> str:
    return segment_text(segment.plan, analysis.params.s_rated)


def compare(runs: dict[str, dict[str, RunAnalysis]], *, limit: bool = True,
            progress: Callable[[str], None] | None = None) -> Comparison:
    """Compare the controllers of every scenario, segment by segment.

    Parameters
    ----------
    runs : dict
        Scenario name -> controller -> the analysis of its run (the runs of one scenario share its segments).
    limit : bool
        Compute the physical limit of each segment (:func:`gfvsi_tools.analysis.limit.segment_limit_pct`), from the
        state at the segment's start of the run with the least RMS error: a lower bound for that run, and the
        yardstick of the best controller. 5-30 s per segment here; already computed limits are reused.
    progress : callable, optional
        Called with a short message before each limit.

    Returns
    -------
    Comparison

    Raises
    ------
    ValueError
        If a scenario has no runs.
    """
    say = progress or (lambda _msg: None)
    verdict: list[dict[str, Any]] = []
    trips: dict[str, dict[str, bool]] = {}
    warmup: dict[str, dict[str, dict[str, float | None]]] = {}
    controllers: dict[str, list[str]] = {}
    lines: dict[str, str] = {}
    for scenario, by_controller in runs.items():
        if not by_controller:
            raise ValueError(f"scenario {scenario!r} has no runs to compare")
        names = list(by_controller)
        controllers[scenario] = names
        trips[scenario] = {name: bool(a.trips) for name, a in by_controller.items()}
        first = by_controller[names[0]]
        segments = {name: {s.plan.index: s for s in a.segments} for name, a in by_controller.items()}
        for plan_segment in first.segments:
            if not plan_segment.plan.warmup:
                continue
            warmup[scenario] = {}
            for name, analysis in by_controller.items():
                s = segments[name].get(plan_segment.plan.index)
                warmup[scenario][name] = {
                    "t_start": None if s is None else s.t_start, "t_end": None if s is None else s.t_end,
                    "tracking_rms_pct": None if s is None else _metrics(analysis, s)["tracking_rms_pct"],
                    "tracking_peak_a": None if s is None else _metrics(analysis, s)["tracking_peak_a"]}
        scenario_entries: list[dict[str, Any]] = []
        for reference in first.segments:
            if reference.plan.warmup:
                continue
            index = reference.plan.index
            metrics = {name: _metrics(by_controller[name], segments[name][index]) if index in segments[name] else
                       dict.fromkeys(METRICS) for name in names}
            label = _segment_label(first, reference)
            where = {"t_start": reference.t_start, "t_end": reference.t_end, "event": label}
            for metric in METRICS:
                values = {name: metrics[name][metric] for name in names}
                best = _best(values)
                bound = None
                if metric == LIMITED and limit and best is not None:
                    say(f"physical limit of {scenario}, segment {index} ({label}), from the {best} run")
                    bound = _limit(by_controller[best], segments[best][index])
                scenario_entries.append({"scenario": scenario, "segment": dict(where), "metric": metric,
                                         "values": values, "best": best, "limit": bound})
        verdict += scenario_entries
        lines[scenario] = _verdict_line(scenario, by_controller, scenario_entries)
    return Comparison(controllers, verdict, trips, warmup, lines)


def _limit(analysis: RunAnalysis, segment: SegmentResult) -> float | None:
    if segment.tracking_limit_pct is not None:
        return segment.tracking_limit_pct
    if segment.tripped:
        return None
    from .limit import segment_limit_pct  # here: a comparison without the limit need not load its solver

    run, plan = analysis.run, segment.plan
    segment.tracking_limit_pct = segment_limit_pct(analysis.params, run.t, run.i_ref, run.i_inv, run.v_inv,
                                                   plan.t_start, plan.t_end, plan.l_th_h, plan.r_th_ohm)
    return segment.tracking_limit_pct


def _verdict_line(scenario: str, by_controller: dict[str, RunAnalysis], entries: list[dict[str, Any]]) -> str:
    """One sentence a reader can check against the scenario's table."""
    rms = [e for e in entries if e["metric"] == LIMITED]
    wins = Counter(e["best"] for e in rms if e["best"] is not None)
    parts: list[str] = []
    if wins:
        (winner, count), *others = wins.most_common()
        text = f"{winner} has the least RMS error in {count} of {len(rms)} segments"
        if others:
            text += " (" + ", ".join(f"{name} in {n}" for name, n in others) + ")"
        gaps = [(e["values"][winner] - e["limit"], e) for e in rms
                if e["best"] == winner and e["limit"] is not None]
        if gaps:
            gap, worst = max(gaps, key=lambda g: g[0])
            value, bound = worst["values"][winner], worst["limit"]
            ratio = f", {value / bound:.1f}x" if bound > 0 else ""
            text += (f", within {gap:.2f} points of the physical limit (largest gap after "
                     f"'{worst['segment']['event']}': {value:.2f} % vs {bound:.2f} %{ratio})")
        parts.append(text)
    else:
        parts.append("no controller has the least RMS error in any segment")
    for name, analysis in by_controller.items():
        growing = [s for s in analysis.segments if s.oscillation.growing]
        if growing:
            first = growing[0]
            where = "in the warm-up" if first.plan.warmup else f"after '{_segment_label(analysis, first)}'"
            parts.append(f"{name} unstable {where} ({first.oscillation.description})")
        for trip in analysis.trips:
            parts.append(f"{name} tripped at t = {trip.t:.4f} s ({trip.reason})")
        for warning in analysis.design_warnings:
            parts.append(f"{name} off its design from t = {warning.t_s:g} s "
                         f"({warning.box.show(warning.parameter, warning.value)}, designed for "
                         f"{warning.box.range_text(warning.parameter)})")
    return f"{scenario}: " + "; ".join(parts)


def _draw(executor: Executor | None, function: Callable[..., Path], *args: Any, **kwargs: Any) -> Future[Path]:
    """Draw a figure on ``executor``, or here when there is none (its future then done already)."""
    if executor is not None:
        return executor.submit(function, *args, **kwargs)
    done: Future[Path] = Future()
    done.set_result(function(*args, **kwargs))
    return done


@dataclass
class ComparisonFiles:
    """What :func:`write_comparison` wrote, and the verdict lines."""

    report_md: Path
    summary_json: Path
    figures: list[Path]
    lines: list[str]


def _number(value: float) -> str:
    """Three significant digits at most, no exponent above 0.001: 36.3, 3.35, 0.33, 0.017, 4.2e-06."""
    size = abs(value)
    if size >= 100 or size == 0:
        return f"{value:.0f}" if size >= 100 else "0"
    if size >= 0.001:
        return f"{value:.3g}"
    return f"{value:.2g}"


def _cell(entries: dict[str, dict[str, Any]], name: str, tripped: bool) -> str:
    """``0.33 % · 1.59 A · 0.4 ms · 0.01 / 0.01 %`` with the best of each metric in bold (ties: all of them)."""
    units = {"tracking_rms_pct": " %", "tracking_peak_a": " A", "settling_5pct_ms": " ms", "thd_pct": "",
             "tdd_pct": " %"}
    shown = {}
    for metric, unit in units.items():
        entry = entries[metric]
        value = entry["values"][name]
        text = "-" if value is None else _number(value) + unit
        least = [v for v in entry["values"].values() if v is not None]
        if value is not None and value == min(least) and (entry["best"] == name or len(least) > 1):
            text = f"**{text}**"
        shown[metric] = text
    cell = " · ".join([shown["tracking_rms_pct"], shown["tracking_peak_a"], shown["settling_5pct_ms"],
                       f"{shown['thd_pct']} / {shown['tdd_pct']}"])
    return cell + (" · **TRIP**" if tripped else "")


def _markdown(comparison: Comparison, runs: dict[str, dict[str, RunAnalysis]], figure_files: dict[str, list[str]],
              run_dirs: dict[str, dict[str, str]]) -> str:
    lines = ["# gfvsi controller comparison", "",
             "Each cell: RMS tracking error (% of rated RMS current) · peak error (A) · 5 % settling (ms) · THD / TDD "
             "of i_inv (%), and TRIP if the protection tripped in the segment; the best (least) of each metric in "
             "**bold** (ties all bold). *limit*: the least RMS error any controller could reach over the segment, "
             "causal or not, from the state at its start in the run with the least error "
             "(`gfvsi_tools.analysis.limit`). Segments from t = 0; the warm-up is listed under each table.", "",
             "## Verdict", ""]
    lines += [f"- {comparison.lines[s]}" for s in comparison.controllers]
    lines.append("")
    for scenario, names in comparison.controllers.items():
        lines += [f"## {scenario}", ""]
        if run_dirs.get(scenario):
            lines += ["Runs: " + ", ".join(f"{n} `{run_dirs[scenario][n]}`" for n in names), ""]
        lines += ["| segment | t (s) | " + " | ".join(names) + " | limit |",
                  "| --- | --- | " + " | ".join("---" for _ in names) + " | --- |"]
        rows = [e for e in comparison.verdict if e["scenario"] == scenario]
        compared = [s for s in runs[scenario][names[0]].segments if not s.plan.warmup]
        for number, segment in enumerate(compared):
            entries = {e["metric"]: e for e in rows[number * len(METRICS):(number + 1) * len(METRICS)]}
            where = entries[LIMITED]["segment"]
            bound = entries[LIMITED]["limit"]
            tripped = {name: _tripped_in(runs[scenario][name], segment.plan.index) for name in names}
            cells = " | ".join(_cell(entries, name, tripped[name]) for name in names)
            lines.append(f"| {where['event']} | {where['t_start']:.3f}-{where['t_end']:.3f} | {cells} | "
                         f"{'-' if bound is None else _number(bound) + ' %'} |")
        warm = comparison.warmup.get(scenario)
        if warm:
            any_run = next(iter(warm.values()))
            parts = [f"{n} {_pct(w['tracking_rms_pct'])} RMS, {_amps(w['tracking_peak_a'])} peak"
                     for n, w in warm.items()]
            lines += ["", f"Warm-up ({any_run['t_start']:.3f}-{any_run['t_end']:.3f} s, before the scenario proper, "
                      "not compared): " + "; ".join(parts) + "."]
        lines.append("")
        lines += [f"![{Path(f).stem}]({f})" for f in figure_files.get(scenario, [])]
        lines.append("")
    lines += ["## Keys of summary.json", "", "| metric | meaning |", "| --- | --- |"]
    lines += [f"| `{k}` | {v} |" for k, v in METRICS.items()]
    return "\n".join(lines) + "\n"


def _pct(value: float | None) -> str:
    return "-" if value is None else f"{value:.2f} %"


def _amps(value: float | None) -> str:
    return "-" if value is None else f"{value:.1f} A"


def _tripped_in(analysis: RunAnalysis, index: int) -> bool:
    segment = next((s for s in analysis.segments if s.plan.index == index), None)
    return bool(segment is not None and segment.tripped)


def write_comparison(comparison: Comparison, runs: dict[str, dict[str, RunAnalysis]], out_dir: str | Path, *,
                     run_dirs: dict[str, dict[str, str]] | None = None, warmup: bool = False,
                     executor: Executor | None = None) -> ComparisonFiles:
    """Write ``report.md``, ``summary.json`` and ``figures/`` of a comparison into ``out_dir``.

    Parameters
    ----------
    comparison : Comparison
        From :func:`compare` on ``runs``.
    runs : dict
        Scenario -> controller -> analysis, as given to :func:`compare`.
    out_dir : str or Path
        Created if missing.
    run_dirs : dict, optional
        Scenario -> controller -> the run's directory, named in the report.
    warmup : bool
        Draw the warm-up in the overlays too (default: from t = 0).
    executor : concurrent.futures.Executor, optional
        Draw the figures there (e.g. a process pool), side by side; by default one after the other here.

    Returns
    -------
    ComparisonFiles
    """
    out = Path(out_dir)
    fig_dir = out / "figures"
    fig_dir.mkdir(parents=True, exist_ok=True)
    figure_files: dict[str, list[str]] = {}
    written: list[Path] = []
    drawing = []
    for scenario, names in comparison.controllers.items():
        analyses = [runs[scenario][name] for name in names]
        entries = [e for e in comparison.verdict if e["scenario"] == scenario]
        drawing.append((scenario, [
            _draw(executor, figures.overlay_figure, analyses, fig_dir / f"{scenario}_overlay.png", title=scenario,
                  warmup=warmup),
            _draw(executor, figures.verdict_figure, entries, METRICS, fig_dir / f"{scenario}_verdict.png",
                  title=scenario)]))
    for scenario, drawn in drawing:
        paths = [d.result() for d in drawn]
        written += paths
        figure_files[scenario] = [str(p.relative_to(out)) for p in paths]
    params = next(iter(next(iter(runs.values())).values())).params
    summary = {
        "schema": SCHEMA,
        "rated": {"i_rms_a": params.i_rated_rms, "s_va": params.s_rated},
        "verdict_lines": comparison.lines,
        "verdict": comparison.verdict,
        "trips": comparison.trips,
        "warmup": comparison.warmup,
        "runs": run_dirs or {},
        "figures": figure_files,
        "key_docs": {"metrics": METRICS},
    }
    summary_path = out / "summary.json"
    summary_path.write_text(json.dumps(summary, indent=1, allow_nan=False) + "\n", encoding="utf-8")
    report_path = out / "report.md"
    report_path.write_text(_markdown(comparison, runs, figure_files, run_dirs or {}), encoding="utf-8")
    return ComparisonFiles(report_path, summary_path, written, [comparison.lines[s] for s in comparison.controllers])
