"""The one discrete plant and the sampled loop built on it, against independent constructions: the simulator's own
exact integration, and python-control's ZOH discretisation, unit delay and ``interconnect``."""

from __future__ import annotations

import math

import control
import numpy as np
import pytest

from inverter_plant import load_parameters, state_space
from inverter_plant.sampled_loop import closed_loop, discrete_plant, input_sensitivity
from inverter_plant.simulator import ExactPropagator

P = load_parameters()
TS = P.ts
GRID = [(0.0, 0.0), (5.3e-4, 0.05), (3.0e-3, 0.01)]  # (L_Th H, R_Th Ohm): stiff, the box corner, a weak grid
F_HZ = np.array([10.0, 60.0, 420.0, 2500.0, 7000.0])  # away from the lightly damped LCL resonance (1.4-1.95 kHz)
# Different realisations of the same rational functions agree to rounding amplified by the conditioning of (zI - A)
# away from the poles: up to 5e-12 relative here, so 1e-9 leaves two orders of margin and still catches any error
# in a matrix entry.
RTOL = 1e-9


def controller() -> control.StateSpace:
    """A small discrete controller reading the error, the filter current and the PCC voltage: 2 Ohm proportional and
    200 Ohm/s (forward-Euler) integral gain on e, 10 Ohm of active damping on i_l and unit PCC feed-forward; the loop
    is stable at every point of ``GRID``."""
    return control.ss([[1.0]], [[TS, 0.0, 0.0]], [[200.0]], [[2.0, -10.0, 1.0]], TS,
                      inputs=["e", "i_l", "v_pcc"], outputs="v_inv")


def reference_loop(l_th: float, r_th: float) -> control.StateSpace:
    """The same loop from python-control blocks: inputs i_ref, v_th, d (added to the bridge voltage); outputs
    i_inv and the bridge voltage v_br."""
    measured = ["i_inv", "v_pcc", "i_l"]
    plant = control.sample_system(state_space(P, l_th, r_th)[measured, :], TS, method="zoh")
    plant = control.ss(plant.A, plant.B, plant.C, plant.D, TS, inputs=["v_br", "v_th"], outputs=measured)
    delay = control.ss([[0.0]], [[1.0]], [[1.0]], [[0.0]], TS, inputs="v_inv", outputs="v_del")
    blocks = [plant, controller(), delay, control.summing_junction(inputs=["v_del", "d"], output="v_br", dt=TS),
              control.summing_junction(inputs=["i_ref", "-i_inv"], output="e", dt=TS)]
    return control.interconnect(blocks, inplist=["i_ref", "v_th", "d"], outlist=["i_inv", "v_br"], dt=TS)


@pytest.mark.parametrize(("l_th", "r_th"), GRID)
def test_discrete_plant_is_one_period_of_the_simulator_with_the_emf_held(l_th: float, r_th: float) -> None:
    # ExactPropagator integrates with its own (Van Loan) matrix exponential; a held emf is its case v_th1 = v_th0.
    plant = discrete_plant(P, l_th, r_th)
    system = state_space(P, l_th, r_th)
    propagator = ExactPropagator(system.A, system.B, TS)
    rng = np.random.default_rng(7)
    for _ in range(5):
        x, (v_inv, v_th) = rng.normal(0.0, [20.0, 300.0, 20.0]), rng.uniform(-400.0, 400.0, 2)
        stepped = plant.A @ x + plant.B @ np.array([v_inv, v_th])
        exact = propagator.period(list(x), v_inv, v_th, v_th)
        np.testing.assert_allclose(stepped, exact, rtol=1e-12, atol=1e-12 * np.max(np.abs(exact)))


def test_outputs_are_selectable_and_v_pcc_is_the_emf_on_a_stiff_grid() -> None:
    full = discrete_plant(P, 1e-3, 0.02)
    picked = discrete_plant(P, 1e-3, 0.02, outputs=("v_c", "i_inv"))
    assert list(picked.output_labels) == ["v_c", "i_inv"]
    np.testing.assert_array_equal(picked.C, full.C[[3, 0]])
    np.testing.assert_array_equal(picked.D, full.D[[3, 0]])
    stiff = discrete_plant(P, outputs=("v_pcc",))
    np.testing.assert_array_equal(stiff.C, np.zeros((1, 3)))
    np.testing.assert_array_equal(stiff.D, [[0.0, 1.0]])
    with pytest.raises(ValueError, match="v_th"):
        discrete_plant(P, outputs=("v_th",))


@pytest.mark.parametrize(("l_th", "r_th"), GRID)
def test_the_computation_delay_is_one_sample_on_the_command_only(l_th: float, r_th: float) -> None:
    held = discrete_plant(P, l_th, r_th)
    delayed = discrete_plant(P, l_th, r_th, delay=True)
    assert list(delayed.state_labels) == ["i_l", "v_c", "i_inv", "v_applied"]
    for z in np.exp(2j * math.pi * F_HZ * TS):
        np.testing.assert_allclose(delayed(z)[:, 0], held(z)[:, 0] / z, rtol=RTOL)
        np.testing.assert_allclose(delayed(z)[:, 1], held(z)[:, 1], rtol=RTOL)


@pytest.mark.parametrize(("l_th", "r_th"), GRID)
def test_closed_loop_equals_the_python_control_interconnection(l_th: float, r_th: float) -> None:
    loop = closed_loop(P, controller(), l_th, r_th)
    reference = reference_loop(l_th, r_th)
    assert list(loop.input_labels) == ["i_ref", "v_th"] and list(loop.output_labels) == ["i_inv", "v_inv", "e"]
    for z in np.exp(2j * math.pi * F_HZ * TS):
        got, want = loop(z), reference(z)
        # The loop rejects the emf: i_inv / v_th is a small difference of terms the size of the open-loop admittance,
        # whose rounding it keeps, so its tolerance is relative to that admittance.
        admittance = abs(complex(discrete_plant(P, l_th, r_th)(z)[0, 1]))
        np.testing.assert_allclose(got[0], want[0, :2], rtol=RTOL, atol=RTOL * admittance)  # i_inv
        np.testing.assert_allclose(got[1] / z, want[1, :2], rtol=RTOL)  # the command is applied one sample later
        np.testing.assert_allclose(got[2], [1.0, 0.0] - got[0], rtol=RTOL)  # e = i_ref - i_inv
    radius = np.max(np.abs(np.linalg.eigvals(loop.A)))
    assert radius < 1.0
    assert radius == pytest.approx(np.max(np.abs(reference.poles())), rel=1e-9)


@pytest.mark.parametrize(("l_th", "r_th"), GRID)
def test_input_sensitivity_is_the_bridge_disturbance_response(l_th: float, r_th: float) -> None:
    _, s_i = input_sensitivity(P, controller(), l_th, r_th, F_HZ)
    reference = reference_loop(l_th, r_th)
    expected = [complex(reference(z)[1, 2]) for z in np.exp(2j * math.pi * F_HZ * TS)]
    np.testing.assert_allclose(s_i, expected, rtol=RTOL)
