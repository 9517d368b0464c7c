"""The physical limit: the least RMS tracking error reachable with the bridge's +-V_dc, checked against the plant.

The limit's model is the exact ZOH recursion of :mod:`gfvsi_tools.analysis.limit`; every check here goes through
the project's plant simulator (:class:`inverter_plant.simulator.InverterPlant`, the code the plant node runs), so a
misaligned command (one sample early or late) or a wrong sign shows as a mismatch.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.optimize

from gfvsi_bringup.scenario import resolve_scenario
from gfvsi_bringup.scenario_file import event_step, load_scenario_file
from gfvsi_interfaces.schema import PLANT_NODE
from gfvsi_tools.analysis.bag_reader import RunData
from gfvsi_tools.analysis.limit import SOLVERS, optimal_commands, segment_limit_pct, tracking_limit
from gfvsi_tools.analysis.pipeline import analyse_run
from gfvsi_tools.in_process import simulate_scenario
from inverter_plant import load_parameters
from inverter_plant.plant_node import apply_plant_parameter
from inverter_plant.simulator import InverterPlant

PARAMS = load_parameters()
L_TH = 5.3e-4


def simulate(commands: np.ndarray, l_th: float = L_TH) -> np.ndarray:
    """Grid current at samples 0..n-1 of the plant simulator from rest on a dead grid, ``commands[p]`` over period p."""
    plant = InverterPlant(PARAMS, l_th=l_th)
    plant.grid.set_scale(0.0)
    plant.set_trip_current(1e9)  # linear throughout: the protection would block the bridge
    out = np.empty(commands.size)
    for p, v in enumerate(commands):
        out[p] = plant.measure().i_inv
        plant.advance(float(v))
    return out


def test_a_reachable_reference_has_zero_limit() -> None:
    """A reference the simulator makes from a feasible command sequence is tracked exactly by the limit.

    The run applies half of those commands but the same first one (fixed before the segment); any shift of the
    limit's model by a sample would leave an error of the order of the run's own."""
    n = 400
    t = np.arange(n) * PARAMS.ts
    v_feasible = 300.0 * np.sin(PARAMS.omega0 * t) + 80.0 * np.sin(2 * math.pi * 900.0 * t) + 20.0
    v_run = 0.5 * v_feasible
    v_run[0] = v_feasible[0]
    i_ref, i_inv = simulate(v_feasible), simulate(v_run)
    start_rms = math.sqrt(float(np.mean((i_ref - i_inv) ** 2)))
    solution = optimal_commands(PARAMS, i_ref, i_inv, v_run, L_TH, 0.0)
    assert start_rms > 1.0  # amperes: the run itself is far off
    assert solution.rms_a < 1e-6 * start_rms
    # The optimum is the feasible sequence, except in the last periods: a command's first effect on the current is
    # ~Ts^3 / (6 L_f C_f L_T) per volt, and the sampled LCL's zero near -3.7 makes the commands' residual freedom grow
    # by that factor per period back from the end (measured: 0.03 V eight periods before it, 1e-3 V from twenty).
    assert np.max(np.abs(solution.v_applied[:-20] - v_feasible[:-20])) < 1e-3


def dense_response(n: int) -> np.ndarray:
    """Column p - 1: the grid current at samples 0..n-1 of a 1 V change over period p (p = 1..n-2), by the simulator."""
    base = simulate(np.zeros(n))
    columns = []
    for p in range(1, n - 1):
        pulse = np.zeros(n)
        pulse[p] = 1.0
        columns.append(simulate(pulse) - base)
    return np.column_stack(columns)


def test_the_limit_equals_an_exact_active_set_solution_of_the_simulators_response() -> None:
    """A small problem that saturates: the QP's optimum equals scipy's BVLS (exact active set) on the response matrix
    measured with the simulator, pulse by pulse.

    The matrix's condition number is ~1e19 (the last periods' commands barely reach the samples), so the optimal
    commands are not determined there, but the least error is: measured, BVLS, PIQP and Clarabel agree to 1e-10
    relative (Clarabel's duality gap), so 1e-6 holds with a wide margin and still fails on a shifted model."""
    n = 60
    matrix = dense_response(n)
    t = np.arange(n) * PARAMS.ts
    target = 40.0 * np.sin(PARAMS.omega0 * t + 1.0) + 30.0 * (t > 10 * PARAMS.ts)  # a 30 A jump: saturates
    v = 100.0 * np.sin(PARAMS.omega0 * t)
    lower, upper = -PARAMS.v_dc - v[1:-1], PARAMS.v_dc - v[1:-1]
    exact = scipy.optimize.lsq_linear(matrix, target, bounds=(lower, upper), method="bvls", tol=1e-14,
                                      max_iter=10_000)
    assert exact.status > 0  # converged (the default iteration limit stops it 3e-6 short on this matrix)
    exact_rms = math.sqrt(float(np.mean((target - matrix @ exact.x) ** 2)))
    assert np.sum(np.isclose(exact.x, lower) | np.isclose(exact.x, upper)) >= 3  # the box is active
    for solver in SOLVERS:
        limit = optimal_commands(PARAMS, target, np.zeros(n), v, L_TH, 0.0, solver=solver).rms_a
        assert limit == pytest.approx(exact_rms, rel=1e-6), solver


@pytest.fixture(scope="module")
def case3() -> tuple[RunData, object]:
    """CASE-3 with the default H-infinity controller, in process (the graph's bag to 1e-9 A, tested elsewhere)."""
    scenario = load_scenario_file(resolve_scenario("case3"))
    return simulate_scenario(scenario, ["hinf"]).data, scenario


def replay(run: RunData, scenario: object, start: int, commands: np.ndarray) -> np.ndarray:
    """Grid current of the plant simulator driven by the run's commands up to sample ``start``, then by ``commands``
    (one per period from ``start`` on), with the scenario's plant events: the samples ``start .. start + n - 1``."""
    plant = InverterPlant(PARAMS)
    plant.time_origin = scenario.warmup
    for parameter, value in scenario.initial.get(PLANT_NODE, {}).items():
        apply_plant_parameter(plant, parameter, value)
    events: dict[int, list[tuple[str, object]]] = {}
    for event in scenario.events:
        if event.node == PLANT_NODE:
            events.setdefault(event_step(event.t + scenario.warmup, PARAMS.ts), []).append((event.parameter,
                                                                                           event.value))
    out = np.empty(commands.size)
    for k in range(start + commands.size):
        for parameter, value in events.get(k, ()):
            apply_plant_parameter(plant, parameter, value)
        sample = plant.measure()
        if k < start:
            assert abs(sample.i_inv - run.i_inv[k]) <= 1e-9  # the replay is the run
            plant.advance(float(run.v_inv[k - 1]) if k else 0.0)
        else:
            out[k - start] = sample.i_inv
            plant.advance(float(commands[k - start]))
    return out


@pytest.mark.slow
def test_the_limits_commands_give_the_limit_on_the_plant_simulator(case3: tuple[RunData, object]) -> None:
    """Each CASE-3 segment: the optimal commands, applied to the simulator from the run's state at the segment's
    start, give the limit's error to 1e-6 relative, and the two QP solvers agree to 1e-6.

    1e-6: the limit is the error of its own command sequence propagated by the exact ZOH recursion; the simulator
    integrates the same linear model (the emf on its chord, which cancels in the difference), so the two differ by
    rounding accumulated over ~2 000 steps (~1e-12 relative), and the solvers' optima by their duality gap
    (1e-10). A command one sample early or late would change the error by percent."""
    run, scenario = case3
    analysis = analyse_run(run, scenario)
    checked = 0
    for segment in analysis.segments:
        plan = segment.plan
        if plan.warmup:
            continue
        index = np.flatnonzero((run.t >= plan.t_start - 0.5 * PARAMS.ts) & (run.t < plan.t_end - 0.5 * PARAMS.ts))
        i_ref, applied = run.i_ref[index], run.v_inv[index - 1]
        solutions = [optimal_commands(PARAMS, i_ref, run.i_inv[index], applied, plan.l_th_h, plan.r_th_ohm or 0.0,
                                      solver=solver) for solver in SOLVERS]
        best = solutions[0]
        for other in solutions[1:]:
            assert other.rms_a == pytest.approx(best.rms_a, rel=1e-6)
        assert best.v_applied[0] == applied[0]  # the first period's command was fixed before the segment
        assert np.all(np.abs(best.v_applied) <= PARAMS.v_dc)
        resimulated = replay(run, scenario, int(index[0]), best.v_applied)
        rms = math.sqrt(float(np.mean((i_ref - resimulated) ** 2)))
        assert rms == pytest.approx(best.rms_a, rel=1e-6)
        own = math.sqrt(float(np.mean((i_ref - run.i_inv[index]) ** 2)))
        assert 0.0 < best.rms_a < own
        pct = segment_limit_pct(PARAMS, run.t, run.i_ref, run.i_inv, run.v_inv, plan.t_start, plan.t_end,
                                plan.l_th_h, plan.r_th_ohm)
        assert pct == pytest.approx(100.0 * best.rms_a / PARAMS.i_rated_rms, rel=1e-12)
        checked += 1
    assert checked == 3


def test_bad_segments_are_refused() -> None:
    with pytest.raises(ValueError, match="same length"):
        tracking_limit(PARAMS, np.zeros(5), np.zeros(4), np.zeros(5), 0.0, 0.0)
    with pytest.raises(ValueError, match="non-finite"):
        tracking_limit(PARAMS, np.array([0.0, np.nan, 0.0]), np.zeros(3), np.zeros(3), 0.0, 0.0)
    with pytest.raises(ValueError, match="unknown QP solver"):
        optimal_commands(PARAMS, np.zeros(3), np.zeros(3), np.zeros(3), 0.0, 0.0, solver="bvls")
