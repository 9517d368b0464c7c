"""Settling after an event, growing-oscillation detection and trips, from synthetic bags."""

from __future__ import annotations

import numpy as np
import pytest

from gfvsi_tools.analysis import analyse_bag
from gfvsi_tools.analysis.synthetic import write_run_bag, write_scenario
from inverter_plant import load_parameters

P = load_parameters()
W = 2 * np.pi * P.f0
T_EVENT = 0.02  # s, step 400


def _run(tmp_path, i_inv, i_ref, **kwargs):
    t = np.arange(i_inv.size) * P.ts
    run = tmp_path / "run"
    write_run_bag(run / "bag", i_inv=i_inv, v_pcc=np.sqrt(2) * P.v_rms * np.sin(W * t), i_ref=i_ref, ts=P.ts, **kwargs)
    write_scenario(run, {
        "duration_s": i_inv.size * P.ts, "controller": "hinf",
        "initial": {"pll_refgen": {"p_ref": 0.0, "q_ref": 0.0}},
        "events": [{"t_s": T_EVENT, "node": "pll_refgen", "parameter": "p_ref", "value": 5000.0}],
    })
    return analyse_bag(run / "bag")


@pytest.mark.parametrize("tau", [1e-3, 2.5e-3])
def test_first_order_step_settling_within_one_step(tmp_path, tau):
    # y = A (1 - exp(-(t - t_e)/tau)): |y - A| <= b A from t_e + tau ln(1/b) on; the first sample after that
    # instant is at most one step later, which is the resolution the issue asks for.
    n = 2400
    t = np.arange(n) * P.ts
    amp = 30.0
    after = t >= T_EVENT - P.ts / 2
    i_ref = np.where(after, amp, 0.0)
    i_inv = np.where(after, amp * (1 - np.exp(-(t - T_EVENT) / tau)), 0.0)
    analysis = analyse_bag(_run(tmp_path, i_inv, i_ref).run.bag)
    segment = analysis.segments[1]
    assert segment.t_start == pytest.approx(T_EVENT)
    for band, key in ((0.05, 5.0), (0.02, 2.0)):
        expected = tau * np.log(1 / band)
        assert 0.0 <= segment.response.settling_s[key] - expected <= P.ts + 1e-12
    assert segment.response.overshoot_pct == pytest.approx(0.0, abs=1e-9)
    assert not segment.oscillation.growing


def test_underdamped_step_overshoot(tmp_path):
    # Second-order step, zeta = 0.5: peak overshoot exp(-pi zeta / sqrt(1 - zeta^2)) = 16.3 %; sampled at 50 us
    # with wn = 2000 rad/s the sampled peak is within 0.01 % of it.
    n = 2400
    t = np.arange(n) * P.ts
    zeta, wn, amp = 0.5, 2000.0, 20.0
    wd = wn * np.sqrt(1 - zeta**2)
    tau = np.clip(t - T_EVENT, 0.0, None)
    y = amp * (1 - np.exp(-zeta * wn * tau) * (np.cos(wd * tau) + zeta / np.sqrt(1 - zeta**2) * np.sin(wd * tau)))
    segment = _run(tmp_path, y, np.where(t >= T_EVENT, amp, 0.0)).segments[1]
    assert segment.response.overshoot_pct == pytest.approx(100 * np.exp(-np.pi * zeta / np.sqrt(1 - zeta**2)), abs=0.01)


def test_growing_oscillation_is_detected_and_named(tmp_path):
    # A 2.5 kHz (LCL-resonance-like) error growing x1.3 per cycle on top of perfect tracking, reaching ~8 % of
    # rated current by the end, above the 2 % detection floor.
    n = 3000
    t = np.arange(n) * P.ts
    i_ref = P.i_rated_peak * np.sin(W * t)
    growth = np.exp(np.log(1.3) * P.f0 * t)
    i_inv = i_ref + 0.5 * growth * np.sin(2 * np.pi * 2500.0 * t)
    analysis = _run(tmp_path, i_inv, i_ref)
    osc = analysis.segments[1].oscillation
    assert analysis.unstable and osc.growing
    assert osc.growth_per_cycle == pytest.approx(1.3, rel=0.05)
    # Frequency resolution of the tail is about 1 / (its length) ~ 25 Hz; allow two bins.
    assert osc.freq_hz == pytest.approx(2500.0, abs=50.0)
    assert "growing oscillation at" in osc.description


def test_stable_run_is_not_flagged(tmp_path):
    n = 3000
    t = np.arange(n) * P.ts
    i_ref = P.i_rated_peak * np.sin(W * t)
    decaying = 5.0 * np.exp(-t / 5e-3) * np.sin(2 * np.pi * 2500.0 * t)
    analysis = _run(tmp_path, i_ref + decaying, i_ref)
    assert not analysis.unstable


def test_overcurrent_trip_reported_with_step_and_reason(tmp_path):
    n = 1200
    t = np.arange(n) * P.ts
    i_ref = P.i_rated_peak * np.sin(W * t)
    i_inv = i_ref.copy()
    k_trip = 1000
    i_inv[k_trip] = 1.2 * P.trip_current
    i_inv[k_trip + 1 :] = 0.0
    tripped = (np.arange(n) >= k_trip).astype(float)
    analysis = _run(tmp_path, i_inv, i_ref, tripped=tripped)
    (trip,) = analysis.trips
    assert trip.step == k_trip
    assert trip.t == pytest.approx(k_trip * P.ts)
    assert trip.reason.startswith("over-current: |i_inv|")
    assert [s.tripped for s in analysis.segments] == [False, True]


def test_trip_without_overcurrent_is_a_watchdog_trip(tmp_path):
    n = 1200
    t = np.arange(n) * P.ts
    i_ref = P.i_rated_peak * np.sin(W * t)
    tripped = (np.arange(n) >= 900).astype(float)
    analysis = _run(tmp_path, np.where(tripped > 0, 0.0, i_ref), i_ref, tripped=tripped)
    (trip,) = analysis.trips
    assert trip.step == 900 and "watchdog" in trip.reason
