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
from pr_baseline.design import Spec, highest_crossover, meets_everywhere, scaled_resonators, size_resonators
from pr_baseline.gains import default_gains_path, load_gains
from pr_baseline.loop import analyse

PARAMS = load_parameters()
# The recipe of config/pr_paper.yaml's header: the paper's PM at the stiff grid, stability on its box.
SPEC = Spec(crossover_hz=100, minimum_crossover_hz=2, crossover_tolerance_hz=0.25, gm_floor_db=0)
SHIPPED = load_gains(default_gains_path("pr_paper"))


@pytest.mark.slow
def test_shipped_pr_paper_is_the_recipes_output() -> None:
    """1e-9: the gains are closed-form in the bisected crossover and a power-of-two-bisected factor; only a
    stability or margin decision within rounding of its boundary could move them, and none is (the nearest:
    x 16.09 has PM 44.994 deg, 6e-3 deg from the 45 deg boundary, against rounding of ~1e-10 deg)."""
    designed, factor = size_resonators(PARAMS, highest_crossover(PARAMS, SPEC, damped=False), SPEC)
    assert factor > 10.0  # the phase-budget rule's resonators were more than ten times too small for this loop
    assert designed.kp == pytest.approx(SHIPPED.kp, rel=1e-9)
    for h, gain in SHIPPED.resonant_gains.items():
        assert designed.resonant_gains[h] == pytest.approx(gain, rel=1e-9)


def test_the_shipped_resonators_are_the_largest_that_keep_the_spec() -> None:
    """PM >= 45 deg at the stiff grid and stable at 0, 0.1, 0.53 mH; 2 % more resonator gain fails (the sizing's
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
