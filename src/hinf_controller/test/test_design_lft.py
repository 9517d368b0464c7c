"""The uncertainty LFT reproduces the grid-side branch exactly and, closed around the filter side, the plant model;
the generalised plant's channels match transfer functions derived by hand from eqs. (1)-(4)."""

from __future__ import annotations

import control
import numpy as np
import pytest

from hinf_controller.design.generalized_plant import filter_side, generalized_plant, pade_delay
from hinf_controller.design.uncertainty import GridBox, lft_m, upper_lft
from inverter_plant import load_parameters, transfer_functions

PARAMS = load_parameters()
BOX = GridBox.from_parameters(PARAMS)
OMEGAS = (1.0, 2 * np.pi * 60.0, 2 * np.pi * 1500.0, 2 * np.pi * 2e4, 1e6)


def test_box_matches_table_one() -> None:
    # L_T^N = l_g + 0.265 mH, w_L = 0.265 mH, R_T^N = r_g + 0.025 Ohm, w_R = 0.025 Ohm (Table I ranges).
    assert BOX.l_t(-1.0) == pytest.approx(PARAMS.l_g, rel=1e-12)
    assert BOX.l_t(1.0) == pytest.approx(PARAMS.l_g + 5.3e-4, rel=1e-12)
    assert BOX.r_t(-1.0) == pytest.approx(PARAMS.r_g, rel=1e-12)
    assert BOX.r_t(1.0) == pytest.approx(PARAMS.r_g + 0.05, rel=1e-12)


@pytest.mark.parametrize("d_l, d_r", [(0.0, 0.0), (-1.0, -1.0), (-1.0, 1.0), (1.0, -1.0), (1.0, 1.0), (0.3, -0.7)])
def test_upper_lft_is_the_grid_branch(d_l: float, d_r: float) -> None:
    # F_U(M, Delta) is an exact identity, so only rounding separates it from 1/(s L_T + R_T): 1e-9 relative.
    system = upper_lft(lft_m(BOX), np.array([d_l, d_r]))
    for omega in OMEGAS:
        s = 1j * omega
        expected = 1.0 / (s * BOX.l_t(d_l) + BOX.r_t(d_r))
        assert abs(complex(system(s)) - expected) <= 1e-9 * abs(expected)


def test_m_entries_are_the_papers() -> None:
    # Every row of the paper's M is [-s w_L, -w_R, 1] / (s L_T^N + R_T^N).
    m = lft_m(BOX)
    for omega in OMEGAS:
        s = 1j * omega
        row = np.array([-s * BOX.w_l, -BOX.w_r, 1.0]) / (s * BOX.l_t_nom + BOX.r_t_nom)
        np.testing.assert_allclose(m(s), np.tile(row, (3, 1)), rtol=1e-9)


def _weights() -> tuple[control.StateSpace, control.StateSpace, control.StateSpace]:
    w_s = control.ss(control.tf([1.0, 2.0e3], [1.0, 50.0]), inputs="e", outputs="z_s")
    w_cs = control.ss(control.tf([0.2, 100.0], [1.0, 1.0e5]), inputs="v_inv", outputs="z_cs")
    w_d = control.ss(control.tf([3.0e3], [1.0, 6.0e3]), inputs="v_th_hat", outputs="v_th")
    return w_s, w_cs, w_d


def test_generalized_plant_channels_match_hand_derivation() -> None:
    # Open loop at the box centre: i_inv = G_inv D v_inv - G_Th (v_th + s w_L w_L + w_R w_R), with the Delta
    # inputs entering in series with v_th (they perturb the voltage across the grid-side branch).
    d_l, d_r = 0.4, 0.05
    w_s, w_cs, w_d = _weights()
    delay = pade_delay(75e-6, 2)
    plant = generalized_plant(PARAMS, w_s, w_cs, w_d, delay, (d_l, d_r))
    g_inv, g_th = transfer_functions(PARAMS, BOX.l_th(0.0), BOX.r_th(0.0))
    index_in = {name: k for k, name in enumerate(plant.input_labels)}
    index_out = {name: k for k, name in enumerate(plant.output_labels)}
    for omega in OMEGAS[:4]:
        s = 1j * omega
        p = plant(s)
        gi, gt, dl, ws, wcs, wd = (complex(x(s)) for x in (g_inv, g_th, delay, w_s, w_cs, w_d))
        expected = {
            ("zd_l", "wd_l"): -s * BOX.w_l * gt,
            ("zd_l", "wd_r"): -(d_l / d_r) * BOX.w_r * gt,
            ("zd_r", "wd_l"): -(d_r / d_l) * s * BOX.w_l * gt,
            ("zd_r", "v_inv"): d_r * gi * dl,
            ("zd_l", "v_th_hat"): -d_l * gt * wd,
            ("z_s", "i_ref"): ws,
            ("z_s", "v_inv"): -ws * gi * dl,
            ("z_cs", "v_inv"): wcs,
            ("z_cs", "i_ref"): 0.0,
            ("e", "i_ref"): 1.0,
            ("e", "v_inv"): -gi * dl,
            ("e", "v_th_hat"): gt * wd,
            ("e", "wd_r"): (1.0 / d_r) * BOX.w_r * gt,
        }
        for (out, inp), value in expected.items():
            got = complex(p[index_out[out], index_in[inp]])
            # Different but exact realisations: agreement to rounding, 1e-8 of the channel's size.
            assert abs(got - value) <= 1e-8 * max(abs(value), 1e-12), (out, inp, omega, got, value)


@pytest.mark.parametrize("d_l, d_r", [(-1.0, -1.0), (-1.0, 1.0), (1.0, -1.0), (1.0, 1.0), (0.3, -0.7)])
def test_filter_side_closed_by_the_lft_is_the_plant_model(d_l: float, d_r: float) -> None:
    # The synthesis plant is the filter side of the one model closed by the uncertain grid branch; at any Delta it
    # must be eq. (4) at that grid impedance. Exact identities again, different realisations: 1e-9 relative.
    branch = control.ss(upper_lft(lft_m(BOX), np.array([d_l, d_r])), inputs="u_t", outputs="i_inv")
    blocks = [filter_side(PARAMS), branch, control.summing_junction(inputs=["v_c", "-v_th"], output="u_t")]
    plant = control.interconnect(blocks, inplist=["v_br", "v_th"], outlist="i_inv")
    g_inv, g_th = transfer_functions(PARAMS, BOX.l_th(d_l), BOX.r_th(d_r))
    for omega in OMEGAS:
        s = 1j * omega
        got = plant(s)
        for value, expected in ((got[0, 0], complex(g_inv(s))), (got[0, 1], -complex(g_th(s)))):
            assert abs(complex(value) - expected) <= 1e-9 * abs(expected), (omega, value, expected)


@pytest.mark.parametrize("l_th_range", [(0.0, 1.0), (0.0, 5.3e-4), (1e-4, 3e-3)])
def test_box_corners_are_the_range_ends_exactly(l_th_range: tuple[float, float]) -> None:
    # L_T - l_g put a corner of [0, 1.0] at l_th = -4.4e-17 H, which the plant model refuses as negative.
    box = GridBox.from_parameters(PARAMS.model_copy(update={"l_th_range": l_th_range}))
    assert (box.l_th(-1.0), box.l_th(1.0)) == l_th_range
    assert box.l_th(0.0) == pytest.approx(box.l_t_nom - PARAMS.l_g, rel=1e-12)
    assert (box.r_th(-1.0), box.r_th(1.0)) == PARAMS.r_th_range
