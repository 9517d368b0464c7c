"""``summary.json`` of a sweep: per controller, the stability boundary along each swept axis, worst cases, percentiles.

The boundary along an axis, for each combination of the other axes' values: the last stable and the first unstable
grid value, and (without Monte Carlo, for a preset with an LTI form) the value where the sampled-data loop loses
stability, found by bisection between them on the same loop figures the cases report
(:func:`~gfvsi_tools.sweep.evaluate.loop_figures`). With
Monte Carlo a grid point counts as stable only when every draw is, and each grid point gets its stable fraction.
"""

from __future__ import annotations

import itertools
import math
from typing import Any

import numpy as np
import pandas as pd

from inverter_plant.margin_sweep import scr

from ..presets import has_lti
from .evaluate import LOOP_COLUMNS, METRIC_COLUMNS, loop_figures, segment_columns
from .spec import PARAMETERS, Sweep

__all__ = ["BISECTIONS", "SUMMARY_SCHEMA", "boundaries", "column_docs", "summarise"]

SUMMARY_SCHEMA = "gfvsi.sweep.summary/1"
#: Halvings of the bracket between the last stable and the first unstable grid value: 1e-6 of its width.
BISECTIONS = 20
#: Metric -> the worse direction ("max": larger is worse).
WORST = {"rms_pct_max": "max", "tail_pct_max": "max", "peak_error_a": "max", "si_peak": "max",
         "pole_radius": "max", "slowest_damping": "min", "thd_pct_max": "max", "tdd_pct_max": "max"}
PERCENTILES = (5, 50, 95)


def _num(value: Any) -> Any:
    """JSON-safe: None for NaN and infinities, plain Python numbers."""
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    if isinstance(value, (int, np.integer)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        return float(value) if math.isfinite(value) else None
    return value


def column_docs(sweep: Sweep, frame: pd.DataFrame) -> dict[str, str]:
    """Meaning of every results column."""
    docs = {"controller": "controller preset", "case": "case number: grid point g, draw d -> g * n_draws + d"}
    if sweep.n_draws:
        docs["draw"] = "Monte-Carlo draw at the grid point"
    for name in sweep.parameters:
        parameter = PARAMETERS[name]
        docs[name] = f"{'swept' if name in sweep.axes else 'drawn'} {name} ({parameter.unit})"
    n_segments = sum(1 for column in frame.columns if column.endswith("_rms_pct") and column.startswith("seg"))
    return docs | LOOP_COLUMNS | METRIC_COLUMNS | segment_columns(n_segments)


def _bisect(sweep: Sweep, controller: str, values: dict[str, float], axis: str, low: float, high: float) -> float:
    """Return the value in ``[low, high]`` along ``axis`` where the loop goes from stable (low) to unstable (high)."""
    for _ in range(BISECTIONS):
        middle = 0.5 * (low + high)
        stable = loop_figures(sweep, controller, values | {axis: middle})["stable"]
        low, high = (middle, high) if stable else (low, middle)
    return 0.5 * (low + high)


def boundaries(sweep: Sweep, frame: pd.DataFrame, controller: str) -> dict[str, list[dict[str, Any]]]:
    """Per swept axis (two values or more), the boundary along it at each combination of the other axes."""
    rows = frame[frame["controller"] == controller]
    out: dict[str, list[dict[str, Any]]] = {}
    for axis, points in sweep.axes.items():
        if len(points) < 2:
            continue
        others = [name for name in sweep.axes if name != axis]
        order = sorted(points)
        lines = []
        for combination in itertools.product(*(sweep.axes[name] for name in others)):
            at = dict(zip(others, combination, strict=True))
            selected = rows
            for name, value in at.items():
                selected = selected[selected[name] == value]
            stable = [bool(selected[selected[axis] == value]["stable"].all()) for value in order]
            entry: dict[str, Any] = {"at": at, "stable_at_start": stable[0], "last_stable": None,
                                     "first_unstable": None, "boundary": None}
            lost = next((k for k, ok in enumerate(stable) if not ok), None)
            if lost is not None:
                entry["first_unstable"] = order[lost]
                if lost == 0:
                    entry["boundary"] = order[0]
                else:
                    entry["last_stable"] = order[lost - 1]
                    entry["boundary"] = (None if sweep.n_draws or not has_lti(controller) else
                                         _bisect(sweep, controller, at, axis, order[lost - 1], order[lost]))
            if sweep.n_draws:
                entry["stable_fraction"] = [float(selected[selected[axis] == v]["stable"].mean()) for v in order]
            if axis == "l_th" and entry["boundary"] is not None:
                entry["boundary_scr"] = _num(scr(sweep.params, entry["boundary"]))
            lines.append(entry)
        out[axis] = lines
    return out


def _worst_cases(sweep: Sweep, rows: pd.DataFrame) -> dict[str, Any]:
    worst: dict[str, Any] = {}
    for metric, direction in WORST.items():
        finite = rows[np.isfinite(rows[metric].astype(float))]
        if finite.empty:
            continue
        index = finite[metric].idxmax() if direction == "max" else finite[metric].idxmin()
        row = rows.loc[index]
        worst[metric] = {"value": _num(row[metric]), "case": int(row["case"]), "stable": bool(row["stable"]),
                         "values": {name: _num(row[name]) for name in sweep.parameters}}
    return worst


def _percentiles(rows: pd.DataFrame, columns: list[str]) -> dict[str, Any]:
    out = {}
    for column in columns:
        values = rows[column].astype(float).to_numpy()
        finite = values[np.isfinite(values)]
        entry: dict[str, Any] = {"finite": int(finite.size), "of": int(values.size)}
        if finite.size:
            entry |= {"min": float(finite.min()), "max": float(finite.max())}
            entry |= {f"p{p}": float(np.percentile(finite, p)) for p in PERCENTILES}
        out[column] = entry
    return out


def _grid_points(sweep: Sweep, rows: pd.DataFrame) -> list[dict[str, Any]]:
    """With Monte Carlo: per grid point, the stable fraction and the percentiles over its draws."""
    points = []
    for combination in itertools.product(*sweep.axes.values()):
        at = dict(zip(sweep.axes, combination, strict=True))
        selected = rows
        for name, value in at.items():
            selected = selected[selected[name] == value]
        points.append({"at": at, "stable_fraction": float(selected["stable"].mean()),
                       "percentiles": _percentiles(selected, ["rms_pct_max", "si_peak", "slowest_damping"])})
    return points


def summarise(sweep: Sweep, frame: pd.DataFrame) -> dict[str, Any]:
    """Return the content of ``summary.json``.

    Parameters
    ----------
    sweep : Sweep
    frame : pandas.DataFrame
        The results, one row per case and controller.
    """
    numeric = [c for c in (*LOOP_COLUMNS, *METRIC_COLUMNS) if c in frame and frame[c].dtype.kind == "f"]
    summary: dict[str, Any] = {
        "schema": SUMMARY_SCHEMA, "spec": str(sweep.path), "scenario": str(sweep.scenario_path),
        "controllers": list(sweep.controllers), "cases": len(sweep.cases), "runs": len(frame),
        "axes": sweep.axes, "draws": sweep.draws, "n_draws": sweep.n_draws, "bridge": sweep.bridge,
        "notes": list(sweep.notes), "results": {},
    }
    for controller in sweep.controllers:
        rows = frame[frame["controller"] == controller]
        entry: dict[str, Any] = {
            "stable_fraction": float(rows["stable"].mean()),
            "tripped": int(rows["tripped"].sum()),
            "boundaries": boundaries(sweep, frame, controller),
            "worst": _worst_cases(sweep, rows),
            "percentiles": _percentiles(rows, numeric),
        }
        if sweep.n_draws:
            entry["grid_points"] = _grid_points(sweep, rows)
        summary["results"][controller] = entry
    summary["columns"] = column_docs(sweep, frame)
    cleaned: dict[str, Any] = _clean(summary)
    return cleaned


def _clean(value: Any) -> Any:
    if isinstance(value, dict):
        return {str(k): _clean(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_clean(v) for v in value]
    return _num(value)
