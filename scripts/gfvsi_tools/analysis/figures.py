"""PNG figures of an analysed run (paper Figs. 6-8 style) and an overlay of runs.

Figures are drawn on :class:`matplotlib.figure.Figure` objects and rendered with the Agg backend, so no GUI and no
pyplot global state are involved.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from .pipeline import RunAnalysis, SegmentResult

DPI = 120


def _mark_events(ax: Axes, analysis: RunAnalysis) -> None:
    for segment in analysis.segments[1:]:
        ax.axvline(segment.t_start, color="0.5", linestyle=":", linewidth=1.0)
    for trip in analysis.trips:
        ax.axvline(trip.t, color="tab:red", linestyle="--", linewidth=1.0)


def _save(fig: Figure, path: Path) -> Path:
    fig.savefig(path, dpi=DPI, format="png")
    return path


def _title(analysis: RunAnalysis) -> str:
    controller = analysis.controller or "controller unknown"
    return f"{analysis.label} ({controller})"


def tracking_figure(analysis: RunAnalysis, path: Path) -> Path:
    """i_inv with i_ref (top) and the tracking error i_ref - i_inv (bottom), events dotted, trips dashed red."""
    run = analysis.run
    fig = Figure(figsize=(10, 6), layout="constrained")
    ax_i, ax_e = fig.subplots(2, 1, sharex=True)
    ax_i.plot(run.t, run.i_ref, color="tab:orange", linewidth=1.0, label="i_ref")
    ax_i.plot(run.t, run.i_inv, color="tab:blue", linewidth=0.8, label="i_inv")
    ax_i.set_ylabel("current (A)")
    ax_i.legend(loc="upper right")
    ax_i.set_title(f"{_title(analysis)}: output current and reference")
    ax_e.plot(run.t, run.i_ref - run.i_inv, color="tab:green", linewidth=0.8)
    ax_e.set_ylabel("tracking error i_ref - i_inv (A)")
    ax_e.set_xlabel("time (s)")
    for ax in (ax_i, ax_e):
        _mark_events(ax, analysis)
        ax.grid(True, alpha=0.3)
    return _save(fig, path)


def power_figure(analysis: RunAnalysis, path: Path) -> Path:
    """Per-cycle P and Q with their set-points (top) and v_pcc (bottom)."""
    run = analysis.run
    fig = Figure(figsize=(10, 6), layout="constrained")
    ax_p, ax_v = fig.subplots(2, 1, sharex=True)
    for segment in analysis.segments:
        pw = segment.power
        if len(pw):
            ax_p.step(pw.t_start, pw.p_w / 1e3, where="post", color="tab:blue",
                      label="P" if segment.plan.index == 0 else None)
            ax_p.step(pw.t_start, pw.q_var / 1e3, where="post", color="tab:purple",
                      label="Q" if segment.plan.index == 0 else None)
        bounds = [segment.t_start, segment.t_end]
        if segment.plan.p_ref_w is not None:
            ax_p.plot(bounds, [segment.plan.p_ref_w / 1e3] * 2, color="tab:blue", linestyle="--", linewidth=1.0,
                      label="P_ref" if segment.plan.index == 0 else None)
        if segment.plan.q_ref_var is not None:
            ax_p.plot(bounds, [segment.plan.q_ref_var / 1e3] * 2, color="tab:purple", linestyle="--", linewidth=1.0,
                      label="Q_ref" if segment.plan.index == 0 else None)
    ax_p.set_ylabel("P (kW), Q (kvar), per cycle")
    ax_p.legend(loc="upper right")
    ax_p.set_title(f"{_title(analysis)}: power output and PCC voltage")
    ax_v.plot(run.t, run.v_pcc, color="tab:red", linewidth=0.8)
    ax_v.set_ylabel("v_pcc (V)")
    ax_v.set_xlabel("time (s)")
    for ax in (ax_p, ax_v):
        _mark_events(ax, analysis)
        ax.grid(True, alpha=0.3)
    return _save(fig, path)


def spectrum_figure(analysis: RunAnalysis, segment: SegmentResult, path: Path) -> Path | None:
    """Harmonic groups of a segment in % of rated current with the IEEE 519 limits; None without harmonic windows."""
    if segment.harmonics is None:
        return None
    config = analysis.config
    orders = np.arange(1, config.max_order + 1)
    pct = 100.0 * segment.harmonics.groups_a[1:] / analysis.params.i_rated_rms
    limits = np.array([np.nan] + [config.harmonic_limit_pct(h) for h in orders[1:]])
    fig = Figure(figsize=(10, 4.5), layout="constrained")
    ax = fig.subplots()
    colours = ["tab:blue"] + ["tab:red" if p > lim else "tab:green" for p, lim in zip(pct[1:], limits[1:], strict=True)]
    ax.bar(orders, np.maximum(pct, 1e-6), color=colours, width=0.7)
    ax.step(orders, limits, where="mid", color="k", linestyle="--", linewidth=1.0, label="IEEE 519 limit")
    ax.set_yscale("log")
    ax.set_ylim(1e-3, 200)
    ax.set_xlabel("harmonic order h (f = h x 60 Hz)")
    ax.set_ylabel("harmonic group current (% of rated RMS)")
    h = segment.harmonics
    thd = "n/a" if h.thd_pct is None else f"{h.thd_pct:.2f} %"
    ax.set_title(
        f"{_title(analysis)}, segment {segment.plan.index} ({segment.t_start:.3f}-{segment.t_end:.3f} s): "
        f"THD {thd}, TDD {h.tdd_pct:.2f} %, limits {'pass' if h.limits_pass else 'FAIL'}"
    )
    ax.legend(loc="upper right")
    ax.grid(True, which="both", alpha=0.3)
    return _save(fig, path)


def overlay_figure(analyses: list[RunAnalysis], path: Path) -> Path:
    """Plot runs on one time axis: i_inv (and the first run's i_ref), tracking error, per-cycle P; return the path."""
    fig = Figure(figsize=(10, 8), layout="constrained")
    ax_i, ax_e, ax_p = fig.subplots(3, 1, sharex=True)
    first = analyses[0].run
    ax_i.plot(first.t, first.i_ref, color="k", linewidth=0.8, linestyle="--", label=f"i_ref ({analyses[0].label})")
    for analysis in analyses:
        run, name = analysis.run, _title(analysis)
        ax_i.plot(run.t, run.i_inv, linewidth=0.8, label=f"i_inv {name}")
        ax_e.plot(run.t, run.i_ref - run.i_inv, linewidth=0.8, label=name)
        t_cyc = np.concatenate([s.power.t_start for s in analysis.segments])
        p_cyc = np.concatenate([s.power.p_w for s in analysis.segments])
        ax_p.step(t_cyc, p_cyc / 1e3, where="post", label=name)
    ax_i.set_ylabel("current (A)")
    ax_i.set_title("comparison: " + " vs ".join(a.label for a in analyses))
    ax_e.set_ylabel("tracking error (A)")
    ax_p.set_ylabel("P per cycle (kW)")
    ax_p.set_xlabel("time (s)")
    for ax in (ax_i, ax_e, ax_p):
        _mark_events(ax, analyses[0])
        ax.grid(True, alpha=0.3)
        ax.legend(loc="upper right", fontsize="small")
    return _save(fig, path)
