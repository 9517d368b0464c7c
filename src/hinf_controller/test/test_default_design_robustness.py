"""The shipped default design (preset ``hinf``) over the design box L_Th in [0, 5 mH] x R_Th in [0, 0.05 Ohm].

The loop is built here independently, on purpose, of ``inverter_plant.sampled_loop`` (the discrete plant and closed
loop that the tuning, the margin sweep and the other analyses share) so that a mistake there cannot hide in both:
python-control's own ZOH discretisation (``sample_system``) of the continuous model, a unit-delay block and
``control.interconnect``. Only the continuous model, ``inverter_plant.state_space`` (the one statement of eqs.
(1)-(4)), is shared. |S_i| is the transfer from a disturbance added at the bridge input to that input, evaluated by
python-control on a grid that is dense around every harmonic up to the 7th (where resonators put narrow peaks).
The design's weak-grid realisation (its schedule) has the same loop: the figures over the box hold for both.
"""

from __future__ import annotations

import math

import control
import numpy as np
import pytest

from hinf_controller.design.observer_design import ObserverGains, build_design
from hinf_controller.design_file import Design, default_design_path, load_design
from inverter_plant import load_parameters, state_space

PARAMS = load_parameters()
DESIGN = load_design(default_design_path("hinf"), expected_ts=PARAMS.ts)
# H: 0.25 mH apart, and log-spaced from 10 uH, where |S_i| moves fastest (the stiff end's LCL resonance)
L_TH = np.unique(np.concatenate([np.linspace(0.0, 5.0e-3, 21), np.logspace(-5.0, math.log10(5.0e-3), 19)]))
R_TH = (0.0, 0.025, 0.05)  # Ohm
SI_CEILING = 2.0  # the issue: <= 1.6 the target, <= 2.0 acceptable; the shipped design meets the latter (see README)
F_HZ = np.unique(np.concatenate([np.logspace(0, math.log10(0.499 / PARAMS.ts), 2000)]
                                + [np.linspace(0.8 * h * PARAMS.f0, 1.2 * h * PARAMS.f0, 201) for h in range(1, 8)]))


def loop(l_th: float, r_th: float, design: Design = DESIGN) -> tuple[control.StateSpace, control.StateSpace]:
    """(closed loop i_ref -> i_inv, S_i: d -> v_bridge) with python-control blocks."""
    ts = PARAMS.ts
    continuous = state_space(PARAMS, l_th, r_th)[["i_inv", "v_pcc"], "v_inv"]
    plant = control.sample_system(continuous, ts, method="zoh")
    plant = control.ss(plant.A, plant.B, plant.C, plant.D, ts, inputs="v_br", outputs=["i_inv", "v_pcc"])
    controller = design.to_statespace()
    assert list(controller.input_labels) == ["i_ref", "i_inv", "v_pcc"]
    delay = control.ss([[0.0]], [[1.0]], [[1.0]], [[0.0]], ts, inputs="v_inv", outputs="v_del")
    junction = control.summing_junction(inputs=["v_del", "d"], output="v_br", dt=ts)
    blocks = [plant, controller, delay, junction]
    closed = control.interconnect(blocks, inplist=["i_ref", "d"], outlist=["i_inv", "v_br"], dt=ts)
    return closed[0, 0], closed[1, 1]


@pytest.fixture(scope="module")
def box() -> list[tuple[float, float, float, float]]:
    """(l_th, r_th, pole radius, peak |S_i|) over the grid."""
    rows = []
    for l_th in L_TH:
        for r_th in R_TH:
            tracking, s_i = loop(float(l_th), r_th)
            radius = float(np.max(np.abs(control.poles(tracking))))
            peak = float(np.max(np.abs(s_i(np.exp(2j * np.pi * F_HZ * PARAMS.ts)))))
            rows.append((float(l_th), r_th, radius, peak))
    return rows


def test_default_design_reads_reference_and_measurements() -> None:
    assert DESIGN.inputs == ("i_ref", "i_inv", "v_pcc") and DESIGN.antiwindup is not None


@pytest.mark.slow
def test_default_design_is_stable_over_the_box(box: list) -> None:
    worst = max(box, key=lambda row: row[2])
    print(f"largest closed-loop pole radius {worst[2]:.6f} at L_Th = {worst[0] * 1e3:.2f} mH, R_Th = {worst[1]}")
    assert all(radius < 1.0 for _, _, radius, _ in box)


@pytest.mark.slow
def test_default_design_input_sensitivity_over_the_box(box: list) -> None:
    worst = max(box, key=lambda row: row[3])
    print(f"peak |S_i| {worst[3]:.3f} at L_Th = {worst[0] * 1e3:.2f} mH, R_Th = {worst[1]}")
    assert worst[3] <= SI_CEILING


def test_design_file_is_rebuilt_from_its_gains() -> None:
    """The file records the tuned gains; building them again gives the same controller (to rounding)."""
    gains = ObserverGains(**DESIGN.provenance["gains"])
    rebuilt = build_design(PARAMS, gains)
    z = np.exp(2j * np.pi * np.array([1.0, 60.0, 300.0, 1700.0, 9000.0]) * PARAMS.ts)
    shipped, fresh = DESIGN.to_statespace()(z), rebuilt.to_statespace()(z)
    assert np.allclose(shipped, fresh, rtol=1e-9, atol=1e-12)


@pytest.mark.parametrize(("l_th", "r_th"), [(0.0, 0.0), (2.65e-4, 0.025), (4.6e-3, 0.05)])
def test_the_weak_grid_realisation_has_the_same_loop(l_th: float, r_th: float) -> None:
    """The schedule swaps the reference feed-forward only: same poles and the same |S_i| (to 1e-9), so switching
    between the two realisations cannot destabilise the loop; the reference path does differ."""
    (tracking, s_i), (weak_tracking, weak_s_i) = loop(l_th, r_th), loop(l_th, r_th, DESIGN.weak_grid_variant())
    z = np.exp(2j * np.pi * F_HZ * PARAMS.ts)
    assert np.allclose(s_i(z), weak_s_i(z), rtol=1e-9, atol=1e-12)
    poles = [control.poles(system) for system in (tracking, weak_tracking)]
    for mine, theirs in (poles, poles[::-1]):  # every pole of each has one of the other within 1e-9
        assert np.max(np.min(np.abs(mine[:, None] - theirs[None, :]), axis=1)) < 1e-9
    assert np.max(np.abs(tracking(z) - weak_tracking(z))) > 1e-3
