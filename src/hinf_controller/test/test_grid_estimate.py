"""The probe-based grid-inductance estimator (:mod:`hinf_controller.grid_estimate`) on signals built from the
Thevenin relation ``v_pcc = v_th + R_Th i + L_Th di/dt`` in closed form (no loop, no plant).

Facts checked: with the probe flowing, one window gives L_Th and R_Th to rounding whatever the fundamental current
and the emf's 3rd/5th/7th harmonics (they fall on bins the probe does not use); the fundamental current ramping
50 -> 150 % inside the window moves the estimate by 2 % (asserted < 3 %; with a rectangular window the same
window reads 0.78 mH for 4.6 mH: the ramp's spectrum carries Z(w0)); a window
over a step of the emf (a sag) or over a jump of L_Th is refused and the last estimate kept; no probe, no estimate.
The probe derived from the plant is Table I's 500 Hz there, and on a 50 Hz / 10 kHz plant a frequency between
harmonics on which the same window gives the grid impedance; an f0 that is not the plant's is refused.
"""

from __future__ import annotations

import math

import pytest

from hinf_controller.grid_estimate import GridInductanceEstimator, ProbeSpec, derived_probe_hz, probe_window
from inverter_plant import load_parameters

TS, F0 = 5.0e-5, 60.0
W0 = 2.0 * math.pi * F0
V_PEAK, I_PEAK, LAG = 339.4, 64.8, math.acos(0.95)
HARMONICS = {3: 0.045, 5: 0.04, 7: 0.03}  # case5's emf


def _estimator(ts: float = TS, f0: float = F0, **settings: float) -> GridInductanceEstimator:
    """The estimator with the probe ``settings`` resolved for a plant of ``f0`` (Hz) at ``ts`` (s)."""
    return GridInductanceEstimator(ts, ProbeSpec(**settings).resolve(f0, ts))


def _run(estimator: GridInductanceEstimator, n_steps: int, l_th, r_th: float = 0.025, amplitude=lambda t: 1.0,
         emf=lambda t: 1.0, probe: bool = True, start: int = 0, ts: float = TS) -> list[float | None]:
    """Feed ``n_steps`` samples; ``l_th(t)`` (H) and the scalings of the fundamental current and of the emf.

    ``i = amplitude(t) I sin(w0 t - lag) + probe``, ``v_pcc = emf(t) v_th + R i + L di/dt`` with ``di/dt`` in closed
    form (``amplitude`` is differentiated numerically, it is smooth or constant). Returns the estimate after each.
    """
    out = []
    w_p, a_p = 2.0 * math.pi * estimator.settings.frequency, estimator.settings.amplitude
    w0 = 2.0 * math.pi * estimator.settings.f0
    for k in range(start, start + n_steps):
        t = k * ts  # the estimator counts samples from its construction, so its probe is a_p sin(w_p t)
        assert estimator.probe() == pytest.approx(a_p * math.sin(w_p * t), abs=1e-12)
        a, da = amplitude(t), (amplitude(t + 1e-7) - amplitude(t - 1e-7)) / 2e-7
        i = a * I_PEAK * math.sin(w0 * t - LAG) + (a_p * math.sin(w_p * t) if probe else 0.0)
        di = da * I_PEAK * math.sin(w0 * t - LAG) + a * I_PEAK * w0 * math.cos(w0 * t - LAG) + (
            a_p * w_p * math.cos(w_p * t) if probe else 0.0)
        v_th = emf(t) * V_PEAK * (math.sin(w0 * t) + sum(m * math.sin(h * w0 * t) for h, m in HARMONICS.items()))
        estimator.update(i, v_th + r_th * i + l_th(t) * di)
        out.append(estimator.l_th_h)
    return out


@pytest.mark.parametrize("l_th", [0.0, 2.65e-4, 5.3e-4, 4.6e-3])
def test_one_window_gives_the_grid_impedance(l_th: float) -> None:
    estimator = _estimator()
    estimates = _run(estimator, 1000, lambda t: l_th)
    # the signals are exact sinusoids on the bins (closed-form derivative): the DFT ratio holds to rounding
    # (measured 1e-15 H, 1e-12 Ohm)
    assert estimates[-1] == pytest.approx(l_th, abs=1e-10)
    assert estimator.r_th_ohm == pytest.approx(0.025, abs=1e-8)
    assert estimates[998] is None  # not before the window is full


def test_a_moving_fundamental_does_not_leak_into_the_estimate() -> None:
    """The fundamental current ramps 50 % -> 150 % over 10 ms in mid-window (a load step through the loop)."""
    def ramp(t: float) -> float:
        x = min(max((t - 0.02) / 0.01, 0.0), 1.0)
        return 0.5 + (3.0 * x**2 - 2.0 * x**3)  # smooth

    estimator = _estimator()
    estimates = _run(estimator, 1200, lambda t: 4.6e-3, amplitude=ramp)
    assert estimator.accepted
    assert estimates[-1] == pytest.approx(4.6e-3, rel=0.03)


@pytest.mark.parametrize("event", ["sag", "jump"])
def test_a_window_over_a_grid_event_is_refused_and_the_estimate_kept(event: str) -> None:
    """A 20 % emf step, or L_Th jumping 0.1 -> 4.6 mH, at t = 0.06 s: the windows that span it are refused."""
    estimator = _estimator()
    before = _run(estimator, 1200, lambda t: 1.0e-4)[-1]
    assert before == pytest.approx(1.0e-4, abs=1e-7)
    emf = (lambda t: 0.8 if t >= 0.06 else 1.0) if event == "sag" else (lambda t: 1.0)
    l_th = (lambda t: 1.0e-4) if event == "sag" else (lambda t: 4.6e-3 if t >= 0.06 else 1.0e-4)
    refused, last = 0, before
    for block in range(50):  # 1000 samples: every window that holds the event
        estimate = _run(estimator, 20, l_th, emf=emf, start=1200 + 20 * block)[-1]
        if not estimator.accepted:
            refused += 1
            assert estimate == last  # kept
        else:  # a window with the event at its oldest edge, where the Hann weight is ~0: it reads the new grid
            assert estimate == pytest.approx(1.0e-4 if event == "sag" else 4.6e-3, rel=0.05), block
        last = estimate
    assert refused >= 48  # measured 49 (sag) and 48 (jump) of the 50
    after = _run(estimator, 1000, l_th, emf=emf, start=2200)[-1]  # a clean window after the event
    assert after == pytest.approx(1.0e-4 if event == "sag" else 4.6e-3, rel=1e-4)


def test_without_the_probe_current_there_is_no_estimate() -> None:
    estimator = _estimator()
    _run(estimator, 2000, lambda t: 4.6e-3, probe=False)
    assert estimator.l_th_h is None and not estimator.accepted


@pytest.mark.parametrize(("settings", "words"), [
    ({"window_cycles": 2}, "whole number"),  # 2 cycles of 60 Hz are 666.7 samples
    ({"frequency_hz": 480.0}, "between harmonics"),  # the 8th harmonic
    ({"frequency_hz": 520.0}, "between harmonics"),  # fine itself, but 480 Hz two bins below is the 8th
    ({"frequency_hz": 510.0}, "whole number"),  # between bins
])
def test_a_probe_the_window_cannot_isolate_is_refused(settings: dict, words: str) -> None:
    with pytest.raises(ValueError, match=words):
        _estimator(**settings)


def test_the_derived_probe_is_table_is_and_lies_between_harmonics_on_any_plant() -> None:
    """Table I: exactly the 500 Hz the shipped files carry (bin 25 of 1000); 50 Hz at 10 kHz: 416.7 Hz on bin 25 of
    600, its check bin 383.3 Hz, both a third of f0 from a harmonic (the 8th) and away from the 3rd, 5th, 7th."""
    table_i = load_parameters()
    assert ProbeSpec().resolve(table_i.f0, table_i.ts).frequency == 500.0
    settings = ProbeSpec().resolve(50.0, 1.0e-4)
    assert settings.frequency == pytest.approx(1250.0 / 3.0, rel=1e-15) == derived_probe_hz(50.0, 3)
    assert probe_window(1.0e-4, settings) == (600, 25)
    for f_hz in (settings.frequency, settings.frequency - 2.0 * 50.0 / 3.0):
        order = f_hz / 50.0
        assert abs(order - round(order)) == pytest.approx(1.0 / 3.0, rel=1e-12) and round(order) == 8


def test_a_probe_of_another_grid_frequency_is_refused() -> None:
    # Table I's 500 Hz is the 10th harmonic of 50 Hz: the window cannot separate it from the emf
    with pytest.raises(ValueError, match=r"between harmonics of 50\.0 Hz"):
        ProbeSpec(frequency_hz=500.0).resolve(50.0, 1.0e-4)
    with pytest.raises(ValueError, match="f0_hz is 60 Hz but the plant's grid is 50 Hz"):
        ProbeSpec(f0_hz=60.0).resolve(50.0, 1.0e-4)


@pytest.mark.parametrize("l_th", [0.0, 3.0e-3])
def test_the_derived_probe_gives_the_grid_impedance_at_50_hz(l_th: float) -> None:
    estimator = _estimator(ts=1.0e-4, f0=50.0)
    estimates = _run(estimator, 600, lambda t: l_th, ts=1.0e-4)
    assert estimates[-1] == pytest.approx(l_th, abs=1e-10)  # exact sinusoids on the bins, as at 60 Hz
    assert estimator.r_th_ohm == pytest.approx(0.025, abs=1e-8)
