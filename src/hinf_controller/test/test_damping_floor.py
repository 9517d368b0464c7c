"""The opt-in tuning terms against the LCL ringing after a load step: the damping floor and the low-passed feed-forward.

``zeta_floor`` (tuning file, :func:`tune`) penalises the least damped closed-loop mode that is not a resonator's own
(:func:`modal_damping`); ``tau_ff`` (ObserverGains) low-passes the reference feed-forward ``l_ff``. Both default to
0, which leaves the shipped design as it was (``hinf_tune --no-search`` still rebuilds it exactly).
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from hinf_controller.design.observer_design import (
    box_damping,
    box_si_peak,
    build_design,
    modal_damping,
    tune,
    tuning_grid,
)
from hinf_controller.design.tune_cli import load_tuning
from inverter_plant import load_parameters
from inverter_plant.sampled_loop import closed_loop, input_sensitivity

PARAMS = load_parameters()
SHIPPED = load_tuning().start_gains


def test_modal_damping_leaves_the_resonators_out_and_finds_the_lcl_mode() -> None:
    """The harmonic resonators' own modes (zeta ~0.01 at 3, 5, 7 f0) are not reported; the LCL mode of the loop is."""
    design = build_design(PARAMS, SHIPPED)
    zeta, f_hz = modal_damping(PARAMS, design, 2.65e-4, 0.0)
    assert 0.03 < zeta < 0.5
    assert 900.0 < f_hz < 2500.0
    assert all(abs(f_hz - h * PARAMS.f0) > 0.15 * h * PARAMS.f0 for h in (1, 3, 5, 7))
    # the resonator modes are lighter: with band 0 nothing is left out and the minimum falls to them
    assert modal_damping(PARAMS, design, 2.65e-4, 0.0, band=0.0)[0] < 0.03


def test_box_damping_is_the_worst_point() -> None:
    design = build_design(PARAMS, SHIPPED)
    l_th = [0.0, 1.0e-3, 5.0e-3]
    zeta, f_hz, l_worst = box_damping(PARAMS, design, l_th, [0.0, 0.05])
    assert zeta == min(modal_damping(PARAMS, design, lv, rv)[0] for lv in l_th for rv in (0.0, 0.05))
    assert l_worst in l_th and f_hz > 0.0


@pytest.mark.slow
def test_the_floor_is_a_cost_the_search_sees() -> None:
    """From the shipped gains, a floor above their damping costs ``300 (floor - zeta_min)`` more; none, nothing."""
    tuning = load_tuning()
    box = {"si_bound": tuning.si_bound, "l_th_box": [0.0, 5.0e-3], "r_th_box": [0.0],
           "l_th_perf": [1.0e-4], "harmonics_pu": {}, "restarts": 0, "evaluations": 1, "progress": lambda _: None}
    zeta = box_damping(PARAMS, build_design(PARAMS, SHIPPED), [0.0, 5.0e-3], [0.0])[0]
    free = tune(PARAMS, SHIPPED, **box)[1]["cost"]
    floored = tune(PARAMS, SHIPPED, zeta_floor=zeta + 0.1, **box)[1]["cost"]
    assert floored - free == pytest.approx(30.0, rel=0.05)


@pytest.mark.slow
@pytest.mark.parametrize("si_weight", [30.0, 300.0])
def test_the_si_bound_costs_its_weight_per_unit_over(si_weight: float) -> None:
    """A bound 0.1 below the shipped gains' peak |S_i| costs ``si_weight * 0.1`` more than a bound above it."""
    box = {"l_th_box": [0.0, 5.0e-3], "r_th_box": [0.0], "l_th_perf": [1.0e-4], "harmonics_pu": {},
           "restarts": 0, "evaluations": 1, "progress": lambda _: None, "si_weight": si_weight}
    peak = box_si_peak(PARAMS, build_design(PARAMS, SHIPPED), [0.0, 5.0e-3], [0.0], tuning_grid(PARAMS))[0]
    loose = tune(PARAMS, SHIPPED, si_bound=peak + 1.0, **box)[1]["cost"]
    tight = tune(PARAMS, SHIPPED, si_bound=peak - 0.1, **box)[1]["cost"]
    assert tight - loose == pytest.approx(0.1 * si_weight, rel=0.05)


def test_low_passed_feedforward_has_one_state_more_and_spreads_the_kick() -> None:
    tau = 4.0e-4
    plain, filtered = build_design(PARAMS, SHIPPED), build_design(PARAMS, replace(SHIPPED, tau_ff=tau))
    assert filtered.order == plain.order + 1
    assert build_design(PARAMS, replace(SHIPPED, l_ff=0.0, tau_ff=tau)).order == plain.order - 1
    pole = math.exp(-PARAMS.ts / tau)
    # the reference's direct term loses the part of the one-sample kick that the low-pass moves to later samples
    assert plain.d[0, 0] - filtered.d[0, 0] == pytest.approx(pole * SHIPPED.l_ff / PARAMS.ts, rel=1e-12)
    assert filtered.a[-1, -1] == pytest.approx(pole, rel=1e-12)
    assert filtered.antiwindup[-1, 0] == 0.0


@pytest.mark.parametrize(("l_th", "r_th"), [(0.0, 0.0), (2.65e-4, 0.025), (5.0e-3, 0.05)])
def test_loop_is_unchanged_by_the_feedforward_low_pass(l_th: float, r_th: float) -> None:
    """Outside the loop, as l_ff itself: S_i and the largest pole are those of the design without it."""
    plain, filtered = build_design(PARAMS, SHIPPED), build_design(PARAMS, replace(SHIPPED, tau_ff=4.0e-4))
    s_plain = input_sensitivity(PARAMS, plain.to_statespace(), l_th, r_th)[1]
    s_filtered = input_sensitivity(PARAMS, filtered.to_statespace(), l_th, r_th)[1]
    assert np.allclose(s_filtered, s_plain, rtol=1e-9, atol=1e-12)
    radius = [np.max(np.abs(np.linalg.eigvals(np.asarray(closed_loop(PARAMS, d.to_statespace(), l_th, r_th).A))))
              for d in (plain, filtered)]
    assert radius[1] == pytest.approx(radius[0], rel=1e-9)
