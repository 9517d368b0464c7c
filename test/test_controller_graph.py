"""Each controller node over DDS with the plant and pll_refgen as real processes: one command per measurement, in
order, the same numbers as the loop computed in process, and the current tracks."""

from __future__ import annotations

import math
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest

from gfvsi_bringup.graph_client import GraphClient
from gfvsi_bringup.nodes import NODES
from gfvsi_bringup.processes import Graph
from gfvsi_common import registry
from gfvsi_common.controller import Controller, Sensed, apply_step
from gfvsi_interfaces import schema as io
from gfvsi_testing.waits import spin_until_collected
from hinf_controller.design_file import default_design_path, load_design
from hinf_controller.runtime import StateSpaceController
from inverter_plant import load_parameters
from inverter_plant.simulator import InverterPlant
from pll_refgen import ReferenceGenerator, SogiPll, load_config
from pr_baseline import PRController, load_gains
from pr_baseline.gains import default_gains_path
from predictive_control.mpc import MpcController
from predictive_control.mpc import load_tuning as load_mpc

pytestmark = pytest.mark.graph

PARAMS = load_parameters()
N_STEPS = 2000  # 0.1 s
P_REF, Q_REF = 10450.0, 3430.0  # 11 kVA at pf 0.95


def hinf_law() -> Controller:
    return StateSpaceController(load_design(default_design_path(), PARAMS.ts))


def pr_law(preset: str = "pr") -> Controller:
    return PRController(load_gains(default_gains_path(preset)), PARAMS.omega0, PARAMS.ts, c_f=PARAMS.c_f)


# preset -> (its controller built by hand, the tracking bound in % of rated RMS below); pr_paper_il: the node hands
# the system's C_f to the correction, and the paper's recipe leaves 1.8 % in steady state (v_c is not v_pcc)
CONTROLLERS: dict[str, tuple[Callable[[], Controller], float]] = {
    "hinf": (hinf_law, 1.0),
    "pr": (pr_law, 1.0),
    "pr_paper_il": (lambda: pr_law("pr_paper_il"), 3.0),
    # a preset from a package outside gfvsi's tables (entry point only), and a QP per step in the lockstep
    "mpc": (lambda: MpcController(PARAMS, load_mpc()), 1.0),
}


def in_process(controller: Controller, steps: int) -> tuple[np.ndarray, ...]:
    """The same loop without ROS: plant, PLL + reference generator one step ahead, the controller.

    Returns i_inv, i_ref (0 at step 0) and v_inv per step.
    """
    plant = InverterPlant(PARAMS)
    config = load_config()
    pll = SogiPll.from_settings(config.pll, PARAMS.ts, PARAMS.f0, PARAMS.v_rms)
    generator = ReferenceGenerator(PARAMS, config.reference)
    generator.set_power(P_REF, Q_REF)
    i_inv, i_ref, v_inv = np.zeros(steps), np.zeros(steps), np.zeros(steps)
    reference_next, held = 0.0, 0.0
    for k in range(steps):
        sample = plant.measure()
        i_inv[k], i_ref[k] = sample.i_inv, reference_next
        v_inv[k] = apply_step(controller, Sensed.of(sample, i_ref[k]), PARAMS.v_dc)
        theta, v_rms, freq = pll.step(sample.v_pcc)
        reference_next = generator.i_ref_next(theta, v_rms, freq)
        plant.advance(held)
        held = v_inv[k]
    return i_inv, i_ref, v_inv


@pytest.mark.parametrize("name", sorted(CONTROLLERS))
def test_controller_node_closes_the_loop_over_dds(tmp_path: Path, name: str) -> None:
    law, bound_pct = CONTROLLERS[name]
    row = registry.preset(name)
    spec = NODES[row.node]  # the one controller node, under the preset's node name
    with Graph(tmp_path, udp_only=True) as graph:
        # Every writer waits for its readers (volatile QoS): measurement -> refgen, controller, this client;
        # reference -> controller, client; command -> plant, the controller itself, client.
        graph.start("plant", "inverter_plant.plant_node", {"run_until_step": 0, "min_readers": 3})
        graph.start("refgen", "pll_refgen.refgen_node", {"p_ref": P_REF, "q_ref": Q_REF, "min_readers": 2})
        graph.start(name, spec.module, {"min_readers": 3, "preset": name}, arguments=spec.arguments)
        with GraphClient(graph.domain_id, collect=True) as client:
            client.spin_until(lambda: client.held_at(0), 30.0, "the plant to hold at step 0", graph.first_death)
            # Release the plant only once every endpoint is discovered: the controller publishes its first command
            # only when its 3 readers have matched, so the wait for it stays far inside the plant's start-up limit
            # whatever discovery takes (0-3 s, more under load). A controller node's endpoints exist only once it
            # has built its controller, so matched means it can answer.
            client.spin_until(lambda: client.node.count_subscribers(io.COMMAND_TOPIC) >= 3
                              and client.node.count_subscribers(io.MEASUREMENT_TOPIC) >= 3
                              and client.node.count_subscribers(io.REFERENCE_TOPIC) >= 2, 30.0,
                              "every endpoint to be discovered", graph.first_death)
            client.run_to(N_STEPS, 60.0, graph.first_death)
            # The plant holds before step N having used command N - 2; command N - 1 answers measurement N - 1.
            spin_until_collected(client, lambda: len(client.commands) >= N_STEPS and len(client.references) >= N_STEPS,
                                 "a command and a reference per measurement", graph.first_death)
            client.executor.spin_once(timeout_sec=0.2)  # a command beyond one per measurement would show up here
            measurements, references, commands = client.measurements, client.references, client.commands

    assert [c.step for c in commands] == list(range(N_STEPS))  # one per measurement, in order
    assert all(c.t == pytest.approx(c.step * PARAMS.ts, rel=1e-12) and c.controller == row.command_id
               for c in commands)
    assert [m.step for m in measurements] == list(range(N_STEPS))

    i_inv = np.array([m.i_inv for m in measurements])
    i_ref = np.zeros(N_STEPS)
    for r in references[: N_STEPS - 1]:
        i_ref[r.step] = r.i_ref  # labelled k + 1 from measurement k; step 0 has none
    v_inv = np.array([c.v_inv for c in commands])
    # Lockstep is deterministic: DDS carries float64 exactly and every node does the in-process arithmetic in the
    # same order, so only a pairing mistake (a reference or command one step off) can make these differ.
    expected_i_inv, expected_i_ref, expected_v_inv = in_process(law(), N_STEPS)
    np.testing.assert_allclose(i_ref, expected_i_ref, rtol=0.0, atol=1e-9)
    np.testing.assert_allclose(v_inv, expected_v_inv, rtol=0.0, atol=1e-9)
    np.testing.assert_allclose(i_inv, expected_i_inv, rtol=0.0, atol=1e-9)

    # The loop tracks over the last 3 cycles (1000 steps, whole 60 Hz periods) within issue 5's 1 % of rated RMS
    # current (H-infinity ~0.8 %, PR ~0.7 % here, the start-up transient still decaying; mpc 0.002 %; pr_paper_il
    # 2.5 % within 3 %); an untracked or one-step-off loop gives tens of %.
    window = slice(-1000, None)
    error = 100.0 * math.sqrt(float(np.mean((i_ref[window] - i_inv[window]) ** 2))) / PARAMS.i_rated_rms
    print(f"{name} over DDS, L_Th = 0: tracking error RMS {error:.3f} % of rated RMS current")
    assert error < bound_pct
    assert np.max(np.abs(i_ref[window])) == pytest.approx(PARAMS.i_rated_peak, rel=0.01)
