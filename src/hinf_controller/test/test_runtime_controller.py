"""The runtime state-space controller: linear behaviour, anti-windup recovery, bumpless tracking, validation; stepped
as the node steps it (:func:`gfvsi_common.controller.apply_step`)."""

from __future__ import annotations

import math

import control
import numpy as np
import pytest

from gfvsi_common.controller import Sensed, apply_step
from hinf_controller.design_file import Design
from hinf_controller.runtime import StateSpaceController, antiwindup_gain
from inverter_plant import load_parameters
from inverter_plant.closed_loop import simulate
from inverter_plant.sampled_loop import discrete_plant
from inverter_plant.simulator import InverterPlant, Measurement

PARAMS = load_parameters()
TS = PARAMS.ts
CYCLE = round(PARAMS.f_sw / PARAMS.f0)  # control steps per grid cycle (333)


def sensed(i_ref: float, i_inv: float, v_pcc: float = 0.0, step: int = 0) -> Sensed:
    return Sensed(step, step * TS, i_inv, v_pcc, 0.0, 0.0, i_ref)


def lqg_design() -> Design:
    """A stand-in for the H-infinity design: LQG servo with an ideal 60 Hz internal model on the delayed LCL.

    The controller sees only e = i_ref - i_inv, like the H-infinity one; it is strictly proper (D = 0).
    """
    delayed = discrete_plant(PARAMS, 1.0e-4, outputs=("i_inv",), delay=True)
    ap, bp, cp = delayed.A, delayed.B[:, :1], delayed.C
    resonator = control.sample_system(control.ss(control.tf([1.0, 0.0], [1.0, 0.0, PARAMS.omega0**2])), TS, "tustin",
                                      prewarp_frequency=PARAMS.omega0)
    ar, br, cr = resonator.A, resonator.B, resonator.C
    n, m = ap.shape[0], ar.shape[0]
    a_aug = np.block([[ap, np.zeros((n, m))], [br @ cp, ar]])
    b_aug = np.vstack([bp, np.zeros((m, 1))])
    q = np.block([[cp.T @ cp, np.zeros((n, m))], [np.zeros((m, n)), 1e6 * cr.T @ cr]])
    k, _, _ = control.dlqr(a_aug, b_aug, q, 1e-3 * np.eye(1))
    lo, _, _ = control.dlqe(ap, np.eye(n), cp, np.eye(n), 1e-4 * np.eye(1))
    kp, kr = k[:, :n], k[:, n:]
    # y = i_inv = -e (the reference enters only through e: one degree of freedom)
    a = np.block([[ap - bp @ kp - lo @ cp, -bp @ kr], [np.zeros((m, n)), ar]])
    b = -np.vstack([lo, br])
    return Design.from_statespace(control.ss(a, b, np.hstack([-kp, -kr]), [[0.0]], TS), {"source": "test LQG"})


def short_circuit_plant() -> InverterPlant:
    """The averaged-bridge plant at L_Th = 0.1 mH with a short-circuited grid (emf 0), so only the loop acts.

    The over-current trip would block the bridge and hide the wind-up overshoot these tests look for, so it is
    kept out of reach.
    """
    plant = InverterPlant(PARAMS, l_th=1.0e-4, trip_current=100.0 * PARAMS.i_rated_peak)
    plant.grid.set_scale(0.0)
    return plant


def reference(t: float) -> float:
    """Rated-amplitude sine current reference, A."""
    return PARAMS.i_rated_peak * math.sin(PARAMS.omega0 * t)


@pytest.fixture(scope="module")
def design() -> Design:
    return lqg_design()


@pytest.mark.parametrize("backend", ["python", "numpy"])
def test_unsaturated_step_is_the_linear_controller(design, backend):
    controller = StateSpaceController(design, backend=backend)
    e = np.sin(np.arange(400) * 0.05) + 0.1 * np.cos(np.arange(400) * 1.3)
    expected = control.forced_response(design.to_statespace(), U=e).outputs
    got = np.array([apply_step(controller, sensed(float(x), 0.0), 1e9) for x in e])
    # same arithmetic in another order: agreement to a few ulps of the output scale
    np.testing.assert_allclose(got, expected, rtol=0, atol=1e-9 * np.max(np.abs(expected)))


def test_antiwindup_gain_is_stabilising(design):
    gain = antiwindup_gain(design)
    assert np.max(np.abs(np.linalg.eigvals(design.a - gain @ design.c))) < 1.0
    hanus = Design(TS, np.array([[0.5]]), np.array([[1.0]]), np.array([[0.2]]), np.array([[2.0]]))
    np.testing.assert_allclose(antiwindup_gain(hanus), [[0.5]])  # L = B / D when the zeros are stable


def run_sag(design: Design, antiwindup=None) -> tuple[float, float]:
    """Short-circuit grid (emf 0), sine reference of rated amplitude; the bridge limit is cut to 20 V for 5 cycles
    (the loop needs ~60 V), then restored. Returns (peak |i_inv| after recovery / reference peak, steady error %)."""
    controller = StateSpaceController(design, antiwindup=antiwindup)
    sag_start, sag_end, total = 10 * CYCLE, 15 * CYCLE, 30 * CYCLE
    saturated_steps = 0

    def law(m: Measurement) -> float:
        nonlocal saturated_steps
        now = Sensed.of(m, reference(m.t))
        own = controller.compute(now)  # no side effect: apply_step computes the same again
        v = apply_step(controller, now, 20.0 if sag_start <= m.step < sag_end else PARAMS.v_dc)
        saturated_steps += v != own
        return v

    measurements, _ = simulate(short_circuit_plant(), law, total)
    peak = max(abs(m.i_inv) for m in measurements if m.step >= sag_end)
    errors = [reference(m.t) - m.i_inv for m in measurements if m.step >= total - 5 * CYCLE]
    assert saturated_steps > 2 * CYCLE  # it did saturate, for a large part of the 5 cycles
    error = 100.0 * math.sqrt(float(np.mean(np.square(errors)))) / PARAMS.i_rated_peak
    return peak / PARAMS.i_rated_peak, error


def test_recovers_from_five_cycles_of_saturation_without_overshoot(design):
    ratio, error = run_sag(design)
    print(f"peak after recovery: {ratio:.3f} of the reference peak; steady error {error:.3f} % of peak")
    assert ratio < 1.10  # the bound: overshoot below 10 %
    assert error < 1.0  # and it settles back onto the reference


def test_without_antiwindup_the_same_event_overshoots(design):
    # the check above can fail: the resonant state winds up while saturated and overshoots on recovery
    ratio, _ = run_sag(design, antiwindup=np.zeros((design.order, 1)))
    assert ratio > 1.10


def test_tracking_makes_the_swap_bumpless(design):
    """An inactive controller tracking the active one's command takes over with a small output step."""
    active = StateSpaceController(design)
    standby = StateSpaceController(design)
    standby_untracked = StateSpaceController(design)
    plant = short_circuit_plant()

    def law(m: Measurement) -> float:
        now = Sensed.of(m, reference(m.t))
        v = apply_step(active, now, PARAMS.v_dc)
        apply_step(standby, now, PARAMS.v_dc, v)
        return v

    simulate(plant, law, 6 * CYCLE)
    now = Sensed.of(plant.measure(), reference(plant.measure().t))
    v_active = active.compute(now)
    # the same design: tracking converges (A - L C is stable) to the active controller's state
    assert standby.compute(now) == pytest.approx(v_active, abs=1e-6 * PARAMS.v_dc)
    assert abs(standby_untracked.compute(now) - v_active) > 1.0


def test_reset_and_validation(design):
    controller = StateSpaceController(design)
    for k in range(10):
        apply_step(controller, sensed(1.0, 0.0, step=k), 100.0)
    controller.reset()
    assert not controller.state.any()
    with pytest.raises(RuntimeError, match="without compute"):
        controller.update(0.0)  # nothing computed: nothing to commit
    with pytest.raises(ValueError, match="backend"):
        StateSpaceController(design, backend="gpu")
    with pytest.raises(ValueError, match="unstable"):
        StateSpaceController(design, antiwindup=np.full((design.order, 1), 1e6))


def test_the_schedule_switches_realisation_only_at_a_reference_change() -> None:
    """The shipped default with a weak-grid estimate: the grid's class follows the estimate at once, the running
    realisation only at the next set-point step (a steady sinusoid has r[k] - 2 cos(w0 Ts) r[k-1] + r[k-2] = 0);
    from there the commands are the weak-grid realisation's, from the state the design's own left (an LTI
    simulation that switches matrices at that step; no saturation); reset() starts over on the design's own."""
    from hinf_controller.design_file import default_design_path, load_design

    design = load_design(default_design_path("hinf"))
    realisations = [tuple(getattr(source, key) for key in ("a", "b", "c", "d")) for source in (design, design.schedule)]
    controller = StateSpaceController(design)
    probe = design.schedule.settings.probe
    x, amplitude = np.zeros(design.order), 10.0  # A; with i_inv = 0 the command grows, staying below V_dc
    for k in range(400):
        if k == 50:  # the estimate reads case4's weak grid (held: the estimator's first window takes 1000 steps)
            controller.estimator.l_th_h = 4.6e-3
        if k == 250:
            amplitude = 11.0  # the set-point step
        i_ref = amplitude * math.sin(PARAMS.omega0 * TS * k)
        u = np.array([i_ref + probe.amplitude * math.sin(2.0 * math.pi * probe.frequency * TS * k), 0.0, 0.0])
        a, b, c, d = realisations[int(k >= 250)]
        expected = float(c[0] @ x + d[0] @ u)
        x = a @ x + b @ u
        assert apply_step(controller, sensed(i_ref, 0.0, step=k), PARAMS.v_dc) == pytest.approx(expected, abs=1e-9), k
        assert (controller.notice() is not None) == (k == 250), k  # the node logs the change of realisation
        assert controller.weak_grid == (k >= 50), k
        assert controller.weak_variant == (k >= 250), k
    controller.reset()
    assert not controller.weak_grid and not controller.weak_variant and controller.estimator.l_th_h is None
