"""Physics of the plant model: phasors, resonance, bridges, exact integration, continuity, protection."""

from __future__ import annotations

import cmath
import itertools
import math

import numpy as np
import pytest

from inverter_plant import load_parameters, resonance_frequency, state_space, transfer_functions
from inverter_plant.bridge import unipolar_intervals, unipolar_pulse
from inverter_plant.grid import GridSource
from inverter_plant.parameters import Harmonic
from inverter_plant.sampled_loop import discrete_plant
from inverter_plant.simulator import ExactPropagator, InverterPlant

P = load_parameters()
TS = P.ts
W0 = P.omega0
V_TH = math.sqrt(2.0) * P.v_rms
STEPS_PER_3_CYCLES = 1000  # 3 / 60 Hz = 50 ms = 1000 periods of 50 us: DFT windows hold whole cycles


def fundamental(samples: np.ndarray, t: np.ndarray) -> complex:
    """Complex amplitude A of Im(A exp(j w0 t)) over whole cycles."""
    return complex(2.0j * np.mean(samples * np.exp(-1j * W0 * t)))


def feedforward_command(l_th: float, current: complex) -> complex:
    """Bridge voltage phasor that injects ``current`` by eq. (4)."""
    g_inv, g_th = transfer_functions(P, l_th, 0.0)
    return (current + g_th(1j * W0) * V_TH) / g_inv(1j * W0)


def run_sinusoid(plant: InverterPlant, v_inv: complex, n_steps: int) -> tuple[np.ndarray, np.ndarray]:
    """Apply Im(v_inv exp(j w0 t)) sampled at each period's middle (no controller delay); (t, i_inv) samples."""
    t, i = np.empty(n_steps), np.empty(n_steps)
    for k in range(n_steps):
        sample = plant.measure()
        t[k], i[k] = sample.t, sample.i_inv
        plant.advance(abs(v_inv) * math.sin(W0 * (sample.t + 0.5 * TS) + cmath.phase(v_inv)))
    return t, i


def test_transfer_functions_match_the_state_space_model() -> None:
    for l_th in (0.0, 2.65e-4, 5.3e-4):
        g_inv, g_th = transfer_functions(P, l_th, 0.05)
        response = state_space(P, l_th, 0.05)
        for f in (10.0, 60.0, 420.0, 1500.0, 5000.0):
            h = response(2j * math.pi * f)  # outputs x inputs
            assert h[0, 0] == pytest.approx(g_inv(2j * math.pi * f), rel=1e-9)
            assert -h[0, 1] == pytest.approx(g_th(2j * math.pi * f), rel=1e-9)


@pytest.mark.parametrize("l_th", [0.0, 5.3e-4])
def test_open_loop_steady_state_equals_the_phasor(l_th: float) -> None:
    plant = InverterPlant(P, l_th=l_th, r_th=0.05)
    v_inv = feedforward_command(l_th, 30.0 * cmath.exp(-0.3j))
    # 1 s: the lightly damped resonance (decay 8.4 1/s) is down to 2e-4 of its start; analyse the last 3 cycles.
    t, i = run_sinusoid(plant, v_inv, round(1.0 / TS))
    measured = fundamental(i[-STEPS_PER_3_CYCLES:], t[-STEPS_PER_3_CYCLES:])
    g_inv, g_th = transfer_functions(P, l_th, 0.05)
    # The held midpoint samples of a sine have the fundamental sinc(w0 ts / 2) (= 1 - 1.5e-5) of the sine itself.
    expected = g_inv(1j * W0) * v_inv * np.sinc(W0 * TS / 2 / math.pi) - g_th(1j * W0) * V_TH
    assert abs(measured) == pytest.approx(abs(expected), rel=0.005)
    assert math.degrees(abs(cmath.phase(measured / expected))) < 0.5


@pytest.mark.parametrize(("l_th", "f_expected"), [(0.0, 1949.0), (5.3e-4, 1412.0)])
def test_resonance_of_the_discrete_model_matches_the_formula(l_th: float, f_expected: float) -> None:
    f_formula = resonance_frequency(P, l_th)
    assert f_formula == pytest.approx(f_expected, rel=1e-3)  # the 1.95 kHz and 1.41 kHz
    poles = np.linalg.eigvals(discrete_plant(P, l_th, 0.0).A)
    pair = poles[np.argmax(np.abs(np.angle(poles)))]
    f_model = abs(np.angle(pair)) / (2.0 * math.pi * TS)  # z = exp(s ts); unaliased below fs/2 = 10 kHz
    assert f_model == pytest.approx(f_formula, rel=0.01)


def test_closed_form_periods_equal_the_matrix_exponential_interval_by_interval() -> None:
    system = state_space(P, 3e-4, 0.02)
    propagator = ExactPropagator(system.A, system.B, TS)
    rng = np.random.default_rng(1)
    x = [12.0, 250.0, -8.0]
    full = propagator.period(x, 100.0, 20.0, 30.0)
    assert full == pytest.approx(propagator.span(x, TS, 100.0, 20.0, 30.0), rel=1e-12, abs=1e-10)
    # PWM: the five constant-voltage intervals one after the other, each from its own matrix exponential, the emf
    # on the period's chord; the closed form must give the same state (1e-10: rounding of the exponentials).
    for v_command in (-700.0, -420.0, -3.0, 0.0, 1e-6, 77.0, 399.0, 700.0):
        v_th0, v_th1 = rng.uniform(-340.0, 340.0, 2)
        reference, start = list(x), 0.0
        for duration, level in unipolar_intervals(v_command, P.v_dc, TS):
            chord = [v_th0 + (v_th1 - v_th0) * t / TS for t in (start, start + duration)]
            if duration > 0.0:
                reference = propagator.span(reference, duration, level, *chord)
            start += duration
        level, width = unipolar_pulse(v_command, P.v_dc, TS)
        closed = propagator.pwm_period(x, level, width, v_th0, v_th1)
        assert closed == pytest.approx(reference, rel=1e-10, abs=1e-9)


def test_unipolar_pwm_intervals_average_to_the_command() -> None:
    for v_command in (-600.0, -250.0, 0.0, 123.0, 499.0, 700.0):
        intervals = unipolar_intervals(v_command, P.v_dc, TS)
        assert sum(d for d, _ in intervals) == pytest.approx(TS, rel=1e-12)
        average = sum(d * v for d, v in intervals) / TS
        assert average == pytest.approx(max(-P.v_dc, min(P.v_dc, v_command)), abs=1e-9)
        assert all(d >= 0.0 for d, _ in intervals)


def test_switched_and_averaged_bridges_give_the_same_fundamental() -> None:
    v_inv = feedforward_command(1e-4, P.i_rated_peak * cmath.exp(-1j * math.acos(P.pf)))
    currents = {}
    for bridge in ("averaged", "switched"):
        plant = InverterPlant(P, l_th=1e-4, bridge_model=bridge)
        t, i = run_sinusoid(plant, v_inv, round(0.6 / TS))
        currents[bridge] = fundamental(i[-STEPS_PER_3_CYCLES:], t[-STEPS_PER_3_CYCLES:])
    assert abs(currents["switched"]) == pytest.approx(abs(currents["averaged"]), rel=0.01)
    assert math.degrees(abs(cmath.phase(currents["switched"] / currents["averaged"]))) < 0.5


@pytest.mark.slow
def test_switching_ripple_at_twice_fsw_is_what_the_lcl_attenuation_predicts() -> None:
    """Integrate the switched bridge with 40 extra sample points per period over 3 cycles; the grid-current
    spectrum around 2 f_sw must equal |G_inv(jw)| times the exact spectrum of the pulse train."""
    l_th = 1e-4
    v_inv = feedforward_command(l_th, P.i_rated_peak * cmath.exp(-1j * math.acos(P.pf)))
    plant = InverterPlant(P, l_th=l_th, bridge_model="switched")
    run_sinusoid(plant, v_inv, round(0.5 / TS))  # settle
    system = state_space(P, l_th, 0.0)
    propagator = ExactPropagator(system.A, system.B, TS)
    fine = 40
    x = list(plant.state)
    t0 = plant.time
    i_fine, edges = [], []  # edges: (start, end, level) of every constant-voltage interval
    for k in range(STEPS_PER_3_CYCLES):
        t_k = t0 + k * TS
        command = abs(v_inv) * math.sin(W0 * (t_k + 0.5 * TS) + cmath.phase(v_inv))
        start = 0.0
        for duration, level in unipolar_intervals(command, P.v_dc, TS):
            edges.append((t_k + start - t0, t_k + start + duration - t0, level))
            start += duration
        cuts = np.cumsum([d for d, _ in unipolar_intervals(command, P.v_dc, TS)])[:-1]
        points = sorted({*(j * TS / fine for j in range(fine)), *cuts, TS})
        for a, b in itertools.pairwise(points):
            if any(abs(a - m * TS / fine) < 1e-15 for m in range(fine)):
                i_fine.append(x[2])
            *_, level = _interval_at(edges[-5:], t_k - t0 + 0.5 * (a + b))
            # The plant takes the emf on its chord over the period; so does this finer run.
            v_s, v_e = (V_TH * math.sin(W0 * (t_k + edge)) for edge in (0.0, TS))

            def emf(tau: float, v_s: float = v_s, v_e: float = v_e) -> float:
                return v_s + (v_e - v_s) * tau / TS

            x = propagator.span(x, b - a, level, emf(a), emf(b))
        plant.advance(command)
        assert x == pytest.approx(list(plant.state), rel=1e-9, abs=1e-9)  # the fine run is the plant's run
    period = STEPS_PER_3_CYCLES * TS
    n = np.arange(1, len(i_fine) // 2)
    spectrum_i = np.fft.rfft(np.array(i_fine))[1 : len(n) + 1] * 2 / len(i_fine)
    omega = 2 * math.pi * n / period
    spectrum_v = np.zeros(len(n), dtype=complex)
    for s, e, level in edges:
        if level and e > s:
            spectrum_v += level * (np.exp(-1j * omega * s) - np.exp(-1j * omega * e)) / (1j * omega)
    spectrum_v *= 2 / period
    g_inv, _ = transfer_functions(P, l_th, 0.0)
    band = (n / period > 1.5 * P.f_sw) & (n / period < 2.5 * P.f_sw)
    predicted = np.abs(g_inv(1j * omega[band])) * np.abs(spectrum_v[band])
    ripple_measured = math.sqrt(np.sum(np.abs(spectrum_i[band]) ** 2) / 2)
    ripple_predicted = math.sqrt(np.sum(predicted**2) / 2)
    band_rms_v = math.sqrt(np.sum(np.abs(spectrum_v[band]) ** 2) / 2)
    assert band_rms_v > 0.2 * P.v_dc  # the band holds the PWM ripple cluster (180 V RMS here)
    # 0.57 mA RMS here; 2 % covers the leakage of what is left of the start-up transient into the band.
    assert ripple_measured == pytest.approx(ripple_predicted, rel=0.02)
    # Unipolar PWM has no carrier cluster at f_sw: all that is there are the images of the held command at
    # f_sw +- f0, each of amplitude about |V_inv| f0 / f_sw.
    at_fsw = (n / period > 0.5 * P.f_sw) & (n / period < 1.5 * P.f_sw)
    rms_at_fsw = math.sqrt(np.sum(np.abs(spectrum_v[at_fsw]) ** 2) / 2)
    assert rms_at_fsw < 2.0 * abs(v_inv) * P.f0 / P.f_sw
    assert rms_at_fsw < 0.02 * band_rms_v


def _interval_at(edges: list[tuple[float, float, float]], t: float) -> tuple[float, float, float]:
    for start, end, level in edges:
        if start <= t < end:
            return start, end, level
    raise AssertionError(f"no bridge interval holds t = {t}")


def test_grid_inductance_jump_keeps_the_states_continuous() -> None:
    plant = InverterPlant(P, l_th=0.0)
    v_inv = feedforward_command(0.0, 40.0 + 0j)
    run_sinusoid(plant, v_inv, 600)
    steps = []
    previous = np.array(plant.state)
    for k in range(200):
        if k == 100:
            plant.set_grid_impedance(5.3e-4, 0.05)
            assert np.array_equal(np.array(plant.state), previous)  # the change itself moves no state
        sample = plant.measure()
        plant.advance(abs(v_inv) * math.sin(W0 * (sample.t + 0.5 * TS) + cmath.phase(v_inv)))
        current = np.array(plant.state)
        steps.append(np.abs(current - previous))
        previous = current
    steps_array = np.array(steps)
    # One-step increments right after the jump are no larger than the largest of the 100 steps before it:
    # no state jumps (a jump would be one huge increment).
    assert np.all(steps_array[100] <= 2.0 * steps_array[:100].max(axis=0))
    assert plant.l_th == 5.3e-4


def test_over_current_trips_and_the_blocked_bridge_brings_i_l_to_zero() -> None:
    plant = InverterPlant(P, l_th=0.0)
    for _ in range(400):
        plant.advance(P.v_dc)  # a stuck-on bridge: the current ramps until the protection trips
        if plant.tripped:
            break
    assert plant.tripped and "over-current" in plant.trip_reason
    assert plant.trip_current == pytest.approx(2.0 * P.i_rated_peak)
    assert max(abs(plant.state[0]), abs(plant.state[2])) > plant.trip_current
    # Diodes clamp v_inv = -v_dc sign(i_l): i_l falls at about (v_dc + v_c) / L_f, i.e. within a few ms.
    for _ in range(200):
        plant.advance(P.v_dc)  # commands are ignored while tripped
    assert plant.state[0] == 0.0
    # The capacitor and the grid branch remain: v_c follows the grid, |v_c| below v_dc.
    assert abs(plant.state[1]) < P.v_dc
    plant.reset_trip()
    assert not plant.tripped and plant.trip_reason == ""


def test_grid_emf_equals_its_formula_through_setting_changes_and_advances() -> None:
    """The kept emf (now and one period ahead) must be the waveform itself after every setter and advance."""
    grid = GridSource(240.0, 60.0, harmonics={5: Harmonic(amplitude=0.04, phase=0.3)})
    theta, scale, frequency, harmonics = 0.0, 1.0, 60.0, {5: (0.04, 0.3)}

    def expected(delay: float) -> float:
        phase = theta + 2.0 * math.pi * frequency * delay
        v = math.sin(phase) + sum(a * math.sin(h * phase + p) for h, (a, p) in harmonics.items())
        return math.sqrt(2.0) * 240.0 * scale * v

    for k in range(400):
        if k == 100:
            grid.set_scale(scale := 0.8)
        if k == 150:
            grid.set_harmonic(3, 0.05, -1.0)
            harmonics[3] = (0.05, -1.0)
        if k == 200:
            grid.set_frequency(frequency := 59.5)
        assert grid.value() == pytest.approx(expected(0.0), abs=1e-9)  # V; phase rounding ~1e-13 rad
        assert grid.value(TS) == pytest.approx(expected(TS), abs=1e-9)
        dt = TS if k % 3 else 0.7 * TS  # the advance either takes over the value asked ahead or evaluates anew
        grid.advance(dt)
        theta += 2.0 * math.pi * frequency * dt
    assert grid.scale == 0.8 and grid.frequency == 59.5 and grid.harmonics[3].amplitude == 0.05
    with pytest.raises(TypeError):
        grid.harmonics[3] = Harmonic()  # read-only: only set_harmonic changes the waveform
