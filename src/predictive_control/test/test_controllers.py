"""The deadbeat and MPC controllers: the step protocol, their LTI forms, the QP against a second solver."""

from __future__ import annotations

import math
from types import SimpleNamespace

import clarabel
import numpy as np
import pytest
import scipy.sparse

from inverter_plant import load_parameters
from predictive_control.deadbeat import DeadbeatController, deadbeat_law
from predictive_control.deadbeat import load_tuning as load_deadbeat
from predictive_control.mpc import MpcController, mpc_law
from predictive_control.mpc import load_tuning as load_mpc

PARAMS = load_parameters()
V_PEAK = math.sqrt(2.0) * PARAMS.v_rms


def _sensed(rng: np.random.Generator, k: int, scale: float = 1.0) -> SimpleNamespace:
    """Plausible sensed values at step k: sinusoids near the rating plus noise (A, V)."""
    phase = PARAMS.omega0 * k * PARAMS.ts
    i = scale * PARAMS.i_rated_peak
    return SimpleNamespace(i_ref=i * math.sin(phase), i_inv=i * math.sin(phase) + rng.normal(0.0, 0.5),
                           i_l=i * math.sin(phase) + rng.normal(0.0, 0.5), v_c=V_PEAK * math.sin(phase) + rng.normal(),
                           v_pcc=V_PEAK * math.sin(phase) + rng.normal())


def _controllers() -> list[DeadbeatController | MpcController]:
    return [DeadbeatController(PARAMS, load_deadbeat()), MpcController(PARAMS, load_mpc())]


@pytest.mark.parametrize("kind", [DeadbeatController, MpcController], ids=["deadbeat", "mpc"])
def test_compute_changes_nothing_and_update_commits_the_applied_command(kind) -> None:
    tuning = load_deadbeat() if kind is DeadbeatController else load_mpc()
    controller, forced, own = kind(PARAMS, tuning), kind(PARAMS, tuning), kind(PARAMS, tuning)
    rng = np.random.default_rng(1)
    for k in range(50):
        sensed = _sensed(rng, k)
        v = controller.compute(sensed)
        assert controller.compute(sensed) == v  # asking twice changes nothing
        applied = min(max(v, -PARAMS.v_dc), PARAMS.v_dc)  # no plant here: the bridge's limit keeps it bounded
        controller.update(applied)
        for twin in (forced, own):
            assert twin.compute(sensed) == v
        own.update(applied)
        forced.update(applied + (10.0 if k == 49 else 0.0))  # another controller's command at the last step
    after = _sensed(rng, 50)
    # the next command follows from the command applied, not the one computed: what makes a swap bumpless
    assert controller.compute(after) == own.compute(after) != forced.compute(after)
    with pytest.raises(RuntimeError, match="compute"):
        controller.update(0.0)
        controller.update(0.0)


@pytest.mark.parametrize(("make", "law"), [
    (lambda: DeadbeatController(PARAMS, load_deadbeat()), lambda: deadbeat_law(PARAMS, load_deadbeat())),
    (lambda: MpcController(PARAMS, load_mpc()), lambda: mpc_law(PARAMS, load_mpc())),
], ids=["deadbeat", "mpc"])
def test_the_lti_form_is_the_runtime_controller_while_no_limit_binds(make, law) -> None:
    # Two constructions of one law: the runtime's per-step arithmetic and the state-space matrices the loop
    # analysis uses, each closing the loop on its own plant simulator at half the rating (no limit binds). Both
    # loops are stable (the controller alone is not: its own delayed command feeds back with a gain > 1, so it
    # cannot be compared open loop), so rounding stays bounded: the matrices' entries reach ~1e3 V/A and the
    # signals ~300 V, and the commands must agree to 1e-9 of V_peak.
    from inverter_plant.simulator import InverterPlant

    controller, system = make(), law()
    a, b, c, d = (np.asarray(m, dtype=float) for m in (system.A, system.B, system.C, system.D))
    assert list(system.input_labels) == ["i_ref", "i_inv", "v_pcc", "i_l", "v_c"]
    plants = [InverterPlant(PARAMS, l_th=1e-3), InverterPlant(PARAMS, l_th=1e-3)]
    x, held, worst = np.zeros(a.shape[0]), [0.0, 0.0], 0.0
    for k in range(2000):
        i_ref = 0.5 * PARAMS.i_rated_peak * math.sin(PARAMS.omega0 * k * PARAMS.ts)
        sensed = [plant.measure() for plant in plants]
        s = SimpleNamespace(i_ref=i_ref, i_inv=sensed[0].i_inv, v_pcc=sensed[0].v_pcc, i_l=sensed[0].i_l,
                            v_c=sensed[0].v_c)
        v = controller.compute(s)
        controller.update(v)
        u = np.array([i_ref, sensed[1].i_inv, sensed[1].v_pcc, sensed[1].i_l, sensed[1].v_c])
        v_lti = float((c @ x + d @ u)[0])
        x = a @ x + b @ u
        assert abs(v) < PARAMS.v_dc
        worst = max(worst, abs(v - v_lti))
        for plant, command in zip(plants, held, strict=True):
            plant.advance(command)
        held = [v, v_lti]
    assert worst <= 1e-9 * V_PEAK
    i_ref_next = 0.5 * PARAMS.i_rated_peak * math.sin(PARAMS.omega0 * 2000 * PARAMS.ts)
    assert abs(plants[0].state[2] - i_ref_next) < 0.01 * PARAMS.i_rated_peak  # and it regulates
    if isinstance(controller, MpcController):
        assert controller.constrained_steps == 0


def test_a_constrained_mpc_step_is_the_optimum_clarabel_finds() -> None:
    # A reference step of 1.5 pu from rest needs more than V_dc: the bridge bounds bind, and DAQP (dual active set)
    # must agree with Clarabel (interior point) on the same QP. Both solve to ~1e-8 relative; 1e-5 of V_dc holds.
    controller = MpcController(PARAMS, load_mpc())
    rest = SimpleNamespace(i_ref=0.0, i_inv=0.0, i_l=0.0, v_c=0.0, v_pcc=0.0)
    controller.update(controller.compute(rest))
    step = SimpleNamespace(i_ref=1.5 * PARAMS.i_rated_peak, i_inv=0.0, i_l=0.0, v_c=0.0, v_pcc=0.0)
    v = controller.compute(step)
    assert controller.constrained_steps == 1
    error, w = controller.last_step
    qp = controller.step_problem(error, w)
    n = qp.hessian.shape[0]
    assert np.any(qp.unconstrained > qp.upper) or np.any(qp.unconstrained < qp.lower)
    # Clarabel's form: A x + s = b with s >= 0, i.e. x <= upper, -x <= -lower, rows x <= rows_upper, ...
    stacked = np.vstack([np.eye(n), -np.eye(n), qp.rows, -qp.rows])
    bound = np.concatenate([qp.upper, -qp.lower, qp.rows_upper, -qp.rows_lower])
    settings = clarabel.DefaultSettings()
    settings.verbose = False
    solver = clarabel.DefaultSolver(scipy.sparse.csc_matrix(np.triu(qp.hessian)), qp.linear,
                                    scipy.sparse.csc_matrix(stacked), bound, [clarabel.NonnegativeConeT(bound.size)],
                                    settings)
    result = solver.solve()
    assert str(result.status) == "Solved"
    assert abs(v - (float(controller.model.gamma @ w) + result.x[0])) < 1e-5 * PARAMS.v_dc
    assert abs(abs(v) - PARAMS.v_dc) < 1e-9 * PARAMS.v_dc  # the command sits on the bridge's limit


@pytest.mark.parametrize("law", [lambda: deadbeat_law(PARAMS, load_deadbeat()), lambda: mpc_law(PARAMS, load_mpc())],
                         ids=["deadbeat", "mpc"])
def test_the_shipped_tunings_are_stable_over_the_design_box(law) -> None:
    from inverter_plant.sampled_loop import pole_radius

    system = law()
    box = (load_deadbeat() if "deadbeat" in str(law) else load_mpc()).design_box
    assert box is not None
    for l_th in np.linspace(*box.l_th, 11):
        for r_th in box.r_th:
            assert pole_radius(PARAMS, system, float(l_th), float(r_th)) < 1.0
