"""SOGI-SRF-PLL on synthetic v_pcc (240 V RMS, 60 Hz, 20 kHz): lock, harmonics, frequency steps, sag.

Phase error = true phase of the synthetic fundamental at a sample minus the PLL's ``theta`` for that same sample,
wrapped to (-pi, pi].  The true phase is accumulated sample by sample, ``theta[n+1] = theta[n] + 2 pi f[n] Ts``,
so it stays continuous through frequency steps.  The bounds are the requirements of issue 4.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence

import pytest

from pll_refgen import SogiPll

TS = 5e-5
F0 = 60.0
V_RMS = 240.0
V_PEAK = V_RMS * math.sqrt(2.0)
CYCLE = 1.0 / (F0 * TS)  # samples per nominal cycle (333.3)


def samples(cycles: float) -> int:
    return round(cycles * CYCLE)


def wrap(angle: float) -> float:
    """Angle in (-pi, pi]."""
    return math.atan2(math.sin(angle), math.cos(angle))


def simulate(
    n_steps: int,
    theta0: float = 0.0,
    freq: Callable[[int], float] = lambda n: F0,
    scale: Callable[[int], float] = lambda n: 1.0,
    harmonics: Sequence[tuple[int, float, float]] = (),
    pll: SogiPll | None = None,
) -> tuple[list[float], list[float], list[float]]:
    """Run a PLL (cold start at theta_hat = 0 unless given) on a synthetic voltage.

    ``v[n] = V_PEAK scale(n) (sin th[n] + sum a_h sin(h th[n] + phi_h))``; returns per-sample phase error (deg),
    RMS estimate (V) and frequency estimate (Hz).
    """
    pll = pll if pll is not None else SogiPll(ts=TS, f_nominal=F0, v_nominal=V_RMS)
    theta = theta0
    errors: list[float] = []
    v_rms: list[float] = []
    freqs: list[float] = []
    for n in range(n_steps):
        v = math.sin(theta) + sum(a * math.sin(h * theta + phi) for h, a, phi in harmonics)
        theta_hat, v_est, f_est = pll.step(V_PEAK * scale(n) * v)
        errors.append(math.degrees(wrap(theta - theta_hat)))
        v_rms.append(v_est)
        freqs.append(f_est)
        theta = (theta + 2.0 * math.pi * freq(n) * TS) % (2.0 * math.pi)
    return errors, v_rms, freqs


def peak(values: Sequence[float]) -> float:
    return max(abs(v) for v in values)


@pytest.mark.parametrize("initial_error_deg", [90.0, -90.0])
def test_cold_start_lock(initial_error_deg: float) -> None:
    errors, v_rms, freqs = simulate(samples(20), theta0=math.radians(initial_error_deg))
    assert abs(errors[0] - initial_error_deg) < 1e-9  # the run really starts 90 deg off
    assert peak(errors[samples(4):]) < 2.0
    assert peak(errors[samples(10):]) < 0.05
    steady = slice(samples(15), samples(20))
    assert max(abs(v / V_RMS - 1.0) for v in v_rms[steady]) < 0.005
    assert peak([f - F0 for f in freqs[steady]]) < 0.01


@pytest.mark.parametrize("phases", [(0.0, 0.0, 0.0), (math.pi / 3, math.pi, -math.pi / 2)])
def test_harmonic_ripple(phases: tuple[float, float, float]) -> None:
    harmonics = [(3, 0.03, phases[0]), (5, 0.02, phases[1]), (7, 0.01, phases[2])]
    errors, _, _ = simulate(samples(25), harmonics=harmonics)
    steady = errors[samples(15):]
    # The ripple is there (the SOGI passes some of each harmonic), and it is small.
    assert 0.01 < peak(steady) < 0.5


@pytest.mark.parametrize("step_hz", [1.0, -1.0])
def test_frequency_step(step_hz: float) -> None:
    at = samples(20)
    errors, _, freqs = simulate(samples(40), freq=lambda n: F0 + (step_hz if n >= at else 0.0))
    assert peak(errors[at:at + samples(2)]) > 0.5  # the step disturbs the phase (a ramp of 360 deg/s)
    assert peak(errors[at + samples(10):]) < 0.1
    assert peak([f - (F0 + step_hz) for f in freqs[at + samples(15):]]) < 0.01


@pytest.mark.parametrize("sag_phase_deg", [0.0, 45.0, 90.0])
def test_voltage_sag(sag_phase_deg: float) -> None:
    at = samples(20) + round(sag_phase_deg / 360.0 * CYCLE)
    errors, v_rms, _ = simulate(samples(40), scale=lambda n: 0.8 if n >= at else 1.0)
    assert max(abs(v / (0.8 * V_RMS) - 1.0) for v in v_rms[at + samples(3):]) < 0.005
    # A pure amplitude step leaves the true phase unchanged; the only phase disturbance is the SOGI's own
    # transient, at most asin(0.2/0.8) = 14.5 deg.  Loss of lock (a slip towards +-180 deg) would exceed it.
    assert peak(errors[at:]) < math.degrees(math.asin(0.2 / 0.8))
    assert peak(errors[at + samples(10):]) < 0.1


def test_theta_range_and_reset_reproduces_run() -> None:
    pll = SogiPll(ts=TS, f_nominal=F0, v_nominal=V_RMS)
    first = [pll.step(V_PEAK * math.sin(0.3 + 2.0 * math.pi * F0 * TS * n)) for n in range(samples(5))]
    assert all(0.0 <= theta < 2.0 * math.pi for theta, _, _ in first)
    pll.reset()
    second = [pll.step(V_PEAK * math.sin(0.3 + 2.0 * math.pi * F0 * TS * n)) for n in range(samples(5))]
    assert first == second


def test_no_voltage_free_runs_at_nominal_frequency() -> None:
    """With v_pcc = 0 the PLL free-runs at nominal frequency and reports 0 V (no division by zero)."""
    pll = SogiPll(ts=TS, f_nominal=F0, v_nominal=V_RMS)
    outputs = [pll.step(0.0) for _ in range(samples(2))]
    assert all(v == 0.0 for _, v, _ in outputs)
    assert all(f == pytest.approx(F0, rel=1e-12) for _, _, f in outputs)  # 2 pi f / 2 pi, up to rounding
