"""The shipped PR controller in closed loop with the project's plant simulator, in process (no ROS)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from gfvsi_common.controller import Sensed, apply_step
from inverter_plant import load_parameters
from inverter_plant.closed_loop import simulate
from inverter_plant.simulator import InverterPlant, Measurement
from pr_baseline import PRController, load_gains

PARAMS = load_parameters()
CYCLE_STEPS = round(PARAMS.f_sw / PARAMS.f0)  # 333.33 -> steps per grid cycle (for averaging windows)


def reference(t: float, scale: float = 1.0) -> float:
    """Rated current at pf 0.95 (lagging the emf by acos(pf)), times ``scale``."""
    return scale * PARAMS.i_rated_peak * math.sin(PARAMS.omega0 * t - math.acos(PARAMS.pf))


def run(controller, plant: InverterPlant, steps: int, swap_at: int | None = None, other=None):
    """Simulate with the one-sample computation delay; returns arrays of t, i_ref, i_inv. With ``other``, it
    drives the plant until ``swap_at`` while ``controller`` tracks it, then ``controller`` takes over."""

    def law(m: Measurement) -> float:
        now = Sensed.of(m, reference(m.t))
        if other is not None and m.step < swap_at:
            v = apply_step(other, now, PARAMS.v_dc)
            apply_step(controller, now, PARAMS.v_dc, v)
            return v
        return apply_step(controller, now, PARAMS.v_dc)

    measurements, _ = simulate(plant, law, steps)
    t = np.array([m.t for m in measurements])
    i_inv = np.array([m.i_inv for m in measurements])
    return t, np.array([reference(x) for x in t]), i_inv


def shipped() -> PRController:
    return PRController(load_gains(), PARAMS.omega0, PARAMS.ts)


def tracking_error_percent(l_th: float) -> float:
    """Steady-state tracking error RMS over the last 6 grid cycles of 0.4 s, in % of the rated RMS current."""
    _, ref, i = run(shipped(), InverterPlant(PARAMS, l_th=l_th), steps=8000)
    window = slice(-6 * CYCLE_STEPS, None)
    return 100.0 * float(np.sqrt(np.mean((ref[window] - i[window]) ** 2))) / PARAMS.i_rated_rms


@pytest.mark.parametrize("l_th", [1.0e-4, 5.3e-4])
def test_pr_tracks_rated_current(l_th):
    # The resonator at w0 (peak gain 260 Ohm against |Z| ~ 1 Ohm of the filter at 60 Hz) leaves a steady error of
    # well under 1 % of rated current; 1 % is the bar for the H-infinity controller.
    error = tracking_error_percent(l_th)
    print(f"PR tracking error RMS at L_Th = {l_th * 1e3:.2f} mH: {error:.3f} % of rated RMS current")
    assert error < 1.0


def test_pr_recovers_from_five_cycles_of_saturation():
    """A dc-bus sag cuts the limit to 0.8 x the grid peak for 5 cycles; after it the current must not overshoot
    the reference peak by more than 10 % (the resonator states would wind up without the conditioning)."""
    controller = shipped()
    # the plant's over-current trip would block the bridge and hide a wind-up overshoot: keep it out of reach
    plant = InverterPlant(PARAMS, l_th=1.0e-4, trip_current=100.0 * PARAMS.i_rated_peak)
    sag = range(10 * CYCLE_STEPS, 15 * CYCLE_STEPS)
    saturated = 0

    def law(m: Measurement) -> float:
        nonlocal saturated
        now = Sensed.of(m, reference(m.t))
        own = controller.compute(now)  # no side effect: apply_step computes the same again
        v = apply_step(controller, now, 0.8 * math.sqrt(2.0) * PARAMS.v_rms if m.step in sag else PARAMS.v_dc)
        saturated += v != own
        return v

    measurements, _ = simulate(plant, law, 25 * CYCLE_STEPS)
    # one cycle for the current driven by the grid during the sag to decay
    peak_after = max(abs(m.i_inv) for m in measurements if m.step >= sag.stop + CYCLE_STEPS)
    assert saturated > CYCLE_STEPS
    assert peak_after < 1.10 * PARAMS.i_rated_peak


def test_swap_from_another_controller_is_bumpless():
    """The shipped PR tracks a differently tuned PR that drives the plant, then takes over at rated power."""
    other = PRController(load_gains().with_changes(kp=8.0), PARAMS.omega0, PARAMS.ts)
    swap = 20 * CYCLE_STEPS
    plant = InverterPlant(PARAMS, l_th=1.0e-4)
    _, ref, i = run(shipped(), plant, steps=swap + 2 * CYCLE_STEPS, swap_at=swap, other=other)
    before = np.max(np.abs(ref[swap - CYCLE_STEPS:swap] - i[swap - CYCLE_STEPS:swap]))
    after = np.max(np.abs(ref[swap:] - i[swap:]))
    # issue 5's target: a transient below 5 % of the rated peak current
    assert after < before + 0.05 * PARAMS.i_rated_peak
