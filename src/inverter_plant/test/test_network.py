"""The network plant against independent references: the one-unit plant, the N Z rule, a hand-written feeder, PWM.

Tolerances: the plants are exact discretisations of linear systems whose states are at most ~100 A and ~500 V; two
exact computations of one period (different matrix exponentials, sums in another order) agree to ~1e-13 relative,
and the runs below have 2 000 steps of a stable, damped system, so 1e-9 A leaves a margin of ~100x over the
rounding measured (a few 1e-12 A).
"""

from __future__ import annotations

import itertools

import numpy as np
import pytest
import scipy.linalg

from inverter_plant import load_parameters
from inverter_plant.bridge import unipolar_intervals
from inverter_plant.model import matrices
from inverter_plant.network import FeederLine, NetworkPlant, NetworkTripped, Unit, network_matrices, path_matrix
from inverter_plant.parameters import ParameterError
from inverter_plant.simulator import InverterPlant, van_loan

P = load_parameters()
STEPS = 2000
L_TH, R_TH = 1.15e-3, 0.02  # a feeder that is stiff for one unit


def _commands(steps: int, seed: int, scale: float = 1.0) -> np.ndarray:
    """Open-loop commands near the grid emf (in phase with it at t = 0) with noise: currents of tens of A, no trip."""
    rng = np.random.default_rng(seed)
    t = np.arange(steps) * P.ts
    peak = np.sqrt(2.0) * P.v_rms
    return (scale * peak * np.sin(P.omega0 * t + rng.uniform(-0.03, 0.03)) + rng.normal(0.0, 20.0, steps))


def _single(commands: np.ndarray, l_th: float, r_th: float, bridge: str) -> np.ndarray:
    plant = InverterPlant(P, l_th, r_th, bridge_model=bridge)
    out = []
    for v in commands:
        m = plant.measure()
        out.append((m.i_inv, m.v_pcc, m.i_l, m.v_c))
        plant.advance(float(v))
    return np.array(out)


def _network(plant: NetworkPlant, commands: np.ndarray) -> np.ndarray:
    """(steps, units, 4): i_inv, v_pcc, i_l, v_c of each unit at each sample."""
    out = []
    for row in commands:
        out.append([(m.i_inv, m.v_pcc, m.i_l, m.v_c) for m in plant.measure()])
        plant.advance(list(row))
    return np.array(out)


def test_one_unit_has_the_one_unit_models_matrices() -> None:
    a, b, c, d = network_matrices([Unit(P)], (), L_TH, R_TH)
    for ours, theirs in zip((a, b, c, d), matrices(P, L_TH, R_TH), strict=True):
        np.testing.assert_allclose(ours, theirs, rtol=1e-13, atol=1e-13)


@pytest.mark.parametrize("bridge", ["averaged", "switched"])
def test_one_unit_on_the_network_is_the_one_unit_plant(bridge: str) -> None:
    commands = _commands(STEPS, 1)
    single = _single(commands, L_TH, R_TH, bridge)
    network = _network(NetworkPlant([Unit(P)], (), L_TH, R_TH, bridge), commands[:, None])[:, 0]
    assert np.max(np.abs(network[:, [0, 2]] - single[:, [0, 2]])) <= 1e-9  # currents, A
    assert np.max(np.abs(network[:, [1, 3]] - single[:, [1, 3]])) <= 1e-7  # voltages, V (~500x the currents)


@pytest.mark.parametrize(("n", "bridge"), [(2, "averaged"), (4, "averaged"), (4, "switched")])
def test_n_identical_units_driven_alike_each_see_n_times_the_impedance(n: int, bridge: str) -> None:
    # Behind a line to their common bus and the Thevenin impedance: N (Z_Th + Z_line) for each.
    line = FeederLine(-1, 0.3e-3, 0.05)
    commands = _commands(STEPS, 2)
    fleet = _network(NetworkPlant([Unit(P, 0)] * n, [line], L_TH, R_TH, bridge), np.repeat(commands[:, None], n, 1))
    alone = _single(commands, n * (L_TH + line.l_h), n * (R_TH + line.r_ohm), bridge)
    for k in range(n):
        assert np.max(np.abs(fleet[:, k, [0, 2]] - alone[:, [0, 2]])) <= 1e-9
        assert np.max(np.abs(fleet[:, k, [1, 3]] - alone[:, [1, 3]])) <= 1e-7


def _hand_written_feeder() -> tuple[list[Unit], list[FeederLine], np.ndarray, np.ndarray]:
    """Two units at the end of a two-bus feeder and one at its first bus, written out by Kirchhoff's laws.

    Source -(Z_th)- bus A -(line 0)- bus 0 [unit 2] -(line 1)- bus 1 [units 0, 1]. Unit 1 has a larger C_f.
    States [i_l0, v_c0, i_g0, i_l1, v_c1, i_g1, i_l2, v_c2, i_g2]. The inductor currents: Z_th carries
    i_g0 + i_g1 + i_g2, line 0 carries i_g0 + i_g1 + i_g2, line 1 carries i_g0 + i_g1. KVL from each capacitor to
    the source gives one row of L di/dt per unit, which the loop below writes term by term.
    """
    other = P.model_copy(update={"c_f": 2 * P.c_f})
    units = [Unit(P, 1), Unit(other, 1), Unit(P, 0)]
    lines = [FeederLine(-1, 0.2e-3, 0.03), FeederLine(0, 0.4e-3, 0.08)]
    through = {"th": (0, 1, 2), "line0": (0, 1, 2), "line1": (0, 1)}  # the currents each inductor carries
    on_path = {0: ("th", "line0", "line1"), 1: ("th", "line0", "line1"), 2: ("th", "line0")}
    inductance = {"th": L_TH, "line0": 0.2e-3, "line1": 0.4e-3}
    resistance = {"th": R_TH, "line0": 0.03, "line1": 0.08}
    m, rr = np.zeros((3, 3)), np.zeros((3, 3))
    for k in range(3):
        m[k, k] += units[k].params.l_g
        rr[k, k] += units[k].params.r_g
        for name in on_path[k]:
            for j in through[name]:
                m[k, j] += inductance[name]
                rr[k, j] += resistance[name]
    return units, lines, m, rr


def test_a_feeder_of_units_driven_differently_matches_kirchhoff_written_out() -> None:
    units, lines, m, rr = _hand_written_feeder()
    a, b, _, _ = network_matrices(units, lines, L_TH, R_TH)
    # the grid-side rows of the hand-written model: M di/dt = v_c - R i - v_th
    m_inv = np.linalg.inv(m)
    g, c = [2, 5, 8], [1, 4, 7]
    np.testing.assert_allclose(a[np.ix_(g, c)], m_inv, rtol=1e-12)
    np.testing.assert_allclose(a[np.ix_(g, g)], -m_inv @ rr, rtol=1e-12)
    np.testing.assert_allclose(b[g, 3], -m_inv.sum(axis=1), rtol=1e-12)
    assert path_matrix(units, lines).tolist() == [[1, 1, 1], [1, 1, 1], [1, 1, 0]]


def test_a_feeder_simulated_period_by_period_equals_its_solution_at_fine_steps() -> None:
    # An independent integration: the same ODE over each period in 64 sub-steps of exact ZOH with the emf taken at
    # each sub-step's own chord (a finer piecewise-linear emf gives the same chord: it is linear over the period).
    units, lines, _, _ = _hand_written_feeder()
    a, b, c, d = network_matrices(units, lines, L_TH, R_TH)
    plant = NetworkPlant(units, lines, L_TH, R_TH)
    commands = np.column_stack([_commands(400, s, 0.9) for s in (3, 4, 5)])
    phi, g0, g1 = van_loan(a, b, P.ts / 64)
    x = np.zeros(9)
    for row in commands:
        got = np.array([[m.i_inv, m.v_pcc, m.i_l, m.v_c] for m in plant.measure()]).ravel()
        v_th = plant.grid.value()
        np.testing.assert_allclose(got, c @ x + d[:, 3] * v_th, atol=1e-7, rtol=0)  # no bridge feeds through
        v0, v1 = v_th, plant.grid.value(P.ts)
        held = np.clip(row, -P.v_dc, P.v_dc)
        for j in range(64):
            a0, a1 = v0 + (v1 - v0) * j / 64, v0 + (v1 - v0) * (j + 1) / 64
            x = phi @ x + g0 @ np.array([*held, a0]) + g1[:, 3] * (a1 - a0)
        plant.advance(list(row))
    assert np.max(np.abs(x - plant.state)) <= 1e-9


def test_switched_bridges_with_different_duties_match_their_pulses_integrated_interval_by_interval() -> None:
    # Each unit's five PWM intervals have their own edges: integrate the union of all edges piecewise exactly.
    units, lines, _, _ = _hand_written_feeder()
    a, b, _, _ = network_matrices(units, lines, L_TH, R_TH)
    plant = NetworkPlant(units, lines, L_TH, R_TH, bridge_model="switched")
    plant.state = np.linspace(-5.0, 5.0, 9)
    x = plant.state
    for row in np.column_stack([_commands(50, s, 0.8) for s in (6, 7, 8)]):
        v0, v1 = plant.grid.value(), plant.grid.value(P.ts)
        patterns = [unipolar_intervals(float(v), P.v_dc, P.ts) for v in row]
        edges = sorted({0.0, P.ts, *(float(e) for p in patterns for e in np.cumsum([d for d, _ in p]))})
        for start, end in itertools.pairwise(edges):
            if end - start <= 1e-15:
                continue
            middle = 0.5 * (start + end)
            levels = [next(v for (d0, v), e in zip(p, np.cumsum([d for d, _ in p]), strict=True) if middle < e)
                      for p in patterns]
            phi, g0, g1 = van_loan(a, b, end - start)
            a0, a1 = v0 + (v1 - v0) * start / P.ts, v0 + (v1 - v0) * end / P.ts
            x = phi @ x + g0 @ np.array([*levels, a0]) + g1[:, 3] * (a1 - a0)
        plant.advance(list(row))
        assert np.max(np.abs(x - plant.state)) <= 1e-9


def test_a_trip_stops_the_network_naming_the_unit() -> None:
    plant = NetworkPlant([Unit(P), Unit(P)], (), L_TH, R_TH)
    with pytest.raises(NetworkTripped, match=r"unit 1 .*> trip_current"):
        for _ in range(2000):
            plant.advance([0.0, P.v_dc])  # unit 1 pushes full voltage into a stiff grid
    with pytest.raises(NetworkTripped):
        plant.advance([0.0, 0.0])


@pytest.mark.parametrize(("units", "lines", "problem"), [
    ([], [], "at least one unit"),
    ([Unit(P, 2)], [FeederLine(-1, 1e-4, 0.0)], "bus 2 does not exist"),
    ([Unit(P)], [FeederLine(0, 1e-4, 0.0)], "parent bus 0 must be -1"),
    ([Unit(P)], [FeederLine(-1, -1e-4, 0.0)], "'l_h' must be a finite value >= 0"),
    ([Unit(P), Unit(P.model_copy(update={"f_sw": 10e3}))], [], "differs from unit 0's"),
])
def test_a_bad_feeder_is_refused_naming_the_problem(units: list[Unit], lines: list[FeederLine], problem: str) -> None:
    with pytest.raises(ParameterError, match=problem):
        network_matrices(units, lines)


def test_the_van_loan_reference_is_the_matrix_exponential() -> None:
    # The fine-step reference above rests on van_loan; checked here against scipy's expm of A alone (no input).
    units, lines, _, _ = _hand_written_feeder()
    a, b, _, _ = network_matrices(units, lines, L_TH, R_TH)
    np.testing.assert_allclose(van_loan(a, b, P.ts)[0], scipy.linalg.expm(a * P.ts), rtol=1e-12, atol=1e-14)


def test_a_unit_connecting_mid_run_joins_pre_charged_and_the_network_is_exact_across_it() -> None:
    # Before: units 0 and 2 on the hand-written feeder, unit 1 (at bus 1, beside unit 0) disconnected. It measures
    # its bus voltage, which is unit 0's (the same bus). After step 200 it joins with v_c at that voltage and no
    # current; the reference integrates the two topologies in fine sub-steps, switching at the same instant.
    units, lines, _, _ = _hand_written_feeder()
    plant = NetworkPlant(units, lines, L_TH, R_TH, connected=[True, False, True])
    before = network_matrices([units[0], units[2]], lines, L_TH, R_TH)
    after = network_matrices(units, lines, L_TH, R_TH)
    commands = np.column_stack([_commands(400, s, 0.95) for s in (9, 10, 11)])
    x = np.zeros(9)
    for k, row in enumerate(commands):
        if k == 200:
            plant.connect(1)
            m = plant.measure()
            assert m[1].v_c == pytest.approx(m[0].v_pcc, abs=1e-9) and m[1].i_inv == 0.0 and m[1].i_l == 0.0
            x[3:6] = (0.0, m[0].v_pcc, 0.0)
        samples = plant.measure()
        if k < 200:
            assert samples[1].i_inv == 0.0 and samples[1].v_pcc == pytest.approx(samples[0].v_pcc, abs=1e-9)
        rows = [0, 1, 2, 6, 7, 8] if k < 200 else list(range(9))
        a, b, _, _ = before if k < 200 else after
        on = [0, 2] if k < 200 else [0, 1, 2]
        phi, g0, g1 = van_loan(a, b, P.ts / 16)
        v0, v1 = plant.grid.value(), plant.grid.value(P.ts)
        held = np.clip(row[on], -P.v_dc, P.v_dc)
        sub = x[rows]
        for j in range(16):
            a0, a1 = v0 + (v1 - v0) * j / 16, v0 + (v1 - v0) * (j + 1) / 16
            sub = phi @ sub + g0 @ np.array([*held, a0]) + g1[:, -1] * (a1 - a0)
        x[rows] = sub
        plant.advance(list(row))
        assert np.max(np.abs(x - plant.state)) <= 1e-9
    assert np.max(np.abs(plant.state[[3, 5]])) > 1.0  # unit 1 carries current once connected


def test_a_unit_reads_through_its_sensors_as_the_one_unit_plant_does_and_each_unit_has_its_own_noise() -> None:
    from inverter_plant.parameters import default_parameters_path

    sensed = load_parameters(default_parameters_path().with_name("system_sensors_12bit.yaml"))
    assert NetworkPlant([Unit(sensed)]).sensors[0].active
    commands = _commands(300, 12)
    single, network = InverterPlant(sensed, L_TH, R_TH), NetworkPlant([Unit(sensed)] * 2, (), L_TH / 2, R_TH / 2)
    for v in commands:
        one, (first, second) = single.measure(), network.measure()
        # unit 0 has the file's seed: its readings are the one-unit plant's (two units on Z/2 are one on Z, each)
        assert abs(first.i_inv - one.i_inv) <= 1e-9 and abs(first.v_pcc - one.v_pcc) <= 1e-7
        single.advance(float(v))
        network.advance([float(v), float(v)])
    assert np.max(np.abs(network.true_i_inv() - single.state[2])) <= 1e-9  # identical units: identical currents
    assert first.i_inv != second.i_inv  # ... read through noise of their own
