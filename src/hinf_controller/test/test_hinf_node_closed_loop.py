"""The shipped H-infinity design, as the node runs it, in closed loop with the plant simulator (no ROS): rated
power at pf 0.95, averaged bridge, steady-state tracking error against the design's own frequency response."""

from __future__ import annotations

import cmath
import math

import numpy as np
import pytest

from gfvsi_common.controller import Sensed, apply_step
from hinf_controller.design_file import default_design_path, load_design
from hinf_controller.runtime import StateSpaceController
from inverter_plant import load_parameters
from inverter_plant.closed_loop import simulate
from inverter_plant.sampled_loop import closed_loop
from inverter_plant.simulator import InverterPlant, Measurement

PARAMS = load_parameters()
DESIGN = load_design(default_design_path("hinf_paper"), expected_ts=PARAMS.ts)  # the 1-DOF design
PHI = math.acos(PARAMS.pf)  # the current lags the grid emf at rated pf
SETTLE_STEPS = 6000  # 0.3 s: the slowest closed-loop mode at w0 has decayed (the error changes < 0.01 % after)
WINDOW_STEPS = 2000  # 0.1 s = exactly 6 cycles of 60 Hz at 20 kHz


def reference(t: float) -> float:
    """Rated peak current, lagging the grid emf sqrt(2) V sin(w0 t) by acos(pf), A."""
    return PARAMS.i_rated_peak * math.sin(PARAMS.omega0 * t - PHI)


def tracking_error_percent(l_th: float) -> float:
    """Steady-state RMS of i_ref - i_inv over 6 cycles after 0.3 s, in % of the rated RMS current."""
    controller = StateSpaceController(DESIGN)
    plant = InverterPlant(PARAMS, l_th=l_th)

    def law(sample: Measurement) -> float:
        return apply_step(controller, Sensed.of(sample, reference(sample.t)), PARAMS.v_dc)

    measurements, _ = simulate(plant, law, SETTLE_STEPS + WINDOW_STEPS)
    error = np.array([reference(m.t) - m.i_inv for m in measurements[SETTLE_STEPS:]])
    return 100.0 * math.sqrt(float(np.mean(error**2))) / PARAMS.i_rated_rms


def predicted_error_percent(l_th: float) -> float:
    """The same from the design's discrete closed loop at w0: E = I_ref - (G I_ref - Y V_th), phasors."""
    loop = closed_loop(PARAMS, DESIGN.to_statespace(), l_th, 0.0)
    response = loop(cmath.exp(1j * PARAMS.omega0 * PARAMS.ts))
    i_ref = PARAMS.i_rated_peak * cmath.exp(-1j * PHI)
    v_th = math.sqrt(2.0) * PARAMS.v_rms
    error = i_ref - (response[0, 0] * i_ref + response[0, 1] * v_th)
    return 100.0 * abs(error) / math.sqrt(2.0) / PARAMS.i_rated_rms


@pytest.mark.parametrize("l_th", [1.0e-4, 5.3e-4])
def test_hinf_tracking_error_is_the_designs(l_th: float) -> None:
    error = tracking_error_percent(l_th)
    predicted = predicted_error_percent(l_th)
    print(f"H-infinity at L_Th = {l_th * 1e3:.2f} mH: tracking error RMS {error:.3f} % of rated RMS current "
          f"(design's frequency response: {predicted:.3f} %)")
    # Time domain and frequency response of one linear loop: they differ only by the simulator's exact
    # (first-order-hold) treatment of the grid emf over each period against the design model's zero-order hold,
    # at most half a sample = 0.54 deg at 60 Hz on the disturbance term: under 1 % of the error. (A reference one
    # step late would add 64.8 A x 1.08 deg = 1.2 A peak: tens of %.)
    assert error == pytest.approx(predicted, rel=0.01)
    # Issue 5's target: below 1 % of rated RMS current (0.65 % here: |Y(j w0)| ~ 1.1e-3 S on the 340 V emf peak).
    assert error < 1.0
