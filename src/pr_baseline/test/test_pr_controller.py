"""The PR controller step: the linear controller it implements, its feed-forward and damping terms, its gains file."""

from __future__ import annotations

import control
import numpy as np
import pytest

from gfvsi_common.controller import Sensed, apply_step
from inverter_plant import load_parameters
from pr_baseline import GainsError, PRController, PRGains, feedback_controller, linear_law, load_gains
from pr_baseline.gains import default_gains_path, gains_from_dict

PARAMS = load_parameters()


def sensed(k: int, i_ref: float, i_inv: float, v_pcc: float = 0.0, i_l: float = 0.0) -> Sensed:
    return Sensed(k, k * PARAMS.ts, i_inv, v_pcc, i_l, 0.0, i_ref)


def test_step_is_kp_plus_resonators_plus_feedforward_minus_damping():
    gains = load_gains()
    controller = PRController(gains, PARAMS.omega0, PARAMS.ts)
    k = np.arange(600)
    e = 3.0 * np.sin(PARAMS.omega0 * k * PARAMS.ts) + 0.5 * np.sin(9.0 * PARAMS.omega0 * k * PARAMS.ts)
    v_pcc, i_l = 300.0 * np.cos(0.02 * k), 0.7 * np.sin(0.3 * k)
    i_inv = 0.25 * np.ones_like(e)
    expected = control.forced_response(feedback_controller(gains, PARAMS.omega0, PARAMS.ts), U=e).outputs
    expected = expected + v_pcc - gains.active_damping * (i_l - i_inv)
    got = [apply_step(controller, sensed(j, float(e[j] + i_inv[j]), float(i_inv[j]), float(v_pcc[j]), float(i_l[j])),
                      1e9) for j in k]
    np.testing.assert_allclose(got, expected, rtol=0, atol=1e-9 * np.max(np.abs(expected)))


def test_inverter_current_feedback_with_the_capacitor_correction_is_its_linear_law():
    """pr_paper_il's step against python-control's simulation of its LTI law (the form loop analysis uses): the
    error ``i_ref + C_f/Ts (v_pcc[k] - v_pcc[k-1]) - i_l``. v_pcc starts at 0, where the runtime's first difference
    (taken as zero) and the law's zero initial state agree. 1e-9 of the output: float64 round-off over 600 steps."""
    gains = load_gains(default_gains_path("pr_paper_il"))
    assert gains.feedback == "i_l" and gains.capacitor_correction
    controller = PRController(gains, PARAMS.omega0, PARAMS.ts, c_f=PARAMS.c_f)
    k = np.arange(600)
    t = k * PARAMS.ts
    i_ref = 30.0 * np.sin(PARAMS.omega0 * t)
    v_pcc = 300.0 * np.sin(PARAMS.omega0 * t) + 5.0 * np.sin(7.0 * PARAMS.omega0 * t)
    i_l, i_inv = 29.0 * np.sin(PARAMS.omega0 * t - 0.1), 0.4 * np.cos(0.3 * k)
    law = linear_law(gains, PARAMS.omega0, PARAMS.ts, PARAMS.c_f)
    assert list(law.input_labels) == ["i_ref", "v_pcc", "i_l", "i_inv"]
    expected = np.asarray(control.forced_response(law, U=np.vstack([i_ref, v_pcc, i_l, i_inv])).outputs)[0]
    got = [apply_step(controller, sensed(j, float(i_ref[j]), float(i_inv[j]), float(v_pcc[j]), float(i_l[j])), 1e9)
           for j in k]
    np.testing.assert_allclose(got, expected, rtol=0, atol=1e-9 * np.max(np.abs(expected)))
    # Without i_inv in the law: the grid current only reaches an i_l-fed loop through the plant.
    assert np.allclose(np.asarray(law.D)[0, 3], 0.0) and np.allclose(np.asarray(law.B)[:, 3], 0.0)


def test_the_correction_needs_inverter_current_feedback_and_a_capacitance():
    with pytest.raises(GainsError, match="capacitor_correction corrects an i_l reference"):
        gains_from_dict({"kp_ohm": 1.0, "capacitor_correction": True})
    gains = load_gains(default_gains_path("pr_paper_il"))
    with pytest.raises(ValueError, match="needs the filter capacitance"):
        PRController(gains, PARAMS.omega0, PARAMS.ts)


def test_output_is_clipped_and_reset_clears_the_state():
    controller = PRController(load_gains(), PARAMS.omega0, PARAMS.ts)
    assert controller.compute(sensed(0, 1000.0, 0.0)) > PARAMS.v_dc  # the unsaturated command
    assert apply_step(controller, sensed(0, 1000.0, 0.0), PARAMS.v_dc) == PARAMS.v_dc
    controller.reset()
    assert apply_step(controller, sensed(0, 0.0, 0.0, v_pcc=10.0), PARAMS.v_dc) == pytest.approx(10.0)
    with pytest.raises(RuntimeError, match="without compute"):
        controller.update(0.0)  # committed already: nothing to commit


@pytest.mark.parametrize(
    ("data", "reason"),
    [
        ({}, "kp_ohm: missing key"),
        ({"kp_ohm": -1.0}, "kp_ohm: must be > 0"),
        ({"kp_ohm": 1.0, "resonant_gains_ohm": {2: 1.0}}, "resonant_gains_ohm.2: must be one of 1, 3, 5 or 7"),
        ({"kp_ohm": 1.0, "resonant_gains_ohm": {1: float("nan")}}, "resonant_gains_ohm.1: must be a finite number"),
        ({"kp_ohm": 1.0, "discretisation": "euler"}, "discretisation: must be one of"),
        ({"kp_ohm": 1.0, "feedforward": "yes"}, "feedforward: must be true or false"),
        ({"kp_ohm": 1.0, "gain": 2.0}, "gain: unknown key 'gain'"),
        ({"kp_ohm": 1.0, "active_damping_ohm": -3.0}, "active_damping_ohm: must be >= 0"),
    ],
)
def test_bad_gains_are_rejected_with_the_key(data, reason):
    with pytest.raises(GainsError, match=reason):
        gains_from_dict(data)


def test_missing_gains_file(tmp_path):
    with pytest.raises(GainsError, match="cannot read"):
        load_gains(tmp_path / "none.yaml")


def test_shipped_gains_load():
    assert isinstance(load_gains(), PRGains)
