"""The PR node over DDS with the plant and pll_refgen as real processes: one command per measurement, in order,
the same numbers as the loop computed in process, and the current tracks."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from std_msgs.msg import Float64MultiArray

from inverter_plant import interfaces as io
from inverter_plant import load_parameters
from inverter_plant.graph_client import GraphClient
from inverter_plant.processes import Graph
from inverter_plant.simulator import InverterPlant
from pll_refgen import ReferenceGenerator, SogiPll, load_config
from pr_baseline import PRController, load_gains

pytestmark = pytest.mark.graph

PARAMS = load_parameters()
N_STEPS = 2000  # 0.1 s
P_REF, Q_REF = 10450.0, 3430.0  # 11 kVA at pf 0.95
PR_ID = io.CONTROLLER_IDS["pr"]


def in_process(steps: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The same loop without ROS: plant, PLL + reference generator one step ahead, the PR controller.

    Returns i_inv, i_ref (0 at step 0) and v_inv per step.
    """
    plant = InverterPlant(PARAMS)
    config = load_config()
    pll = SogiPll.from_settings(config.pll, PARAMS.ts, PARAMS.f0, PARAMS.v_rms)
    generator = ReferenceGenerator(PARAMS, config.reference)
    generator.set_power(P_REF, Q_REF)
    controller = PRController(load_gains(), PARAMS.omega0, PARAMS.ts, PARAMS.v_dc)
    i_inv, i_ref, v_inv = np.zeros(steps), np.zeros(steps), np.zeros(steps)
    reference_next, held = 0.0, 0.0
    for k in range(steps):
        sample = plant.measure()
        i_inv[k], i_ref[k] = sample.i_inv, reference_next
        v_inv[k] = controller.step(i_ref[k], sample.i_inv, sample.v_pcc, sample.i_l)
        theta, v_rms, freq = pll.step(sample.v_pcc)
        reference_next = generator.i_ref_next(theta, v_rms, freq)
        plant.advance(held)
        held = v_inv[k]
    return i_inv, i_ref, v_inv


def test_pr_node_closes_the_loop_over_dds(tmp_path: Path) -> None:
    with Graph(tmp_path, udp_only=True) as graph:
        graph.start("plant", "inverter_plant.plant_node", {"run_until_step": 0, "min_readers": 3})
        graph.start("refgen", "pll_refgen.refgen_node", {"p_ref": P_REF, "q_ref": Q_REF, "min_readers": 2})
        graph.start("pr", "pr_baseline.pr_node", {"min_readers": 3})

        def died() -> str | None:
            dead = graph.dead()
            return f"{dead[0].name} died:\n{dead[0].log_tail()}" if dead else None

        with GraphClient(graph.domain_id, collect_measurements=True) as client:
            references: list[tuple[float, ...]] = []
            commands: list[tuple[float, ...]] = []
            client.node.create_subscription(
                Float64MultiArray, io.REFERENCE_TOPIC, lambda m: references.append(io.REFERENCE.decode(m)),
                io.STEP_QOS)
            client.node.create_subscription(
                Float64MultiArray, io.COMMAND_TOPIC, lambda m: commands.append(io.COMMAND.decode(m)), io.STEP_QOS)
            client.spin_until(lambda: client.held_at(0), 30.0, "the plant to hold at step 0", died)
            # Volatile QoS: every per-step path must be matched before step 0 is released (the client's own
            # readers by their matched writers). Measurement: refgen, controller, client; reference: controller,
            # client; command: plant, controller, client.
            node = client.node
            client.spin_until(
                lambda: node.count_subscribers(io.MEASUREMENT_TOPIC) >= 3
                and node.count_subscribers(io.REFERENCE_TOPIC) >= 2 and node.count_subscribers(io.COMMAND_TOPIC) >= 3
                and all(s.get_publisher_count() >= 1 for s in node.subscriptions),
                30.0, "every node to match the per-step topics", died,
            )
            client.set_parameters("inverter_plant", {"run_until_step": N_STEPS})
            client.spin_until(lambda: client.held_at(N_STEPS), 60.0, f"the plant to reach step {N_STEPS}", died)
            # The plant holds before step N having used command N - 2; command N - 1 answers measurement N - 1.
            client.spin_until(lambda: len(commands) >= N_STEPS and len(references) >= N_STEPS, 10.0,
                              "a command and a reference per measurement", died)
            client.executor.spin_once(timeout_sec=0.2)  # a command beyond one per measurement would show up here

    assert [int(c[0]) for c in commands] == list(range(N_STEPS))  # one per measurement, in order
    assert all(c[1] == pytest.approx(c[0] * PARAMS.ts, rel=1e-12) and c[3] == PR_ID for c in commands)
    assert [int(m[0]) for m in client.measurements] == list(range(N_STEPS))

    i_inv = np.array([m[2] for m in client.measurements])
    i_ref = np.zeros(N_STEPS)
    for r in references[: N_STEPS - 1]:
        i_ref[int(r[0])] = r[2]  # labelled k + 1 from measurement k; step 0 has none
    v_inv = np.array([c[2] for c in commands])
    # Lockstep is deterministic: DDS carries float64 exactly and every node does the in-process arithmetic in the
    # same order, so only a pairing mistake (a reference or command one step off) can make these differ.
    expected_i_inv, expected_i_ref, expected_v_inv = in_process(N_STEPS)
    np.testing.assert_allclose(i_ref, expected_i_ref, rtol=0.0, atol=1e-9)
    np.testing.assert_allclose(v_inv, expected_v_inv, rtol=0.0, atol=1e-9)
    np.testing.assert_allclose(i_inv, expected_i_inv, rtol=0.0, atol=1e-9)

    # The loop tracks: the last 3 cycles (1000 steps, an integer number of 60 Hz periods). 1 % of rated RMS
    # current is issue 5's bar; the resonator at w0 (260 Ohm peak against ~1 Ohm of filter impedance) and the
    # PCC feed-forward leave ~0.7 % after 0.1 s (the rest of the start-up transient still decaying).
    window = slice(-1000, None)
    error = 100.0 * math.sqrt(float(np.mean((i_ref[window] - i_inv[window]) ** 2))) / PARAMS.i_rated_rms
    print(f"PR over DDS, L_Th = 0: tracking error RMS {error:.3f} % of rated RMS current")
    assert error < 1.0
    assert np.max(np.abs(i_ref[window])) == pytest.approx(PARAMS.i_rated_peak, rel=0.01)
    assert np.max(np.abs(i_inv[-334:])) == pytest.approx(PARAMS.i_rated_peak, rel=0.05)  # the last cycle

