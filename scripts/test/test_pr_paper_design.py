"""The paper's PR recipe at its best (``pr_paper``): the resonators sized from the loop, not from a phase-budget rule
outside its range, and the loop's convergence time constant against the simulated current."""

from __future__ import annotations

import math

import numpy as np
import pytest

from gfvsi_bringup.scenario import resolve_scenario
from gfvsi_bringup.scenario_file import load_scenario_file
from gfvsi_tools.in_process import simulate_scenario
from inverter_plant import load_parameters
from pr_baseline.design import (
    PAPER_RECIPES,
    Spec,
    highest_crossover,
    meets_everywhere,
    scaled_resonators,
    size_resonators,
)
from pr_baseline.gains import PRGains, default_gains_path, load_gains
from pr_baseline.loop import analyse

PARAMS = load_parameters()
# The recipe of config/pr_paper.yaml's header (pr_design --recipe pr_paper): the paper's PM at the stiff grid,
# stability on its box.
SPEC = PAPER_RECIPES["pr_paper"]
SHIPPED = load_gains(default_gains_path("pr_paper"))
# config/pr_paper_il.yaml: the same recipe at the paper's 1.5 kHz target on the inverter-side current.
SPEC_IL = PAPER_RECIPES["pr_paper_il"]
SHIPPED_IL = load_gains(default_gains_path("pr_paper_il"))


@pytest.mark.slow
@pytest.mark.parametrize(("spec", "shipped", "sized"), [(SPEC, SHIPPED, True), (SPEC_IL, SHIPPED_IL, False)],
                         ids=["pr_paper", "pr_paper_il"])
def test_shipped_paper_pr_is_the_recipes_output(spec: Spec, shipped: PRGains, sized: bool) -> None:
    """1e-9: the gains are closed-form in the bisected crossover and a power-of-two-bisected factor; only a
    stability or margin decision within rounding of its boundary could move them, and none is (the nearest for
    pr_paper: x 16.09 has PM 44.994 deg, 6e-3 deg from the 45 deg boundary, against rounding of ~1e-10 deg)."""
    designed, factor = size_resonators(PARAMS, highest_crossover(PARAMS, spec, damped=False), spec)
    # pr_paper: the phase-budget rule's resonators were more than ten times too small for its loop; pr_paper_il's
    # crossover search already spends the phase margin, so they stay the rule's.
    assert (factor > 10.0) if sized else (factor == 1.0)
    assert designed.kp == pytest.approx(shipped.kp, rel=1e-9)
    assert (designed.feedback, designed.capacitor_correction) == (shipped.feedback, shipped.capacitor_correction)
    for h, gain in shipped.resonant_gains.items():
        assert designed.resonant_gains[h] == pytest.approx(gain, rel=1e-9)


def test_pr_paper_il_is_stable_on_the_papers_box_with_the_phase_margin() -> None:
    """PM >= 45 deg (and the 6 dB GM floor) at the stiff grid, stable over L_Th 0..0.53 mH x R_Th 0..0.05 Ohm
    (11 x 2 points, R_Th's ends: series resistance only damps), at a crossover far above pr_paper's."""
    stiff = analyse(PARAMS, SHIPPED_IL, 0.0)
    assert stiff.margins.pm_deg >= 45.0 and stiff.margins.gm_db >= 6.0
    assert stiff.crossover_hz > 300.0
    for l_th in np.linspace(0.0, 5.3e-4, 11):
        for r_th in (0.0, 0.05):
            assert analyse(PARAMS, SHIPPED_IL, float(l_th), r_th).stable, (l_th, r_th)


def test_the_shipped_resonators_are_the_largest_that_keep_the_spec() -> None:
    """PM >= 45 deg at the stiff grid and stable at the five check points over 0..0.53 mH; 2 % more resonator gain
    fails (the sizing's
    resolution is 1 %), so no larger resonator gain, and no smaller CASE-2 tail, is allowed by the recipe."""
    assert meets_everywhere(PARAMS, SHIPPED, SPEC)
    assert analyse(PARAMS, SHIPPED, 0.0).margins.pm_deg >= 45.0
    assert not meets_everywhere(PARAMS, scaled_resonators(SHIPPED, 1.02), SPEC)


def test_the_loops_time_constant_is_the_simulated_convergence() -> None:
    """The warm-up of CASE-2 on the in-process loop: the error's fundamental phasor over 3-cycle windows converges
    as exp(-t / tau_1), tau_1 from the closed-loop poles (pr_baseline.loop.fundamental_time_constant). Successive
    differences of the phasors cancel the steady error; their ratio is exp(-0.05 s / tau). 10 %: the ratios of
    single windows scatter by +-4 % (measured: the PLL's own transient and the faster loop modes)."""
    tau = analyse(PARAMS, SHIPPED, 0.0).fundamental_tau_s
    scenario = load_scenario_file(resolve_scenario("case2"), "pr_paper")
    run = simulate_scenario(scenario).data
    window = round(3.0 / (PARAMS.f0 * PARAMS.ts))  # three cycles: a whole number of samples at 60 Hz, 20 kHz
    assert window * PARAMS.f0 * PARAMS.ts == pytest.approx(3.0, rel=1e-12)
    error = run.i_ref - run.i_inv
    kernel = np.exp(-2j * math.pi * PARAMS.f0 * PARAMS.ts * np.arange(window))
    warmup_windows = round(scenario.warmup / (window * PARAMS.ts))
    phasors = np.array([error[i * window:(i + 1) * window] @ kernel for i in range(warmup_windows)])
    ratios = np.abs(np.diff(phasors)[2:] / np.diff(phasors)[1:-1])  # from the second window: the start is settled
    measured = -window * PARAMS.ts / float(np.mean(np.log(ratios)))
    assert measured == pytest.approx(tau, rel=0.10)


def test_an_unknown_sizing_rule_is_refused() -> None:
    with pytest.raises(ValueError, match="resonator_sizing must be 'margins' or 'budget'"):
        Spec(resonator_sizing="largest")
