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
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Literal

import numpy as np

from inverter_plant import SystemParameters

from .gains import HarmonicOrder, PRGains
from .loop import LoopReport, analyse

Progress = Callable[[str], None]

#: The crossover a spec without one asks, as a fraction of f_sw (the 1.5-sample delay's phase there: 40.5 deg).
CROSSOVER_PER_F_SW = 3.0 / 40.0
#: How many grid inductances a spec without them checks, evenly over the system's L_Th box.
CHECK_POINTS = 5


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
    say = progress or (lambda _message: None)
    if not meets_everywhere(params, gains, spec):
        return gains, 1.0
    low, high = 1.0, 2.0
    while high <= spec.resonator_scale_max and meets_everywhere(params, scaled_resonators(gains, high), spec):
        say(f"  resonators x {high:g}: meets")
        low, high = high, 2.0 * high
    if high > spec.resonator_scale_max:
        return scaled_resonators(gains, low), low
    while high / low > 1.0 + spec.resonator_scale_tolerance:
        middle = math.sqrt(low * high)
        meets = meets_everywhere(params, scaled_resonators(gains, middle), spec)
        say(f"  resonators x {middle:.4g}: {'meets' if meets else 'fails'}")
        low, high = (middle, high) if meets else (low, middle)
    return scaled_resonators(gains, low), low


def report_option(params: SystemParameters, name: str, gains: PRGains, f_x: float, spec: Spec,
                  progress: Progress | None = None) -> Option:
    """Size the resonators (``spec.resonator_sizing``) and analyse at every ``spec.l_th_values`` (stiff grid first)."""
    factor = 1.0
    if spec.resonator_sizing == "margins":
        gains, factor = size_resonators(params, gains, spec, progress)
    values = (0.0, *[value for value in spec.for_plant(params).l_th_values if value != 0.0])
    return Option(name, gains, f_x, tuple(analyse(params, gains, l_th) for l_th in values), factor)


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
        # short of the spec, only a loop stable everywhere with positive margins: a negative one is a rounding from
        # unstable (on a 5 kVA, 10 kHz plant the damped PR at 750 Hz was stable with PM -0.9 deg, GM -0.3 dB)
        stable = [o for o in options if o.stable and o.stiff.margins.pm_deg > 0.0 and o.stiff.margins.gm_db > 0.0]
        if meeting:
            recommended = max(meeting, key=lambda o: o.crossover_target_hz)
        elif stable:
            recommended = max(stable, key=lambda o: o.stiff.margins.pm_deg)
            notes.append(f"{recommended.name} misses the spec but is the stable option with the most phase margin")
        else:
            recommended = None
            notes.append("no option is stable at every grid inductance checked with positive margins at the stiff "
                         "grid: nothing to recommend")
    if recommended is not None and (gm := recommended.stiff.margins.gm_db) < spec.gm_db:
        notes.append(
            f"GM reached: {gm:.1f} dB (spec {spec.gm_db:.0f} dB) at {recommended.stiff.margins.f_gm:.0f} Hz: the phase "
            "crosses -180 deg at the LCL resonance just above the crossover, where |L| is within a few dB of 1; "
            "40 dB would need |L| < 0.01 there, i.e. a crossover far below the fundamental"
        )
    return DesignResult(spec, tuple(options), recommended, tuple(notes))
