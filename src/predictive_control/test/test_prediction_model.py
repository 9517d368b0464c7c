"""The prediction model against the plant simulator, and the gains' defining properties."""

from __future__ import annotations

import math

import numpy as np
import pytest

from inverter_plant import load_parameters
from inverter_plant.simulator import InverterPlant
from predictive_control.model import PccEstimator, deadbeat_gain, lq_gain, prediction_model

PARAMS = load_parameters()
MODEL = prediction_model(PARAMS)
V_PEAK = math.sqrt(2.0) * PARAMS.v_rms


def _grid_exosystem() -> np.ndarray:
    """w_pcc at t = 0 of the simulator's emf V sin(w0 t): w1 = V sin, w2 = -V cos (dw/dt = [[0, -w0], [w0, 0]] w)."""
    return np.array([0.0, -V_PEAK])


def test_the_steady_state_of_the_regulator_equations_tracks_the_reference_on_the_simulator() -> None:
    # Started in z = Pi w and driven by v[k] = gamma S^k w, the simulator's grid current must follow the reference
    # sinusoid. Open loop, nothing corrects the simulator's own approximation: it takes the emf linear over each
    # period, whose chord lies inside the arc by up to d = V (w0 Ts)^2 / 8 (0.015 V) with the sign of the emf for a
    # half cycle; at low frequency the filter integrates that bias on L_f + L_g, at most n_half d Ts / (L_f + L_g)
    # (0.052 A) after a half cycle of n_half periods. Any error of the model (a command one period late is ~6 V off)
    # moves the current by amperes.
    n_half = round(0.5 / (PARAMS.f0 * PARAMS.ts))
    chord = V_PEAK * (PARAMS.omega0 * PARAMS.ts) ** 2 / 8.0
    bound = n_half * chord * PARAMS.ts / (PARAMS.l_f + PARAMS.l_g)
    w = np.concatenate([_grid_exosystem(), [0.3 * PARAMS.i_rated_peak, -0.9 * PARAMS.i_rated_peak]])
    z = MODEL.pi @ w
    plant = InverterPlant(PARAMS)
    plant.state = (z[0], z[1], z[2])
    held = z[3]
    worst = 0.0
    for _ in range(round(1.0 / (PARAMS.f0 * PARAMS.ts))):
        sample = plant.measure()
        worst = max(worst, abs(sample.i_inv - w[2]))
        command = float(MODEL.gamma @ w)
        plant.advance(held)
        held, w = command, MODEL.s @ w
    assert worst < bound


def test_the_model_predicts_the_simulator_one_period_ahead() -> None:
    # From the simulator's states, the applied command, the new command and the emf's exosystem, the model's next
    # states equal the simulator's up to the simulator's own approximation: it takes the emf linear over the period,
    # whose chord departs from the arc by at most d = V (w0 Ts)^2 / 8 (0.015 V). That drives the grid current by at
    # most d Ts / L_g (1.9e-3 A) and the capacitor by half of that times Ts / C_f (2.4e-3 V); i_l sees only that
    # capacitor voltage, Ts / L_f of it. A wrong column of the model moves them by amperes.
    chord = V_PEAK * (PARAMS.omega0 * PARAMS.ts) ** 2 / 8.0
    bound_i_inv = chord * PARAMS.ts / PARAMS.l_g
    bound_v_c = 0.5 * bound_i_inv * PARAMS.ts / PARAMS.c_f
    bound_i_l = bound_v_c * PARAMS.ts / PARAMS.l_f
    plant = InverterPlant(PARAMS)
    rng = np.random.default_rng(3)
    held, w_pcc, worst = 0.0, _grid_exosystem(), np.zeros(3)
    for _ in range(2000):  # six cycles, commands around the PCC voltage so that the currents stay bounded
        sample = plant.measure()
        command = sample.v_pcc + float(rng.uniform(-20.0, 20.0))
        z = np.array([sample.i_l, sample.v_c, sample.i_inv, held])
        predicted = MODEL.a @ z + MODEL.b * command + MODEL.p @ np.concatenate([w_pcc, [0.0, 0.0]])
        plant.advance(held)
        held, w_pcc = command, MODEL.rotation @ w_pcc
        worst = np.maximum(worst, np.abs(predicted[:3] - np.array(plant.state)))
        assert predicted[3] == command
    assert not plant.tripped
    assert worst[2] < bound_i_inv and worst[1] < bound_v_c and worst[0] < bound_i_l


def test_two_samples_of_a_sinusoid_give_its_exosystem_state() -> None:
    # w = from_samples [y_k, y_k-1] for y = V sin(w0 t + phase): w1 = y_k, w2 = -V cos(w0 t_k + phase); the 2x2
    # inverse has a condition number ~2 / (w0 Ts) (106), so 1e-12 V of 340 V holds with margin.
    for phase in np.linspace(0.0, 2.0 * math.pi, 7):
        t = 0.37
        y = [V_PEAK * math.sin(PARAMS.omega0 * (t - j * PARAMS.ts) + phase) for j in (0, 1)]
        expected = V_PEAK * np.array([math.sin(PARAMS.omega0 * t + phase), -math.cos(PARAMS.omega0 * t + phase)])
        assert np.allclose(MODEL.from_samples @ y, expected, rtol=0.0, atol=1e-9)


def test_the_pcc_estimator_has_its_double_pole_and_converges_to_the_sinusoid() -> None:
    estimator = PccEstimator(MODEL.rotation, 50.0, PARAMS.ts)
    radius = math.exp(-2.0 * math.pi * 50.0 * PARAMS.ts)
    closed = MODEL.rotation @ (np.eye(2) - np.outer(estimator.gain, [1.0, 0.0]))
    assert np.allclose(np.poly(closed), np.poly([radius, radius]), rtol=0.0, atol=1e-12)
    w = _grid_exosystem()
    for _ in range(round(0.1 / PARAMS.ts)):  # 0.1 s = 31 time constants of 1 / (2 pi 50 Hz)
        posterior = estimator.posterior(float(w[0]))
        assert np.array_equal(estimator.posterior(float(w[0])), posterior)  # asking again changes nothing
        estimator.commit(posterior)
        w = MODEL.rotation @ w
    assert np.allclose(estimator.posterior(float(w[0])), w, rtol=0.0, atol=1e-6 * V_PEAK)


@pytest.mark.parametrize("radius", [0.0, 0.3, 0.6])
def test_the_deadbeat_gain_puts_every_pole_at_the_radius(radius: float) -> None:
    # Repeated eigenvalues are ill-conditioned (they move by eps^(1/4)); the characteristic polynomial is not.
    closed = MODEL.a + np.outer(MODEL.b, deadbeat_gain(MODEL, radius))
    assert np.allclose(np.poly(closed), np.poly(np.full(4, radius)), rtol=0.0, atol=1e-9)
    if radius == 0.0:  # nilpotent: the error is gone after four periods
        assert np.max(np.abs(np.linalg.matrix_power(closed, 4))) < 1e-9


def test_the_lq_gain_equals_python_controls_dlqr() -> None:
    import control

    q, r = 1.0 / PARAMS.i_rated_peak**2, 0.3 / V_PEAK**2
    gain, _ = lq_gain(MODEL, q, r)
    weight = np.zeros((4, 4))
    weight[2, 2] = q
    reference, _, _ = control.dlqr(MODEL.a, MODEL.b[:, None], weight, np.array([[r]]))
    assert np.allclose(gain, -np.asarray(reference)[0], rtol=1e-9, atol=0.0)
