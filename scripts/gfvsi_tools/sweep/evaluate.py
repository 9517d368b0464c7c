"""One case of a sweep with one controller: the sampled-data loop at the case's parameters, and the run's metrics.

The run is :func:`gfvsi_tools.in_process.simulate_scenario` (the nodes' plant, PLL, reference generator and controller
code) and its metrics are :func:`gfvsi_tools.analysis.pipeline.analyse_run`'s, per segment, as ``analyze_bag``
computes them from a bag; the loop figures are :func:`inverter_plant.sampled_loop.analyse_loop`'s, at every grid
impedance the run visits (one, when ``l_th`` and ``r_th`` are swept), the worst of them kept.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any

import control

from gfvsi_bringup.scenario import Scenario, plan_segments
from gfvsi_interfaces.schema import PLANT_NODE
from inverter_plant import SystemParameters
from inverter_plant.sampled_loop import analyse_loop
from pll_refgen.config import RefgenConfig

from ..analysis.pipeline import analyse_run
from ..in_process import simulate_scenario
from ..presets import controller_system, has_lti
from .spec import PARAMETERS, Case, Sweep

__all__ = ["LOOP_COLUMNS", "METRIC_COLUMNS", "evaluate", "loop_figures", "segment_columns"]

#: Columns from the sampled-data loop -> meaning.
LOOP_COLUMNS: dict[str, str] = {
    "stable": "the sampled-data loop (plant, ZOH, one-sample delay, controller) is stable at every grid impedance "
              "of the run: all closed-loop poles inside the unit circle; for a preset without an LTI form (its "
              "other loop columns NaN), the run's: no trip and no growing oscillation",
    "pole_radius": "largest closed-loop pole modulus (< 1: stable)",
    "si_peak": "peak input sensitivity |S_i| (1 / modulus margin); inf when unstable",
    "slowest_damping": "damping ratio of the least damped loop mode, the controller resonators' own poles left out "
                       "(< 0: that mode is unstable; a loop can also be unstable through a resonator pole, see "
                       "stable)",
    "gm_db": "gain margin of the loop broken at the bridge command, dB (-inf when unstable)",
    "pm_deg": "phase margin, deg (-inf when unstable)",
}
#: Columns from the run (the analyze_bag metrics) -> meaning; per-segment ones are listed by :func:`segment_columns`.
METRIC_COLUMNS: dict[str, str] = {
    "rms_pct_max": "largest per-segment RMS tracking error |i_ref - i_inv| (after t = 0), % of rated RMS current",
    "tail_pct_max": "largest per-segment tail error (RMS over the segment's last steady_cycles cycles), %",
    "peak_error_a": "largest |i_ref - i_inv| after t = 0, A",
    "thd_pct_max": "largest per-segment THD of i_inv (IEC 61000-4-7 groups 2..50), % (NaN: no full window)",
    "tdd_pct_max": "largest per-segment TDD of i_inv, % of rated RMS current",
    "tripped": "the over-current protection tripped",
    "trip_reason": "the plant's trip message, empty if it did not trip",
    "growing_oscillation": "the analysis found a growing oscillation (instability) in some segment",
}
_SEGMENT = {"rms_pct": "RMS tracking error, %", "tail_pct": "tail error, %", "peak_a": "peak |i_ref - i_inv|, A",
            "thd_pct": "THD of i_inv, %", "tdd_pct": "TDD of i_inv, %"}

_SYSTEMS: dict[str, control.StateSpace] = {}


def segment_columns(n_segments: int) -> dict[str, str]:
    """Per-segment columns ``seg<k>_<metric>`` of a run with ``n_segments`` segments after t = 0 -> meaning."""
    return {f"seg{k}_{key}": f"segment {k}: {text}" for k in range(n_segments) for key, text in _SEGMENT.items()}


def _system(sweep: Sweep, controller: str) -> control.StateSpace:
    """Return the preset as an LTI system, loaded once per process (it depends on the shipped design only)."""
    if controller not in _SYSTEMS:
        _SYSTEMS[controller] = controller_system(controller, sweep.params)
    return _SYSTEMS[controller]


def case_inputs(sweep: Sweep, controller: str, values: dict[str, float]) -> tuple[Scenario, SystemParameters,
                                                                                   RefgenConfig]:
    """Return the scenario, plant and PLL settings of a case: the sweep's, with the case's values in place.

    Parameters
    ----------
    sweep : Sweep
    controller : str
    values : dict of str to float
        Parameter -> value (:data:`~gfvsi_tools.sweep.spec.PARAMETERS`).

    Returns
    -------
    scenario : Scenario
        With the grid parameters in its initial values (the sweep removed their events).
    params : SystemParameters
        With the component scales applied.
    refgen : RefgenConfig
        With the PLL tuning applied.
    """
    scenario = sweep.scenarios[controller]
    grid = {PARAMETERS[n].target: v for n, v in values.items() if PARAMETERS[n].kind == "grid"}
    if grid:
        initial = dict(scenario.initial)
        initial[PLANT_NODE] = dict(initial.get(PLANT_NODE, {})) | grid
        scenario = dataclasses.replace(scenario, initial=initial)
    scaled = {PARAMETERS[n].target: getattr(sweep.params, PARAMETERS[n].target) * v for n, v in values.items()
              if PARAMETERS[n].kind == "component"}
    params = sweep.params.model_copy(update=scaled) if scaled else sweep.params
    pll = {PARAMETERS[n].target: v for n, v in values.items() if PARAMETERS[n].kind == "pll"}
    refgen = sweep.refgen.model_copy(update={"pll": sweep.refgen.pll.model_copy(update=pll)}) if pll else sweep.refgen
    return scenario, params, refgen


def _impedances(sweep: Sweep, scenario: Scenario) -> list[tuple[float, float]]:
    """Every (L_Th, R_Th) the run holds (H, Ohm), in order of appearance; the plant starts at (0, 0)."""
    duration = sweep.duration if sweep.duration is not None else scenario.duration
    assert duration is not None
    found: list[tuple[float, float]] = []
    for plan in plan_segments(scenario, -scenario.warmup, duration):
        point = (plan.l_th_h or 0.0, plan.r_th_ohm or 0.0)
        if point not in found:
            found.append(point)
    return found


def loop_figures(sweep: Sweep, controller: str, values: dict[str, float]) -> dict[str, Any]:
    """Return the :data:`LOOP_COLUMNS` of a case: :func:`~inverter_plant.sampled_loop.analyse_loop` per impedance.

    The worst over the impedances the run visits: stable only if stable at all, the largest pole radius and |S_i|,
    the smallest damping and margins.
    """
    scenario, params, _ = case_inputs(sweep, controller, values)
    points = [analyse_loop(params, _system(sweep, controller), l_th, r_th)
              for l_th, r_th in _impedances(sweep, scenario)]
    return {"stable": all(p.stable for p in points), "pole_radius": max(p.pole_radius for p in points),
            "si_peak": max(p.si_peak for p in points), "slowest_damping": min(p.slowest_damping for p in points),
            "gm_db": min(p.gm_db for p in points), "pm_deg": min(p.pm_deg for p in points)}


def _worst(values: list[float | None]) -> float:
    known = [v for v in values if v is not None and not math.isnan(v)]
    return float(max(known)) if known else math.nan


def _number(value: float | None) -> float:
    return math.nan if value is None else float(value)


def evaluate(sweep: Sweep, controller: str, case: Case) -> dict[str, Any]:
    """Return the results row of ``case`` run by ``controller``.

    Returns
    -------
    dict
        ``controller``, ``case``, the case's parameters by their SPEC names (and ``draw`` with Monte Carlo), then
        :data:`LOOP_COLUMNS`, :data:`METRIC_COLUMNS` and the :func:`segment_columns` of the run's segments after
        t = 0. Missing figures (no full harmonic window) are NaN.
    """
    scenario, params, refgen = case_inputs(sweep, controller, case.values)
    row: dict[str, Any] = {"controller": controller, "case": case.index}
    if case.draw is not None:
        row["draw"] = case.draw
    row |= case.values
    lti = has_lti(controller)
    row |= loop_figures(sweep, controller, case.values) if lti else dict.fromkeys(LOOP_COLUMNS, math.nan)
    run = simulate_scenario(scenario, [controller], params=params, bridge=sweep.bridge, duration=sweep.duration,
                            refgen=refgen, nominal=sweep.params)
    analysis = analyse_run(run.data, scenario, params=params, config=sweep.analysis)
    segments = [s for s in analysis.segments if not s.plan.warmup]
    row |= {
        "rms_pct_max": _worst([s.tracking_rms_pct for s in segments]),
        "tail_pct_max": _worst([s.tail_rms_pct for s in segments]),
        "peak_error_a": _worst([s.tracking_peak_a for s in segments]),
        "thd_pct_max": _worst([s.harmonics.thd_pct if s.harmonics else None for s in segments]),
        "tdd_pct_max": _worst([s.harmonics.tdd_pct if s.harmonics else None for s in segments]),
        "tripped": bool(run.data.tripped.any()),
        "trip_reason": run.trip_reason,
        "growing_oscillation": analysis.unstable,
    }
    if not lti:
        row["stable"] = not (row["tripped"] or analysis.unstable)
    for k, s in enumerate(segments):
        row |= {f"seg{k}_rms_pct": _number(s.tracking_rms_pct), f"seg{k}_tail_pct": _number(s.tail_rms_pct),
                f"seg{k}_peak_a": _number(s.tracking_peak_a),
                f"seg{k}_thd_pct": _number(s.harmonics.thd_pct if s.harmonics else None),
                f"seg{k}_tdd_pct": _number(s.harmonics.tdd_pct if s.harmonics else None)}
    return row
