"""PR design helper: gains for the paper's specification, checked on the discrete loop at several grid impedances.

Design rules (Yazdani & Iravani's current-loop design, adapted to the LCL and the digital delay):

* ``kp = 2 pi f_x (L_f + L_g)``: the crossover ``f_x`` of the L-filter approximation (the loop's "bandwidth").
* Resonators at 1, 3, 5, 7 ``w0`` with cut-off ``omega_c``: together they may cost ``phase_budget`` degrees at
  the crossover (``R_h(j w) ~ 2 k_h omega_c / (j w)`` for ``w >> h w0``), so
  ``sum_h k_h = budget kp 2 pi f_x / (2 omega_c)``, half of it on the fundamental, a sixth on each harmonic.
  That approximation holds only for a crossover far above the resonances; below them (``pr_paper``'s 18 Hz) it
  leaves the loop gain at ``w0`` near 0.45. So the rule only gives the proportions and the smallest gains:
  :func:`size_resonators` then scales them by the largest common factor with which the loop still meets the spec
  (``Spec.resonator_sizing = "margins"``, the default; ``"budget"`` keeps the rule's gains).
* Capacitor-current active damping ``k_ad`` (Ohm), when allowed, is chosen from a grid to maximise the phase margin
  at the stiff grid subject to closed-loop stability and a gain margin of at least ``gm_floor_db``.

What follows from the plant is derived from it (:meth:`Spec.for_plant`): the crossover, when not given, is
``CROSSOVER_PER_F_SW`` (3/40) of the switching frequency, where the 1.5 samples of computation and PWM delay cost
40.5 deg of phase whatever f_sw (Table I: the paper's 1.5 kHz at 20 kHz); the grid inductances checked, when not
given, are ``CHECK_POINTS`` (5) evenly spaced over the system file's ``l_th_range_h``, ends included (Table I: 0 to
0.53 mH; they give the shipped gains as the three points 0, 0.1, 0.53 mH did).

Every candidate is judged with :func:`pr_baseline.loop.analyse` (exact ZOH plant, one-sample delay, feed-forward and
damping paths closed, python-control margin conventions).

When no option meets the spec, the helper recommends a robust PR instead (:func:`most_robust`): the highest
crossover whose loop keeps the peak input sensitivity |S_i| (the inverse of the modulus margin, the loop broken at
the bridge command: :func:`inverter_plant.sampled_loop.analyse_loop`, as ``loop_margins`` and the H-infinity tools
judge every controller) within :func:`si_bound` at every check point, the bound that guarantees the spec's
gain-margin floor (6 dB: |S_i| <= 2), with the damping gain that makes it smallest and the largest resonators that
keep it (``resonator_sizing = "margins"``). Why the spec can fail whatever the crossover: the
1.5 samples of delay put the loop's phase at -180 deg at f_sw / 6 (the critical frequency, below which
capacitor-current damping is a positive resistance and above which a negative one). With the LCL resonance within
the box on both sides of it (a 5 kVA, 10 kHz unit: 1.84 kHz at L_Th = 0 to 1.22 kHz at 3 mH, f_sw / 6 = 1.67 kHz)
no damping gain helps at both ends, and at the stiff end the undamped resonance crosses |L| = 1 a few degrees
from -180 deg for every crossover down to 10 Hz (PM -59 to -2 deg): the phase margin of 45 deg at the stiff grid
(on every crossing, python-control's convention) is out of reach, while loops stable over the whole box with
|S_i| near 3 exist (:data:`Option.si_peak`).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Literal

import numpy as np

from inverter_plant import SystemParameters, resonance_frequency
from inverter_plant.sampled_loop import analyse_loop

from .controller import linear_law
from .gains import HarmonicOrder, PRGains
from .loop import LoopReport, analyse

Progress = Callable[[str], None]

#: The crossover a spec without one asks, as a fraction of f_sw (the 1.5-sample delay's phase there: 40.5 deg).
CROSSOVER_PER_F_SW = 3.0 / 40.0
#: How many grid inductances a spec without them checks, evenly over the system's L_Th box.
CHECK_POINTS = 5
#: How many crossovers :func:`most_robust` tries, log-spaced from the spec's minimum to its crossover.
ROBUST_CROSSOVERS = 16


@dataclass(frozen=True)
class Spec:
    """The design specification (paper Sec. IV-C) and the design-rule constants.

    Attributes
    ----------
    crossover_hz : float or None
        Target current-loop bandwidth (gain crossover) in Hz; None: ``CROSSOVER_PER_F_SW`` of the plant's f_sw.
    pm_deg, gm_db : float
        Required phase margin (deg) and gain margin (dB) at the stiff grid.
    gm_floor_db : float
        The gain margin (dB) a candidate must at least have: the textbook 6 dB, since the spec's 40 dB is out of reach.
    cutoff : float
        Resonator cut-off in rad/s.
    phase_budget_deg : float
        Phase lag the resonators may add at the crossover, deg.
    damping_candidates : tuple[float, ...]
        Active-damping gains (Ohm) tried.
    l_th_values : tuple[float, ...] or None
        Grid inductances (H) at which every option is reported, and at which it must be stable; None:
        ``CHECK_POINTS`` evenly over the plant's ``l_th_range_h``.
    minimum_crossover_hz, crossover_tolerance_hz : float
        Lowest crossover tried and the resolution of the crossover search, Hz.
    resonator_sizing : {'margins', 'budget'}
        ``margins``: the resonators scaled by :func:`size_resonators`; ``budget``: the phase-budget rule's gains.
    resonator_scale_max, resonator_scale_tolerance : float
        Largest factor :func:`size_resonators` tries, and its relative resolution.
    feedback, capacitor_correction
        The regulated current and the reference's capacitor-current correction (:class:`PRGains`).
    """

    crossover_hz: float | None = None
    pm_deg: float = 45.0
    gm_db: float = 40.0
    gm_floor_db: float = 6.0
    cutoff: float = 5.0
    phase_budget_deg: float = 5.0
    damping_candidates: tuple[float, ...] = tuple(float(k) for k in np.arange(2.5, 40.01, 2.5))
    l_th_values: tuple[float, ...] | None = None
    minimum_crossover_hz: float = 10.0
    crossover_tolerance_hz: float = 10.0
    resonator_sizing: str = "margins"
    feedback: Literal["i_inv", "i_l"] = "i_inv"
    capacitor_correction: bool = False
    resonator_scale_max: float = 1.0e4
    resonator_scale_tolerance: float = 0.01

    def __post_init__(self) -> None:
        """Refuse a sizing rule other than ``margins`` or ``budget``."""
        if self.resonator_sizing not in ("margins", "budget"):
            raise ValueError(f"resonator_sizing must be 'margins' or 'budget', got {self.resonator_sizing!r}")

    def for_plant(self, params: SystemParameters) -> ResolvedSpec:
        """Return this spec with the crossover and the grid inductances the plant ``params`` gives when not set."""
        lo, hi = params.l_th_range
        return ResolvedSpec(**{**self.__dict__,
                               "crossover_hz": (CROSSOVER_PER_F_SW * params.f_sw if self.crossover_hz is None
                                                else self.crossover_hz),
                               "l_th_values": (tuple(float(v) for v in np.linspace(lo, hi, CHECK_POINTS))
                                               if self.l_th_values is None else self.l_th_values)})


@dataclass(frozen=True, kw_only=True)
class ResolvedSpec(Spec):
    """A :class:`Spec` for one plant: ``crossover_hz`` and ``l_th_values`` given."""

    crossover_hz: float
    l_th_values: tuple[float, ...]

    def for_plant(self, params: SystemParameters) -> ResolvedSpec:
        """Return itself: resolved already."""
        return self


@dataclass(frozen=True)
class Option:
    """One candidate design and its loop reports (first at the stiff grid, then the other ``l_th_values``)."""

    name: str
    gains: PRGains
    crossover_target_hz: float
    reports: tuple[LoopReport, ...]
    resonator_scale: float = 1.0
    #: peak input sensitivity |S_i| over the reported grid inductances (inf: unstable at one; :func:`si_peak`)
    si_peak: float = math.inf

    @property
    def stiff(self) -> LoopReport:
        """The loop report at the stiff grid (``L_Th = 0``)."""
        return self.reports[0]

    @property
    def stable(self) -> bool:
        """True if the loop is stable at every grid inductance reported."""
        return all(report.stable for report in self.reports)

    def meets(self, spec: Spec) -> bool:
        """Return True if PM >= spec and GM >= the floor at the stiff grid and stable at every L_Th reported.

        The GM: see :func:`design`.
        """
        return _acceptable(self.stiff, spec) and self.stable


@dataclass(frozen=True)
class DesignResult:
    """Everything the helper found.

    ``recommended`` is the option to ship (None: none is stable), ``notes`` explain the choice; ``spec`` is resolved
    for the plant.
    """

    spec: ResolvedSpec
    options: tuple[Option, ...]
    recommended: Option | None
    notes: tuple[str, ...] = field(default_factory=tuple)


def gains_for(params: SystemParameters, crossover_hz: float, active_damping: float, spec: Spec) -> PRGains:
    """PR gains by the design rules above for a crossover ``crossover_hz`` (Hz) and damping gain (Ohm)."""
    kp = 2.0 * math.pi * crossover_hz * (params.l_f + params.l_g)
    total = math.radians(spec.phase_budget_deg) * kp * 2.0 * math.pi * crossover_hz / (2.0 * spec.cutoff)
    resonant: dict[HarmonicOrder, float] = {1: total / 2.0, 3: total / 6.0, 5: total / 6.0, 7: total / 6.0}
    return PRGains(kp=kp, resonant_gains=resonant, cutoff=spec.cutoff, discretisation="prewarp",
                   active_damping=active_damping, feedforward=True, feedback=spec.feedback,
                   capacitor_correction=spec.capacitor_correction)


def _acceptable(report: LoopReport, spec: Spec) -> bool:
    return report.stable and report.margins.pm_deg >= spec.pm_deg and report.margins.gm_db >= spec.gm_floor_db


def best_damping(params: SystemParameters, crossover_hz: float, spec: Spec) -> tuple[PRGains, LoopReport] | None:
    """Pick the damping gain from ``spec.damping_candidates`` with the largest stiff-grid PM; None if none is stable.

    The pick is among the stable loops whose GM reaches ``spec.gm_floor_db`` (or, if none does, among all stable
    loops); it is returned with its loop report.
    """
    stable = []
    for k in spec.damping_candidates:
        gains = gains_for(params, crossover_hz, k, spec)
        report = analyse(params, gains, 0.0)
        if report.stable:
            stable.append((gains, report))
    enough = [c for c in stable if c[1].margins.gm_db >= spec.gm_floor_db] or stable
    return max(enough, key=lambda c: c[1].margins.pm_deg, default=None)


def highest_crossover(
    params: SystemParameters, spec: Spec, damped: bool, progress: Progress | None = None
) -> PRGains | None:
    """Bisect for the highest crossover (up to the spec's) that is stable with PM >= spec and GM >= the floor.

    All at the stiff grid; ``None`` if not even ``spec.minimum_crossover_hz`` is.
    """
    resolved = spec.for_plant(params)

    def candidate(f_x: float) -> PRGains | None:
        if damped:
            found = best_damping(params, f_x, spec)
            gains, report = found if found else (None, None)
        else:
            gains = gains_for(params, f_x, 0.0, spec)
            report = analyse(params, gains, 0.0)
        ok = report is not None and _acceptable(report, spec)
        if progress:
            progress(f"  {'damped' if damped else 'plain '} f_x = {f_x:7.1f} Hz: {'meets' if ok else 'fails'}")
        return gains if ok else None

    top = candidate(resolved.crossover_hz)
    if top is not None:
        return top
    low, high = spec.minimum_crossover_hz, resolved.crossover_hz
    best = candidate(low)
    if best is None:
        return None
    while high - low > spec.crossover_tolerance_hz:
        middle = math.sqrt(low * high)
        found = candidate(middle)
        if found is None:
            high = middle
        else:
            low, best = middle, found
    return best


def meets_everywhere(params: SystemParameters, gains: PRGains, spec: Spec) -> bool:
    """Return True if the loop meets the spec at the stiff grid and is stable at every ``spec.l_th_values``."""
    if not _acceptable(analyse(params, gains, 0.0), spec):
        return False
    return all(analyse(params, gains, l_th).stable for l_th in spec.for_plant(params).l_th_values if l_th != 0.0)


def scaled_resonators(gains: PRGains, factor: float) -> PRGains:
    """Return ``gains`` with every resonator gain multiplied by ``factor``."""
    return gains.with_changes(resonant_gains={h: k * factor for h, k in gains.resonant_gains.items()})


def size_resonators(params: SystemParameters, gains: PRGains, spec: Spec,
                    progress: Progress | None = None) -> tuple[PRGains, float]:
    """Scale the resonators of ``gains`` by the largest common factor >= 1 with which the loop still meets the spec.

    The factor doubles until the loop fails (:func:`meets_everywhere`: PM and GM floor at the stiff grid,
    stability at every ``spec.l_th_values``) or reaches ``spec.resonator_scale_max``, then is bisected in log
    between the last factor that meets and the first that fails to ``spec.resonator_scale_tolerance``. More
    resonator gain only makes the current converge faster to a sinusoidal reference
    (:attr:`LoopReport.fundamental_tau_s`); what stops it is the phase it costs at the crossover and, once the loop
    gain at ``h w0`` exceeds 1, the new gain crossings there.

    Returns
    -------
    tuple of PRGains and float
        The scaled gains and the factor; ``gains`` and 1.0 if they do not meet the spec themselves.
    """
    return largest_resonators(gains, lambda g: meets_everywhere(params, g, spec), spec, progress)


def largest_resonators(gains: PRGains, meets: Callable[[PRGains], bool], spec: Spec,
                       progress: Progress | None = None) -> tuple[PRGains, float]:
    """Scale the resonators of ``gains`` by the largest factor >= 1 for which ``meets`` holds.

    The search of :func:`size_resonators`; ``gains`` and 1.0 if ``meets(gains)`` does not hold.
    """
    say = progress or (lambda _message: None)
    if not meets(gains):
        return gains, 1.0
    low, high = 1.0, 2.0
    while high <= spec.resonator_scale_max and meets(scaled_resonators(gains, high)):
        say(f"  resonators x {high:g}: meets")
        low, high = high, 2.0 * high
    if high > spec.resonator_scale_max:
        return scaled_resonators(gains, low), low
    while high / low > 1.0 + spec.resonator_scale_tolerance:
        middle = math.sqrt(low * high)
        ok = meets(scaled_resonators(gains, middle))
        say(f"  resonators x {middle:.4g}: {'meets' if ok else 'fails'}")
        low, high = (middle, high) if ok else (low, middle)
    return scaled_resonators(gains, low), low


def si_peak(params: SystemParameters, gains: PRGains, l_th_values: tuple[float, ...]) -> float:
    """Return the peak input sensitivity |S_i| of the loop over ``l_th_values`` (H) at R_Th = 0; inf if unstable.

    R_Th = 0: the least damped end, as for the margins (series resistance only adds damping).
    """
    law = linear_law(gains, params.omega0, params.ts, params.c_f)
    return max(analyse_loop(params, law, l_th, 0.0).si_peak for l_th in l_th_values)


def report_option(params: SystemParameters, name: str, gains: PRGains, f_x: float, spec: Spec,
                  progress: Progress | None = None) -> Option:
    """Size the resonators (``spec.resonator_sizing``) and analyse at every ``spec.l_th_values`` (stiff grid first)."""
    factor = 1.0
    if spec.resonator_sizing == "margins":
        gains, factor = size_resonators(params, gains, spec, progress)
    values = (0.0, *[value for value in spec.for_plant(params).l_th_values if value != 0.0])
    return Option(name, gains, f_x, tuple(analyse(params, gains, l_th) for l_th in values), factor,
                  si_peak(params, gains, values))


def si_bound(spec: Spec) -> float:
    """Return the peak |S_i| that guarantees the spec's gain-margin floor at the bridge: ``1 / (1 - 10^(-GM/20))``.

    A modulus margin ``m = 1 / max |S_i|`` keeps every gain margin of the loop broken there at least ``1 / (1 - m)``;
    the 6 dB floor gives 1.995, the textbook modulus margin 0.5.
    """
    return float(1.0 / (1.0 - 10.0 ** (-spec.gm_floor_db / 20.0)))


def _best_damping_si(params: SystemParameters, f_x: float, spec: Spec,
                     values: tuple[float, ...]) -> tuple[float, PRGains]:
    """Return the smallest peak |S_i| at crossover ``f_x`` and its gains, over the damping gain.

    0 and the candidates, then 9 gains around the best of them, a quarter of the candidates' spacing apart.
    """
    def tried(gains: list[PRGains]) -> tuple[float, PRGains]:
        return min(((si_peak(params, g, values), g) for g in gains), key=lambda c: c[0])

    coarse = (0.0, *spec.damping_candidates)
    peak, gains = tried([gains_for(params, f_x, k, spec) for k in coarse])
    step = max(np.diff(sorted(coarse)), default=0.0)
    if step > 0.0:
        near = np.linspace(max(0.0, gains.active_damping - step), gains.active_damping + step, 9)
        peak, gains = min((peak, gains), tried([gains_for(params, f_x, float(k), spec) for k in near]),
                          key=lambda c: c[0])
    return peak, gains


def most_robust(params: SystemParameters, spec: Spec, progress: Progress | None = None
                ) -> tuple[float, PRGains, bool] | None:
    """Return ``(f_x, gains, within)``: the highest crossover whose loop keeps peak |S_i| <= :func:`si_bound`.

    Over the check points, with the damping gain that makes the peak smallest there (:func:`_best_damping_si`),
    the resonators the phase-budget rule's (:func:`gains_for`). The crossovers are
    ``ROBUST_CROSSOVERS`` log-spaced from ``spec.minimum_crossover_hz`` to the spec's, the highest within the bound
    then bisected towards the next one to ``spec.crossover_tolerance_hz``. ``within`` is False when no crossover
    keeps the bound: then the one with the smallest peak. None if none is stable at every check point.
    """
    resolved = spec.for_plant(params)
    values = (0.0, *[value for value in resolved.l_th_values if value != 0.0])
    bound = si_bound(spec)
    grid = [float(f) for f in np.geomspace(spec.minimum_crossover_hz, resolved.crossover_hz, ROBUST_CROSSOVERS)]
    found = []
    for f_x in grid:
        found.append(_best_damping_si(params, f_x, spec, values))
        if progress:
            progress(f"  robust f_x = {f_x:7.1f} Hz: peak |S_i| {found[-1][0]:.3f} with k_ad "
                     f"{found[-1][1].active_damping:g} Ohm")
    within = [i for i, (peak, _) in enumerate(found) if peak <= bound]
    if not within:
        i = min(range(len(found)), key=lambda j: found[j][0])
        return None if not math.isfinite(found[i][0]) else (grid[i], found[i][1], False)
    i = within[-1]
    low, gains = grid[i], found[i][1]
    high = grid[i + 1] if i + 1 < len(grid) else low
    while high - low > spec.crossover_tolerance_hz:
        middle = math.sqrt(low * high)
        peak, candidate = _best_damping_si(params, middle, spec, values)
        if progress:
            progress(f"  robust f_x = {middle:7.1f} Hz: peak |S_i| {peak:.3f}")
        if peak <= bound:
            low, gains = middle, candidate
        else:
            high = middle
    return low, gains, True


def critical_note(params: SystemParameters, l_th_values: tuple[float, ...]) -> str | None:
    """Say where the LCL resonance lies against f_sw / 6 over ``l_th_values`` when it lies on both sides of it."""
    f_crit = params.f_sw / 6.0
    res = [resonance_frequency(params, l_th) for l_th in l_th_values]
    if not min(res) < f_crit < max(res):
        return None
    return (f"the LCL resonance moves from {max(res):.0f} Hz to {min(res):.0f} Hz over the check points, across "
            f"f_sw / 6 = {f_crit:.0f} Hz, where the 1.5-sample delay puts the loop's phase at -180 deg: "
            "capacitor-current damping is a positive resistance below it and a negative one above it, and at the "
            "stiff grid the undamped resonance crosses |L| = 1 near -180 deg")


#: The paper's PR recipes (presets ``pr_paper``, ``pr_paper_il``; ``pr`` is :func:`design`'s): no active damping,
#: the highest crossover with PM >= 45 deg at the stiff grid (:func:`highest_crossover`), then the largest resonators
#: that keep it and stability at every check point (:func:`size_resonators`). ``pr_paper`` on the grid current,
#: crossovers from 2 Hz up to 100 Hz (its loop is slow: the undamped LCL resonance caps kp), to 0.25 Hz, without a
#: gain-margin floor; ``pr_paper_il`` on the inverter-side current with the capacitor-current correction, up to the
#: derived crossover.
PAPER_RECIPES = {
    "pr_paper": Spec(crossover_hz=100, minimum_crossover_hz=2, crossover_tolerance_hz=0.25, gm_floor_db=0),
    "pr_paper_il": Spec(feedback="i_l", capacitor_correction=True, crossover_tolerance_hz=2.0),
}


def paper_recipe(params: SystemParameters, spec: Spec, progress: Progress | None = None) -> Option | None:
    """Run a recipe of :data:`PAPER_RECIPES` on ``params``; return its option, None if no crossover meets it."""
    gains = highest_crossover(params, spec, damped=False, progress=progress)
    if gains is None:
        return None
    f_x = gains.kp / (2.0 * math.pi * (params.l_f + params.l_g))
    return report_option(params, "paper's recipe", gains, f_x, spec, progress)


def design(params: SystemParameters, spec: Spec | None = None, progress: Progress | None = None) -> DesignResult:
    """Run the helper: plain PR and PR with active damping at the spec, and the best of each meeting the PM.

    Returns
    -------
    DesignResult
        Options in this order: plain PR at the spec's crossover, damped PR at the spec's crossover (best damping),
        then, if the spec is not met, the highest-crossover plain PR and damped PR that meet the PM at the stiff grid.
        ``recommended`` is an option stable at every checked grid inductance, or None when there is none.
    """
    spec = (spec or Spec()).for_plant(params)
    say = progress or (lambda _message: None)
    notes: list[str] = []
    say(f"plain PR at f_x = {spec.crossover_hz:.0f} Hz")
    options = [report_option(params, "plain PR at spec", gains_for(params, spec.crossover_hz, 0.0, spec),
                             spec.crossover_hz, spec, progress)]
    say(f"PR + active damping at f_x = {spec.crossover_hz:.0f} Hz: searching k_ad")
    found = best_damping(params, spec.crossover_hz, spec)
    if found:
        options.append(report_option(params, "damped PR at spec", found[0], spec.crossover_hz, spec, progress))
    recommended: Option | None
    if options[0].meets(spec):
        recommended = options[0]
        notes.append("plain PR meets the phase-margin spec at the stiff grid")
    elif len(options) > 1 and options[1].meets(spec):
        recommended = options[1]
        notes.append("plain PR cannot meet the spec; PR with capacitor-current active damping does")
    else:
        notes.append(
            f"the spec (f_x = {spec.crossover_hz:.0f} Hz, PM >= {spec.pm_deg:.0f} deg, "
            f"GM >= {spec.gm_floor_db:.0f} dB) "
            "is met neither by plain PR nor by PR with capacitor-current active damping"
        )
        say("searching the highest crossover of plain PR meeting the PM")
        plain = highest_crossover(params, spec, damped=False, progress=progress)
        if plain is None:
            notes.append(f"no plain PR down to f_x = {spec.minimum_crossover_hz:.0f} Hz is stable with the PM")
        else:
            f_x = plain.kp / (2.0 * math.pi * (params.l_f + params.l_g))
            options.append(report_option(params, "highest plain PR", plain, f_x, spec, progress))
        say("searching the highest crossover of damped PR meeting the PM")
        damped = highest_crossover(params, spec, damped=True, progress=progress)
        if damped is not None:
            f_x = damped.kp / (2.0 * math.pi * (params.l_f + params.l_g))
            options.append(report_option(params, "highest damped PR", damped, f_x, spec, progress))
        meeting = [o for o in options if o.meets(spec)]
        if meeting:
            recommended = max(meeting, key=lambda o: o.crossover_target_hz)
        else:
            # short of the spec, the PR with the largest modulus margin over the box: a stable loop's stiff-grid
            # PM of -0.9 deg (a 5 kVA, 10 kHz plant's damped PR at 750 Hz) says nothing of how near instability it
            # is at the bridge, where |S_i| sums up every path of the controller
            if (note := critical_note(params, spec.l_th_values)) is not None:
                notes.append(note)
            say(f"searching the highest crossover with peak |S_i| <= {si_bound(spec):.3f} over the check points")
            robust = most_robust(params, spec, progress)
            if robust is None:
                recommended = None
                notes.append("no option is stable at every grid inductance checked: nothing to recommend")
            else:
                f_x, gains, within = robust
                factor = 1.0
                if within and spec.resonator_sizing == "margins":  # the largest resonators that keep the bound
                    values = (0.0, *[value for value in spec.l_th_values if value != 0.0])
                    gains, factor = largest_resonators(
                        gains, lambda g: si_peak(params, g, values) <= si_bound(spec), spec, progress)
                options.append(dataclasses.replace(report_option(
                    params, "robust PR", gains, f_x, dataclasses.replace(spec, resonator_sizing="budget")),
                    resonator_scale=factor))
                recommended = options[-1]
                notes.append(
                    f"{recommended.name} misses the spec; it is the highest crossover whose loop keeps peak |S_i| <= "
                    f"{si_bound(spec):.3f} (a modulus margin that guarantees the {spec.gm_floor_db:g} dB gain "
                    f"margin at the bridge) at every check point: {recommended.si_peak:.3f}" if within else
                    f"{recommended.name} misses the spec, and no crossover keeps peak |S_i| <= {si_bound(spec):.3f}: "
                    f"it has the smallest, {recommended.si_peak:.3f}")
    if recommended is not None and 0.0 < (gm := recommended.stiff.margins.gm_db) < spec.gm_db:
        notes.append(
            f"GM reached: {gm:.1f} dB (spec {spec.gm_db:.0f} dB) at {recommended.stiff.margins.f_gm:.0f} Hz: the phase "
            "crosses -180 deg at the LCL resonance just above the crossover, where |L| is within a few dB of 1; "
            "40 dB would need |L| < 0.01 there, i.e. a crossover far below the fundamental"
        )
    return DesignResult(spec, tuple(options), recommended, tuple(notes))
