"""Figures of a sweep: heat maps over two swept axes, the stability boundary against SCR, Monte-Carlo histograms."""

from __future__ import annotations

import itertools
import math
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from inverter_plant.margin_sweep import scr

from .spec import PARAMETERS, Sweep

__all__ = ["write_figures"]

_HISTOGRAM_METRICS = (("rms_pct_max", "largest segment RMS error, % of rated"), ("si_peak", "peak |S_i|"),
                      ("slowest_damping", "slowest loop-mode damping"))


def _label(name: str) -> str:
    parameter = PARAMETERS[name]
    scale = 1e3 if parameter.unit == "H" else 1.0
    return f"{name} ({'mH' if scale == 1e3 else parameter.unit})"


def _scaled(name: str, values: Any) -> Any:
    return np.asarray(values, dtype=float) * (1e3 if PARAMETERS[name].unit == "H" else 1.0)


def _heat_maps(sweep: Sweep, frame: pd.DataFrame, path: Path) -> Path:
    import matplotlib.pyplot as plt
    from matplotlib.colors import LogNorm

    x_axis, y_axis = list(sweep.axes)[:2]
    fixed = {name: sweep.axes[name][0] for name in list(sweep.axes)[2:]}
    rows = frame
    for name, value in fixed.items():
        rows = rows[rows[name] == value]
    xs, ys = sweep.axes[x_axis], sweep.axes[y_axis]
    panels = (("rms_pct_max", "largest segment RMS error (%)", "max"),
              ("slowest_damping", "slowest loop-mode damping", "min"))
    fig, axes = plt.subplots(len(panels), len(sweep.controllers), figsize=(4.2 * len(sweep.controllers), 7.0),
                             squeeze=False)
    for column, controller in enumerate(sweep.controllers):
        mine = rows[rows["controller"] == controller]
        grouped = mine.groupby([y_axis, x_axis])
        stable = grouped["stable"].all()
        for row, (metric, title, how) in enumerate(panels):
            values = grouped[metric].max() if how == "max" else grouped[metric].min()
            grid = np.array([[values.get((y, x), np.nan) for x in xs] for y in ys], dtype=float)
            axis = axes[row, column]
            positive = grid[np.isfinite(grid)]
            norm = LogNorm() if metric == "rms_pct_max" and positive.size and positive.min() > 0.0 else None
            image = axis.pcolormesh(_scaled(x_axis, xs), _scaled(y_axis, ys), grid, shading="nearest", norm=norm,
                                    cmap="viridis" if how == "min" else "magma")
            fig.colorbar(image, ax=axis)
            unstable = [(x, y) for x, y in itertools.product(xs, ys) if not stable.get((y, x), True)]
            if unstable:
                axis.plot(_scaled(x_axis, [p[0] for p in unstable]), _scaled(y_axis, [p[1] for p in unstable]),
                          "x", color="w", markersize=5, label="unstable loop")
                axis.legend(loc="upper left", fontsize=7)
            axis.set_title(f"{controller}: {title}", fontsize=9)
            axis.set_xlabel(_label(x_axis))
            axis.set_ylabel(_label(y_axis))
    note = ", ".join(f"{name} = {value:g}" for name, value in fixed.items())
    fig.suptitle(sweep.path.name + (": worst over the draws" if sweep.n_draws else "") + (f" ({note})" if note else ""))
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path


def _boundary_scr(sweep: Sweep, frame: pd.DataFrame, summary: dict[str, Any], path: Path) -> Path:
    import matplotlib.pyplot as plt

    others = [name for name in sweep.axes if name != "l_th"]
    fig, (left, right) = plt.subplots(1, 2, figsize=(12.5, 4.8))
    styles = ("-", "--", ":", "-.")
    for c, controller in enumerate(sweep.controllers):
        color = f"C{c}"
        mine = frame[(frame["controller"] == controller) & (frame["l_th"] > 0.0)]
        combos = list(itertools.product(*(sweep.axes[name] for name in others)))[:len(styles)]
        for style, combination in zip(styles, combos, strict=False):
            selected = mine
            for name, value in zip(others, combination, strict=True):
                selected = selected[selected[name] == value]
            line = selected.groupby("l_th").agg(damping=("slowest_damping", "min"), rms=("rms_pct_max", "max"))
            x = [scr(sweep.params, v) for v in line.index]
            tag = ", ".join(f"{n} = {v:g}" for n, v in zip(others, combination, strict=True))
            left.semilogx(x, line["damping"], style, color=color, label=f"{controller} {tag}".strip())
            right.semilogx(x, line["rms"], style, color=color, label=f"{controller} {tag}".strip())
        for entry in summary["results"][controller]["boundaries"].get("l_th", []):
            if entry.get("boundary_scr"):
                left.axvline(entry["boundary_scr"], color=color, linewidth=0.8, alpha=0.6)
    left.axhline(0.0, color="k", linewidth=1)
    left.set_ylabel("slowest loop-mode damping (< 0: unstable)")
    right.set_ylabel("largest segment RMS error, % of rated")
    right.set_yscale("log")
    from matplotlib.ticker import NullFormatter

    for axis in (left, right):
        axis.xaxis.set_minor_formatter(NullFormatter())
        axis.invert_xaxis()
        axis.set_xlabel("short-circuit ratio SCR (weaker grid to the right)")
        axis.grid(True, which="both", alpha=0.3)
    left.legend(fontsize=7, ncol=2)
    fig.suptitle(f"{sweep.path.name}: loop damping and tracking against grid strength; vertical lines: the "
                 "bisected stability boundary")
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path


def _histograms(sweep: Sweep, frame: pd.DataFrame, path: Path) -> Path:
    import matplotlib.pyplot as plt

    points = list(itertools.product(*sweep.axes.values())) or [()]
    fig, axes = plt.subplots(len(points), len(_HISTOGRAM_METRICS), figsize=(13.0, 3.2 * len(points)),
                             squeeze=False)
    for r, point in enumerate(points):
        selected = frame
        for name, value in zip(sweep.axes, point, strict=True):
            selected = selected[selected[name] == value]
        where = ", ".join(f"{n} = {v:g}" for n, v in zip(sweep.axes, point, strict=True))
        for k, (metric, label) in enumerate(_HISTOGRAM_METRICS):
            axis = axes[r, k]
            every = selected[metric].astype(float).to_numpy()
            every = every[np.isfinite(every)]
            bins = np.histogram_bin_edges(every, bins=30) if every.size else 30
            for c, controller in enumerate(sweep.controllers):
                mine = selected[selected["controller"] == controller]
                values = mine[metric].astype(float).to_numpy()
                unstable = int((~mine["stable"]).sum())
                axis.hist(values[np.isfinite(values)], bins=bins, alpha=0.5, color=f"C{c}",
                          label=f"{controller} ({unstable} of {values.size} unstable)")
            axis.set_xlabel(label)
            axis.set_title(where, fontsize=9)
            axis.legend(fontsize=7)
    fig.suptitle(f"{sweep.path.name}: {sweep.n_draws} draws of " + ", ".join(
        f"{name} ~ {text}" for name, text in sweep.draws.items()), fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path


def write_figures(sweep: Sweep, frame: pd.DataFrame, summary: dict[str, Any], out: Path) -> list[Path]:
    """Write the figures that fit the sweep into ``out``; return their paths.

    ``heatmaps.png`` with two swept axes or more (the first two; the others at their first value),
    ``boundary_scr.png`` when ``l_th`` is swept, ``histograms.png`` with Monte Carlo (one row per grid point).
    """
    import matplotlib

    matplotlib.use("Agg")
    written = []
    if len(sweep.axes) >= 2:
        written.append(_heat_maps(sweep, frame, out / "heatmaps.png"))
    if len(sweep.axes.get("l_th", [])) >= 2 and not math.isinf(max(sweep.axes["l_th"])):
        written.append(_boundary_scr(sweep, frame, summary, out / "boundary_scr.png"))
    if sweep.n_draws:
        written.append(_histograms(sweep, frame, out / "histograms.png"))
    return written
