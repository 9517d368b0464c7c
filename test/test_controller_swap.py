"""A run-time swap H-infinity -> PR at rated power over DDS: plant, pll_refgen and both controller nodes as real
processes; the swap is set while the plant holds at a gate, and the current transient after it is measured."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from gfvsi_bringup.graph_client import GraphClient
from gfvsi_bringup.nodes import NODES
from gfvsi_bringup.processes import Graph
from gfvsi_common import registry
from gfvsi_common.controller import Sensed, apply_step
from gfvsi_interfaces import schema as io
from gfvsi_testing.waits import spin_until_collected
from hinf_controller.design_file import default_design_path, load_design
from hinf_controller.runtime import StateSpaceController
from inverter_plant import load_parameters
from inverter_plant.simulator import InverterPlant
from pll_refgen import ReferenceGenerator, SogiPll, load_config
from pr_baseline import PRController, load_gains

pytestmark = pytest.mark.graph

PARAMS = load_parameters()
SWAP_STEP = 2000  # 0.1 s of H-infinity
END_STEP = 3000  # then 0.05 s of PR
TWO_CYCLES = 667  # steps in 2 cycles of 60 Hz (666.7)
P_REF, Q_REF = 10450.0, 3430.0  # 11 kVA at pf 0.95
HINF, PR = registry.preset("hinf"), registry.preset("pr")
HINF_ID, PR_ID = HINF.command_id, PR.command_id


def in_process(steps: int, swap_step: int | None) -> tuple[np.ndarray, np.ndarray]:
    """The graph's loop without ROS: H-infinity drives and PR tracks until ``swap_step``, then the reverse.

    Returns i_inv and v_inv per step.
    """
    plant = InverterPlant(PARAMS)
    config = load_config()
    pll = SogiPll.from_settings(config.pll, PARAMS.ts, PARAMS.f0, PARAMS.v_rms)
    generator = ReferenceGenerator(PARAMS, config.reference)
    generator.set_power(P_REF, Q_REF)
    hinf = StateSpaceController(load_design(default_design_path(), PARAMS.ts))
    pr = PRController(load_gains(), PARAMS.omega0, PARAMS.ts)
    i_inv, v_inv = np.zeros(steps), np.zeros(steps)
    i_ref, held = 0.0, 0.0
    for k in range(steps):
        m = plant.measure()
        i_inv[k] = m.i_inv
        sensed = Sensed.of(m, i_ref)
        active, tracking = (hinf, pr) if swap_step is None or k < swap_step else (pr, hinf)
        v_inv[k] = apply_step(active, sensed, PARAMS.v_dc)
        apply_step(tracking, sensed, PARAMS.v_dc, v_inv[k])
        theta, v_rms, freq = pll.step(m.v_pcc)
        i_ref = generator.i_ref_next(theta, v_rms, freq)
        plant.advance(held)
        held = v_inv[k]
    return i_inv, v_inv


@pytest.mark.parametrize("ahead", [False, True], ids=["at-the-gate", "set-ahead-for-a-step"])
def test_swap_from_hinf_to_pr_at_rated_power_is_bumpless(tmp_path: Path, ahead: bool) -> None:
    """``ahead``: the swap is set at an earlier gate for step SWAP_STEP (``active_from_step``) and the plant runs
    through it; else it is set by hand at the gate, without a step (the nodes switch once they have handled every
    measurement delivered). Both must land at SWAP_STEP."""
    with Graph(tmp_path, udp_only=True) as graph:
        # Every writer waits for its readers (volatile QoS): measurement -> refgen, both controllers, this client;
        # reference -> both controllers, client; command -> plant, both controllers, client.
        graph.start("plant", "inverter_plant.plant_node", {"run_until_step": 0, "min_readers": 4})
        graph.start("refgen", "pll_refgen.refgen_node", {"p_ref": P_REF, "q_ref": Q_REF, "min_readers": 3})
        for name, row, active in (("hinf", HINF, True), ("pr", PR, False)):
            spec = NODES[row.node]
            graph.start(name, spec.module, {"active": active, "min_readers": 4}, arguments=spec.arguments)

        with GraphClient(graph.domain_id, collect=True) as client:
            references, commands = client.references, client.commands
            client.spin_until(lambda: client.held_at(0), 30.0, "the plant to hold at step 0", graph.first_death)
            # Release the plant only once every endpoint is discovered: the active controller publishes its first
            # command only when its 4 readers have matched, so the wait for it stays far inside the plant's
            # start-up limit whatever discovery takes (0-3 s, more under load).
            client.spin_until(lambda: client.node.count_subscribers(io.COMMAND_TOPIC) >= 4
                              and client.node.count_subscribers(io.MEASUREMENT_TOPIC) >= 4
                              and client.node.count_subscribers(io.REFERENCE_TOPIC) >= 3, 30.0,
                              "every endpoint to be discovered", graph.first_death)
            client.run_to(SWAP_STEP // 2 if ahead else SWAP_STEP, 60.0, graph.first_death)
            # Set ahead, both nodes change roles exactly at that step (the runner sets it at the gate's own step,
            # so that nothing DDS still delivers of the steps before moves the swap); at the gate by hand, once
            # each has handled every measurement, whichever node is behind.
            at = {"active_from_step": SWAP_STEP} if ahead else {}
            client.set_parameters(HINF.node, {"active": False, **at})
            client.set_parameters(PR.node, {"active": True, **at})
            client.run_to(END_STEP, 60.0, graph.first_death)
            spin_until_collected(client, lambda: len(commands) >= END_STEP and len(client.measurements) >= END_STEP,
                                 "a command per measurement", graph.first_death)
            client.executor.spin_once(timeout_sec=0.2)  # a second command for any step would show up here

    # One command per step, from H-infinity before the gate and from PR after it. DDS keeps each writer's order,
    # not the order between two writers as a third reader receives them (a UDP sample lost on the way to this
    # client is resent at the writer's next heartbeat, after the other writer's newer ones): each controller's
    # commands in step order, and then, by step, exactly one per step.
    for controller in (HINF_ID, PR_ID):
        steps = [c.step for c in commands if c.controller == controller]
        assert steps == sorted(steps), f"controller {controller}'s commands out of their own order"
    commands = sorted(commands, key=lambda c: c.step)
    assert [c.step for c in commands] == list(range(END_STEP))
    assert [c.controller for c in commands] == [HINF_ID] * SWAP_STEP + [PR_ID] * (END_STEP - SWAP_STEP)
    i_inv = np.array([m.i_inv for m in client.measurements])
    i_ref = np.zeros(END_STEP)
    for r in references[: END_STEP - 1]:
        i_ref[r.step] = r.i_ref
    # Deterministic lockstep (float64 over DDS, the same arithmetic in the same order): bit-for-bit the loop in
    # process, so the tracking PR saw exactly the H-infinity commands up to the gate.
    expected_i_inv, expected_v_inv = in_process(END_STEP, SWAP_STEP)
    np.testing.assert_allclose(np.array([c.v_inv for c in commands]), expected_v_inv, rtol=0.0, atol=1e-9)
    np.testing.assert_allclose(i_inv, expected_i_inv, rtol=0.0, atol=1e-9)

    before = slice(SWAP_STEP - TWO_CYCLES, SWAP_STEP)
    after = slice(SWAP_STEP, SWAP_STEP + TWO_CYCLES)
    # Transient 1: i_inv against the steady waveform fitted (fundamental + offset) over the 2 cycles before the
    # swap; transient 2: against the same run without a swap. Both include PR removing the H-infinity design's
    # steady error (its current is ~4.3 A peak off the reference at rated power), so they are reported, and the
    # swap is judged on what it adds to the tracking error.
    t = np.arange(END_STEP) * PARAMS.ts
    basis = np.column_stack([np.sin(PARAMS.omega0 * t), np.cos(PARAMS.omega0 * t), np.ones(END_STEP)])
    fit, *_ = np.linalg.lstsq(basis[before], i_inv[before], rcond=None)
    against_fit = float(np.max(np.abs(i_inv[after] - basis[after] @ fit)))
    no_swap_i_inv, _ = in_process(END_STEP, None)
    against_no_swap = float(np.max(np.abs(i_inv[after] - no_swap_i_inv[after])))
    error_before = float(np.max(np.abs(i_ref[before] - i_inv[before])))
    error_after = float(np.max(np.abs(i_ref[after] - i_inv[after])))
    print(f"swap H-infinity -> PR at rated power: max |i_inv - fitted pre-swap waveform| {against_fit:.3f} A, "
          f"max |i_inv - no-swap run| {against_no_swap:.3f} A over 2 cycles; max |i_ref - i_inv| "
          f"{error_before:.3f} A before, {error_after:.3f} A after (rated peak {PARAMS.i_rated_peak:.1f} A)")
    # Issue 5's target, a transient below 5 % of the rated peak current, as added tracking error. A bump fails
    # it: an untracked PR taking over from zero states leaves 12.5 A (in process), 8 A more than before. The
    # deviation from the pre-swap waveform is bounded by the pre-existing error plus the same 5 %.
    assert error_after < error_before + 0.05 * PARAMS.i_rated_peak
    assert against_fit < error_before + 0.05 * PARAMS.i_rated_peak
