"""The shipped PR controller in closed loop with an exact-ZOH averaged-bridge plant, in process (no ROS)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.signal import cont2discrete

from inverter_plant import load_parameters, state_space
from pr_baseline import PRController, load_gains

PARAMS = load_parameters()
CYCLE_STEPS = round(PARAMS.f_sw / PARAMS.f0)  # 333.33 -> steps per grid cycle (for averaging windows)


class ZohPlant:
    """Averaged bridge + LCL + Thevenin grid, exact ZOH at Ts; the grid emf is taken at each interval's midpoint.

    A stand-in for the project's plant simulator: a command computed from the samples of step k is applied over
    [t_{k+1}, t_{k+2}) (one sample of computation delay), clipped to +-V_dc like the averaged bridge.
    """

    def __init__(self, l_th: float, r_th: float = 0.0) -> None:
        system = state_space(PARAMS, l_th, r_th)
        self.ad, bd, _, _, _ = cont2discrete((system.A, system.B, system.C, system.D), PARAMS.ts, method="zoh")
        self.b_v, self.b_th = bd[:, 0], bd[:, 1]
        self.c, self.d_th = np.asarray(system.C), np.asarray(system.D)[:, 1]
        self.x = np.zeros(3)
        self.v_applied = 0.0

    def measure(self, v_th: float) -> np.ndarray:
        """``[i_inv, v_pcc, i_l, v_c]`` at the sample instant, with the grid emf ``v_th`` there."""
        return self.c @ self.x + self.d_th * v_th

    def advance(self, v_command: float, v_th_mid: float) -> None:
        """Apply the held command over one period, then latch ``v_command`` for the next one."""
        self.x = self.ad @ self.x + self.b_v * self.v_applied + self.b_th * v_th_mid
        self.v_applied = max(-PARAMS.v_dc, min(PARAMS.v_dc, v_command))


def grid_emf(t: float) -> float:
    return math.sqrt(2.0) * PARAMS.v_rms * math.sin(PARAMS.omega0 * t)


def reference(t: float, scale: float = 1.0) -> float:
    """Rated current at pf 0.95 (lagging the emf by acos(pf)), times ``scale``."""
    return scale * PARAMS.i_rated_peak * math.sin(PARAMS.omega0 * t - math.acos(PARAMS.pf))


def run(controller, plant: ZohPlant, steps: int, scale=lambda t: 1.0, swap_at: int | None = None, other=None):
    """Simulate; returns arrays of t, i_ref, i_inv. With ``other``, it drives the plant until ``swap_at`` while
    ``controller`` tracks it, then ``controller`` takes over."""
    ts = PARAMS.ts
    t_log, ref_log, i_log = np.empty(steps), np.empty(steps), np.empty(steps)
    for k in range(steps):
        t = k * ts
        i_inv, v_pcc, i_l, _ = plant.measure(grid_emf(t))
        i_ref = reference(t, scale(t))
        if other is not None and k < swap_at:
            v = other.step(i_ref, i_inv, v_pcc, i_l)
            controller.track(v, i_ref, i_inv, v_pcc, i_l)
        else:
            v = controller.step(i_ref, i_inv, v_pcc, i_l)
        plant.advance(v, grid_emf(t + 0.5 * ts))
        t_log[k], ref_log[k], i_log[k] = t, i_ref, i_inv
    return t_log, ref_log, i_log


def shipped() -> PRController:
    return PRController(load_gains(), PARAMS.omega0, PARAMS.ts, PARAMS.v_dc)


def tracking_error_percent(l_th: float) -> float:
    """Steady-state tracking error RMS over the last 6 grid cycles of 0.4 s, in % of the rated RMS current."""
    _, ref, i = run(shipped(), ZohPlant(l_th), steps=8000)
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
    controller, plant = shipped(), ZohPlant(1.0e-4)
    sag = range(10 * CYCLE_STEPS, 15 * CYCLE_STEPS)
    peak_after, saturated, ts = 0.0, 0, PARAMS.ts
    for k in range(25 * CYCLE_STEPS):
        t = k * ts
        i_inv, v_pcc, i_l, _ = plant.measure(grid_emf(t))
        controller.v_limit = 0.8 * math.sqrt(2.0) * PARAMS.v_rms if k in sag else PARAMS.v_dc
        v = controller.step(reference(t), i_inv, v_pcc, i_l)
        saturated += controller.saturated
        if k >= sag.stop + CYCLE_STEPS:  # one cycle for the current driven by the grid during the sag to decay
            peak_after = max(peak_after, abs(i_inv))
        plant.advance(v, grid_emf(t + 0.5 * ts))
    assert saturated > CYCLE_STEPS
    assert peak_after < 1.10 * PARAMS.i_rated_peak


def test_swap_from_another_controller_is_bumpless():
    """The shipped PR tracks a differently tuned PR that drives the plant, then takes over at rated power."""
    other = PRController(load_gains().with_changes(kp=8.0), PARAMS.omega0, PARAMS.ts, PARAMS.v_dc)
    swap = 20 * CYCLE_STEPS
    _, ref, i = run(shipped(), ZohPlant(1.0e-4), steps=swap + 2 * CYCLE_STEPS, swap_at=swap, other=other)
    before = np.max(np.abs(ref[swap - CYCLE_STEPS:swap] - i[swap - CYCLE_STEPS:swap]))
    after = np.max(np.abs(ref[swap:] - i[swap:]))
    # issue 5's target: a transient below 5 % of the rated peak current
    assert after < before + 0.05 * PARAMS.i_rated_peak
