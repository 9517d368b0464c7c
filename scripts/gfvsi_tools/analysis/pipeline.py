"""Analysis of one run: segment at the scenario's events and compute every metric per segment."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from gfvsi_bringup.design_range import RangeWarning, range_warnings
from gfvsi_bringup.scenario import Scenario, ScenarioError, SegmentPlan, find_scenario, load_scenario, plan_segments
from inverter_plant import ParameterError, SystemParameters, load_parameters

from .bag_reader import RunData, read_run, resolve_bag_path
from .config import AnalysisConfig, load_analysis_config
from .harmonics import HarmonicSummary, HarmonicWindow, analyse_windows, summarise_windows
from .power import CyclePower, per_cycle_power
from .stability import Oscillation, Trip, detect_growing_oscillation, find_trips
from .transient import StepResponse, step_response

#: |v_inv| at or above this fraction of v_dc counts as saturated.
SATURATION_FRACTION = 0.999


@dataclass
class SegmentResult:
    """Metrics of one segment (units in the names: _a A, _pct %, _w W, _var var, _s s).

    Attributes
    ----------
    plan : SegmentPlan
        Bounds, starting events and set-points.
    t_start, t_end : float
        First sample time and end time (last sample + Ts), s.
    steps : int
        Samples in the segment.
    tracking_rms_a, tracking_peak_a : float or None
        RMS and peak |i_ref - i_inv| over the segment (steps with a reference), A.
    tracking_rms_pct, tracking_peak_pct : float or None
        The same in % of rated RMS current.
    windows : list of HarmonicWindow
        Harmonic windows (IEC 61000-4-7).
    harmonics : HarmonicSummary or None
        Aggregate over the windows; None when the segment is too short.
    power : CyclePower
        Per-cycle fundamental P and Q.
    p_w, q_var : float or None
        Steady-state P and Q: mean over the last ``steady_cycles`` cycles.
    p_err_w, q_err_var : float or None
        ``p_w - p_ref_w`` and ``q_var - q_ref_var`` when set-points are known.
    response : StepResponse
        Settling and overshoot of i_inv after the segment's event.
    oscillation : Oscillation
        Growing-oscillation check (before any trip).
    tripped : bool
        Protection was tripped at any sample of the segment.
    v_inv_saturated_pct : float or None
        Share of steps with |v_inv| at the dc-bus limit, %.
    tail_rms_pct : float or None
        RMS |i_ref - i_inv| over the segment's last ``steady_cycles`` cycles (where the steady P and Q are taken), %
        of rated RMS current: what is left once the event's transient has died out.
    tracking_limit_pct : float or None
        The least RMS error any controller could reach over the segment from the run's state at its start, % of
        rated RMS (:mod:`gfvsi_tools.analysis.limit`); None unless asked for, for the warm-up, or when the grid
        impedance is unknown.
    """

    plan: SegmentPlan
    t_start: float
    t_end: float
    steps: int
    tracking_rms_a: float | None
    tracking_peak_a: float | None
    tracking_rms_pct: float | None
    tracking_peak_pct: float | None
    windows: list[HarmonicWindow]
    harmonics: HarmonicSummary | None
    power: CyclePower
    p_w: float | None
    q_var: float | None
    p_err_w: float | None
    q_err_var: float | None
    response: StepResponse
    oscillation: Oscillation
    tripped: bool
    v_inv_saturated_pct: float | None
    tail_rms_pct: float | None = None
    tracking_limit_pct: float | None = None


@dataclass
class RunAnalysis:
    """Everything computed for one bag."""

    label: str
    run: RunData
    scenario: Scenario | None
    params: SystemParameters
    config: AnalysisConfig
    segments: list[SegmentResult]
    trips: list[Trip]
    notes: list[str] = field(default_factory=list)
    #: where the grid left the box the controller in charge was designed for (gfvsi_bringup.design_range)
    design_warnings: list[RangeWarning] = field(default_factory=list)

    @property
    def controller(self) -> str | None:
        """Controller from the bag's voltage commands, else from the scenario."""
        if self.run.controller is not None:
            return self.run.controller
        return self.scenario.controller if self.scenario else None

    @property
    def unstable(self) -> bool:
        """A growing oscillation was found in some segment."""
        return any(s.oscillation.growing for s in self.segments)


def run_label(bag: Path) -> str:
    """Name of a run: the run directory for ``<run>/bag``, else the bag directory name."""
    return bag.parent.name if bag.name == "bag" and bag.parent.name else bag.name


def _tracking(error: np.ndarray, i_rated_rms: float) -> tuple[float | None, ...]:
    valid = error[~np.isnan(error)]
    if valid.size == 0:
        return None, None, None, None
    rms = float(np.sqrt(np.mean(valid**2)))
    peak = float(np.max(np.abs(valid)))
    return rms, peak, 100.0 * rms / i_rated_rms, 100.0 * peak / i_rated_rms


def _steady(values: np.ndarray, cycles: int) -> float | None:
    return float(np.mean(values[-cycles:])) if values.size else None


def _segment(
    run: RunData,
    plan: SegmentPlan,
    index: slice,
    prev_peak: float,
    params: SystemParameters,
    config: AnalysisConfig,
    trip_index: int | None,
) -> SegmentResult:
    t, i_inv, v_pcc = run.t[index], run.i_inv[index], run.v_pcc[index]
    error = run.i_ref[index] - i_inv
    rms, peak, rms_pct, peak_pct = _tracking(error, params.i_rated_rms)
    tail_pct = _tracking(error[-max(1, round(config.steady_cycles / (params.f0 * run.ts))):], params.i_rated_rms)[2]
    windows = analyse_windows(t, i_inv, params.f0, params.i_rated_rms, config)
    power = per_cycle_power(t, v_pcc, i_inv, params.f0)
    p_w, q_var = _steady(power.p_w, config.steady_cycles), _steady(power.q_var, config.steady_cycles)
    response = step_response(
        t,
        i_inv,
        prev_peak,
        params.f0,
        bands_pct=config.settling_bands_pct,
        steady_cycles=config.steady_cycles,
        max_order=config.fit_max_order,
        min_step_a=config.min_step_pct / 100.0 * params.i_rated_peak,
    )
    start = index.start or 0
    healthy = error if trip_index is None or trip_index >= index.stop else error[: max(0, trip_index - start)]
    oscillation = detect_growing_oscillation(
        healthy,
        run.ts,
        params.f0,
        params.i_rated_rms,
        min_cycles=config.osc_min_cycles,
        growth_per_cycle=config.osc_growth_per_cycle,
        min_error_pct=config.osc_min_error_pct,
    )
    v_inv = run.v_inv[index]
    v_inv = v_inv[~np.isnan(v_inv)]
    saturated = 100.0 * float(np.mean(np.abs(v_inv) >= SATURATION_FRACTION * params.v_dc)) if v_inv.size else None
    return SegmentResult(
        plan=plan,
        t_start=float(t[0]),
        t_end=float(t[-1] + run.ts),
        steps=int(t.size),
        tracking_rms_a=rms,
        tracking_peak_a=peak,
        tracking_rms_pct=rms_pct,
        tracking_peak_pct=peak_pct,
        windows=windows,
        harmonics=summarise_windows(windows, params.i_rated_rms, config),
        power=power,
        p_w=p_w,
        q_var=q_var,
        p_err_w=None if p_w is None or plan.p_ref_w is None else p_w - plan.p_ref_w,
        q_err_var=None if q_var is None or plan.q_ref_var is None else q_var - plan.q_ref_var,
        response=response,
        oscillation=oscillation,
        tripped=bool(np.any(run.tripped[index])),
        v_inv_saturated_pct=saturated,
        tail_rms_pct=tail_pct,
    )


def analyse_run(
    run: RunData,
    scenario: Scenario | None,
    *,
    params: SystemParameters | None = None,
    config: AnalysisConfig | None = None,
    label: str | None = None,
    limit: bool = False,
) -> RunAnalysis:
    """Segment a run at its scenario events and compute every metric.

    Parameters
    ----------
    run : RunData
        Signals read from the bag.
    scenario : Scenario or None
        Events and set-points; None analyses the run as one segment without set-points.
    params : SystemParameters, optional
        Ratings (Table I); defaults to ``inverter_plant.load_parameters()``.
    config : AnalysisConfig, optional
        Defaults to the shipped ``config/analysis.yaml``.
    label : str, optional
        Run name; defaults to the run directory name.
    limit : bool
        Also compute each segment's tracking limit (a sparse QP, ~0.1 s per segment).

    Returns
    -------
    RunAnalysis
    """
    params = params or load_parameters()
    config = config or load_analysis_config()
    notes = list(run.notes)
    t_end = float(run.t[-1] + run.ts)
    if scenario is None:
        notes.append("no scenario.yaml beside the bag: the whole run is analysed as one segment, without set-points")
    elif scenario.duration is not None and t_end < scenario.duration - 1.5 * run.ts:
        notes.append(f"the run ended at t = {t_end:.4f} s, before the scenario duration {scenario.duration:g} s")
    plans = plan_segments(scenario, float(run.t[0]), t_end)
    bounds = [int(np.clip(round((p.t_start - run.t[0]) / run.ts), 0, run.n_steps)) for p in plans] + [run.n_steps]
    currents = {"i_inv": run.i_inv} | ({"i_l": run.i_l} if run.i_l is not None else {})
    trips = find_trips(run.step, run.t, run.tripped, currents, params.trip_current, run.trip_log)
    trip_index = int(np.argmax(run.tripped)) if trips else None
    segments: list[SegmentResult] = []
    prev_peak = 0.0
    for plan, start, stop in zip(plans, bounds[:-1], bounds[1:], strict=True):
        if stop <= start:
            notes.append(f"segment {plan.index} ({plan.label}) has no samples and is skipped")
            continue
        segment = _segment(run, plan, slice(start, stop), prev_peak, params, config, trip_index)
        if limit and not plan.warmup and not segment.tripped:
            from .limit import segment_limit_pct  # here: an analysis without the limit need not load its solver

            segment.tracking_limit_pct = segment_limit_pct(params, run.t, run.i_ref, run.i_inv, run.v_inv,
                                                           plan.t_start, plan.t_end, plan.l_th_h, plan.r_th_ohm)
        segments.append(segment)
        if segment.response.peak_ss_a is not None:
            prev_peak = segment.response.peak_ss_a
    return RunAnalysis(
        label=label or run_label(run.bag),
        run=run,
        scenario=scenario,
        params=params,
        config=config,
        segments=segments,
        trips=trips,
        notes=notes,
        design_warnings=range_warnings(scenario) if scenario is not None and scenario.controllers else [],
    )


def analyse_bag(
    path: str | Path,
    *,
    scenario_path: str | Path | None = None,
    params: SystemParameters | None = None,
    config: AnalysisConfig | None = None,
    limit: bool = False,
) -> RunAnalysis:
    """Read a bag and its scenario file (``scenario.yaml`` beside the bag unless given) and analyse it.

    The ratings, Ts and limits are those of ``params`` if given, else of the system file the run recorded (the
    scenario's ``system``: ``<run>/system.yaml``, which the runner writes); a run that recorded none (made before
    runs did, or a bag recorded by hand) is analysed with the shipped system file, and its notes say so.

    Raises
    ------
    BagFormatError
        If the bag is unusable.
    ScenarioError
        If the scenario file is malformed, or the system file it names cannot be read.
    """
    bag = resolve_bag_path(path)
    found = Path(scenario_path) if scenario_path is not None else find_scenario(bag)
    scenario = load_scenario(found) if found is not None else None
    note = None
    if params is None and scenario is not None and scenario.system is not None:
        try:
            params = load_parameters(scenario.system)
        except ParameterError as error:
            raise ScenarioError(f"{found}: the run's system file cannot be read: {error}") from None
    elif params is None:
        params = load_parameters()
        note = (f"the run records no system file: analysed with the ratings of the shipped one "
                f"({params.s_rated:g} VA, {params.v_rms:g} V, {params.f0:g} Hz); give its own with --system")
    analysis = analyse_run(read_run(bag, default_ts=params.ts), scenario, params=params, config=config, limit=limit)
    if note is not None:
        analysis.notes.append(note)
    return analysis
