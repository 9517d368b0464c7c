"""The design helper's loop analysis against an independent frequency-response computation, and the issue's claims."""

from __future__ import annotations

import math

import control
import numpy as np
import pytest
from scipy.signal import cont2discrete

from inverter_plant import load_parameters, state_space
from pr_baseline.design import Spec, gains_for
from pr_baseline.gains import default_gains_path, load_gains
from pr_baseline.loop import analyse

PARAMS = load_parameters()
TS = PARAMS.ts
OMEGA = 2.0 * math.pi * np.geomspace(1.0, 0.5 / TS * (1 - 1e-9), 20000)  # rad/s, dense to Nyquist
L_TH_BOX = (0.0, 1.0e-4, 5.3e-4)


def independent_loop(gains, l_th: float) -> np.ndarray:
    """``L(e^{jwTs})`` from scratch: analytic prewarped-Tustin resonators, ZOH plant matrices, z^-1, inner paths;
    with ``feedback: i_l`` the regulated current is ``i_l - C_f/Ts (1 - z^-1) v_pcc`` (the corrected reference)."""
    z = np.exp(1j * OMEGA * TS)
    controller = np.full(OMEGA.shape, gains.kp, dtype=complex)
    for h, k in gains.resonant_gains.items():
        w_h = h * PARAMS.omega0
        s = 1j * w_h * np.tan(OMEGA * TS / 2.0) / math.tan(w_h * TS / 2.0)  # Tustin prewarped at w_h
        controller += 2.0 * k * gains.cutoff * s / (s**2 + 2.0 * gains.cutoff * s + w_h**2)
    system = state_space(PARAMS, l_th, 0.0)
    ad, bd, c, d, _ = cont2discrete((system.A, system.B, system.C, system.D), TS, method="zoh")
    states = np.linalg.solve(z[:, None, None] * np.eye(3) - ad, np.broadcast_to(bd[:, :1], (z.size, 3, 1)))
    g = (c @ states)[:, :, 0].T + d[:, :1]  # outputs x frequencies
    g_inv, g_pcc, g_l = g[0], g[1], g[2]
    inner = g_pcc - gains.active_damping * (g_l - g_inv)  # v_cmd = v_fb + v_pcc - k_ad (i_l - i_inv)
    if gains.feedback == "i_l":
        k_c = PARAMS.c_f / TS if gains.capacitor_correction else 0.0
        regulated = g_l - k_c * (1.0 - 1.0 / z) * g_pcc
    else:
        regulated = g_inv
    g_eff = regulated / z / (1.0 - inner / z)
    return controller * g_eff


@pytest.mark.parametrize("preset", ["pr", "pr_paper_il"])
@pytest.mark.parametrize("l_th", L_TH_BOX)
def test_helper_margins_match_python_control(l_th, preset):
    gains = load_gains(default_gains_path(preset))
    report = analyse(PARAMS, gains, l_th)
    gm, pm, _, _ = control.margin(control.frd(independent_loop(gains, l_th), OMEGA, smooth=True))
    # 0.5 deg / 0.1 dB: the tolerance; both sides refine crossings, so they agree far more closely
    assert report.margins.pm_deg == pytest.approx(pm, abs=0.5)
    assert report.margins.gm_db == pytest.approx(20.0 * math.log10(gm), abs=0.1)


def test_shipped_gains_meet_the_phase_margin_at_the_stiff_grid_and_stay_stable_in_the_box():
    gains = load_gains()
    reports = [analyse(PARAMS, gains, l_th) for l_th in L_TH_BOX]
    assert all(r.stable for r in reports)
    assert reports[0].margins.pm_deg >= Spec().pm_deg
    # the weak grid lowers the resonance towards the crossover: the margin shrinks monotonically
    assert reports[0].margins.pm_deg > reports[1].margins.pm_deg > reports[2].margins.pm_deg


def test_plain_pr_at_1500_hz_is_unstable_and_active_damping_fixes_it():
    spec = Spec().for_plant(PARAMS)
    assert spec.crossover_hz == 1500.0  # 3/40 of Table I's 20 kHz: the paper's bandwidth
    plain = gains_for(PARAMS, spec.crossover_hz, 0.0, spec)
    damped = gains_for(PARAMS, spec.crossover_hz, 30.0, spec)
    for l_th in L_TH_BOX:
        # the LCL resonance (1.4-1.95 kHz) lies below fs/6 = 3.3 kHz, where grid-current feedback with 1.5 samples of
        # delay cannot damp it; capacitor-current feedback adds the damping
        assert not analyse(PARAMS, plain, l_th).stable
        assert analyse(PARAMS, damped, l_th).stable


def test_independent_closed_loop_poles_agree_on_stability():
    # Nyquist on the independent response: the closed loop is stable iff 1 + L has as many encirclements as
    # open-loop poles outside the unit circle (none here: plant, delay and prewarped resonators are all stable)
    for gains, stable in ((load_gains(), True), (gains_for(PARAMS, 1500.0, 0.0, Spec()), False),
                          (load_gains(default_gains_path("pr_paper_il")), True)):
        response = 1.0 + independent_loop(gains, 0.0)
        full = np.concatenate([response, np.conj(response[::-1])])
        winding = np.sum(np.diff(np.unwrap(np.angle(full)))) / (2.0 * math.pi)
        assert (abs(winding) < 0.5) == stable
