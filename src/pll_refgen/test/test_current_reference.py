"""Current reference: the paper's equation, set-point limits, voltage floor, step-ahead convention."""

from __future__ import annotations

import math

import numpy as np
import pytest

from inverter_plant import load_parameters
from pll_refgen import ReferenceGenerator, ReferenceSettings, SetpointError, SogiPll, current_reference

PARAMS = load_parameters()  # Table I: 11 kVA, 240 V, 60 Hz, pf 0.95, Ts = 50 us
THETA = np.linspace(0.0, 2.0 * np.pi, 2000, endpoint=False)  # one cycle, uniform: sinusoid means are exact


def waveform(reference: ReferenceGenerator, v_rms: float) -> np.ndarray:
    return np.array([reference.i_ref(theta, v_rms) for theta in THETA])


def test_rated_setpoint_amplitude_and_lag() -> None:
    reference = ReferenceGenerator(PARAMS)
    reference.set_power(10_450.0, 3_430.0)
    i_ref = waveform(reference, PARAMS.v_rms)
    # Fundamental of i = A sin(theta - lag): 2 mean(i sin) = A cos(lag), 2 mean(i cos) = -A sin(lag).
    a, b = 2.0 * np.mean(i_ref * np.sin(THETA)), 2.0 * np.mean(i_ref * np.cos(THETA))
    assert math.hypot(a, b) == pytest.approx(64.8, rel=1e-3)
    assert math.degrees(math.atan2(-b, a)) == pytest.approx(18.2, abs=0.1)
    assert reference.amplitude_nominal == pytest.approx(64.8, rel=1e-3)
    assert math.degrees(reference.phase_lag) == pytest.approx(18.2, abs=0.1)


@pytest.mark.parametrize(
    ("p_ref", "q_ref"),
    [(10_450.0, 3_430.0), (10_450.0, -3_430.0), (0.0, 5_000.0), (0.0, -5_000.0), (-8_000.0, 2_000.0), (0.0, 0.0)],
)
def test_waveform_delivers_setpoint(p_ref: float, q_ref: float) -> None:
    """At nominal voltage, v = V sqrt(2) sin(theta) and i_ref carry exactly P = mean(v i), Q = mean(v_90 i),
    with v_90 = V sqrt(2) sin(theta - pi/2) (positive Q: current lags).  atan2 makes every quadrant right."""
    reference = ReferenceGenerator(PARAMS)
    reference.set_power(p_ref, q_ref)
    i_ref = waveform(reference, PARAMS.v_rms)
    v_peak = PARAMS.v_rms * math.sqrt(2.0)
    p = np.mean(v_peak * np.sin(THETA) * i_ref)
    q = np.mean(v_peak * np.sin(THETA - np.pi / 2.0) * i_ref)
    # Uniform samples over a whole cycle average sinusoid products exactly; only rounding remains.
    assert p == pytest.approx(p_ref, rel=1e-9, abs=1e-6)
    assert q == pytest.approx(q_ref, rel=1e-9, abs=1e-6)
    expected = [current_reference(p_ref, q_ref, theta, PARAMS.v_rms) for theta in THETA]
    np.testing.assert_allclose(i_ref, expected, rtol=1e-12, atol=1e-12)


def test_zero_setpoint_gives_zero_current() -> None:
    reference = ReferenceGenerator(PARAMS)
    reference.set_power(0.0, 0.0)
    assert all(reference.i_ref_next(theta, v, PARAMS.f0) == 0.0 for theta in THETA[::50] for v in (0.0, 240.0))


def test_overload_150_percent_accepted_160_rejected() -> None:
    reference = ReferenceGenerator(PARAMS)
    q_per_s = math.sqrt(1.0 - PARAMS.pf**2)
    reference.set_power(1.5 * PARAMS.s_rated * PARAMS.pf, 1.5 * PARAMS.s_rated * q_per_s)
    assert reference.amplitude_nominal == pytest.approx(1.5 * PARAMS.i_rated_peak, rel=1e-12)
    p160, q160 = 1.6 * PARAMS.s_rated * PARAMS.pf, 1.6 * PARAMS.s_rated * q_per_s
    with pytest.raises(SetpointError) as error:
        reference.set_power(p160, q160)
    message = str(error.value)
    assert f"{1.6 * PARAMS.i_rated_peak:.4g} A" in message  # the value asked for
    assert f"limit {1.5 * PARAMS.i_rated_peak:.4g} A" in message  # and the limit
    assert reference.p_ref == pytest.approx(1.5 * PARAMS.s_rated * PARAMS.pf)  # the 150 % set-point stays


def test_limit_is_a_setting() -> None:
    reference = ReferenceGenerator(PARAMS, ReferenceSettings(current_limit_pu=1.7))
    reference.set_power(1.6 * PARAMS.s_rated, 0.0)
    assert reference.amplitude_nominal == pytest.approx(1.6 * PARAMS.i_rated_peak, rel=1e-12)


@pytest.mark.parametrize(("p_ref", "q_ref", "name"), [(math.nan, 0.0, "p_ref"), (0.0, math.inf, "q_ref")])
def test_non_finite_setpoint_rejected(p_ref: float, q_ref: float, name: str) -> None:
    with pytest.raises(SetpointError, match=name):
        ReferenceGenerator(PARAMS).set_power(p_ref, q_ref)


def test_voltage_floor() -> None:
    settings = ReferenceSettings()
    reference = ReferenceGenerator(PARAMS, settings)
    reference.set_power(PARAMS.s_rated, 0.0)
    v_floor = settings.v_floor_pu * PARAMS.v_rms
    # Above the floor: constant power, the amplitude grows as 1/V (0.8 pu sag -> 1.25 x).
    assert reference.amplitude(0.8 * PARAMS.v_rms) == pytest.approx(1.25 * PARAMS.i_rated_peak, rel=1e-12)
    # Below it (start-up: V = 0, deep sag) the amplitude stays at its value at the floor.
    at_floor = math.sqrt(2.0) * PARAMS.s_rated / v_floor
    for v in (0.0, 1e-9, 0.5 * v_floor):
        assert reference.amplitude(v) == pytest.approx(at_floor, rel=1e-12)
        assert abs(reference.i_ref_next(1.0, v, PARAMS.f0)) <= at_floor


def test_step_ahead_convention() -> None:
    """The reference made at step k is for step k + 1: it uses the phase the PLL gives to sample k + 1, and it
    follows the true phase of sample k + 1 within the lock accuracy, whereas the un-advanced phase lags one sample
    (2 pi 60 Hz 50 us = 1.08 deg)."""
    pll = SogiPll(ts=PARAMS.ts, f_nominal=PARAMS.f0, v_nominal=PARAMS.v_rms)
    reference = ReferenceGenerator(PARAMS)
    reference.set_power(10_450.0, 3_430.0)
    w_ts = PARAMS.omega0 * PARAMS.ts
    v_peak = PARAMS.v_rms * math.sqrt(2.0)
    outputs = [pll.step(v_peak * math.sin(w_ts * n)) for n in range(4000)]  # 12 cycles
    for k in range(len(outputs) - 1):
        theta, v_rms, freq = outputs[k]
        step = reference.theta_next(theta, freq) - outputs[k + 1][0]
        assert math.atan2(math.sin(step), math.cos(step)) == pytest.approx(0.0, abs=1e-9)  # equal modulo 2 pi
        expected = reference.amplitude(v_rms) * math.sin(outputs[k + 1][0] - reference.phase_lag)
        assert reference.i_ref_next(theta, v_rms, freq) == pytest.approx(expected, abs=1e-9)
    ahead, same = [], []
    for k in range(3400, 3999):  # locked: more than 10 cycles in
        theta, v_rms, freq = outputs[k]
        ideal_next = current_reference(10_450.0, 3_430.0, w_ts * (k + 1), PARAMS.v_rms)
        ahead.append(abs(reference.i_ref_next(theta, v_rms, freq) - ideal_next))
        same.append(abs(reference.i_ref(theta, v_rms) - ideal_next))
    # Lock spec: < 0.05 deg and 0.5 % V -> at most 64.8 A * (0.05 deg + 0.5 %) = 0.38 A.
    assert max(ahead) < 64.8 * (math.radians(0.05) + 0.005)
    # Without the advance the error reaches amplitude * 2 sin(w Ts / 2) = 1.22 A.
    assert max(same) > 0.9 * reference.amplitude_nominal * w_ts
