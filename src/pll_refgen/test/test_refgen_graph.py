"""The reference node over DDS beside the plant and the proportional test controller: one reference per
measurement, labelled step k + 1, locked to the grid."""

from __future__ import annotations

import math
from pathlib import Path

import pytest
from std_msgs.msg import Float64MultiArray

from gfvsi_bringup.graph_client import GraphClient, GraphError
from gfvsi_bringup.processes import Graph
from gfvsi_interfaces import schema as io
from gfvsi_interfaces import wire
from gfvsi_testing.waits import spin_until_collected
from inverter_plant import load_parameters
from pll_refgen import ReferenceGenerator, load_config

pytestmark = pytest.mark.graph

N_STEPS = 2000
F_GRID = 60.0  # Hz, the plant's default grid frequency
V_GRID = 240.0  # V RMS, the plant's default grid voltage


def test_refgen_answers_every_measurement_with_the_step_ahead_reference(tmp_path: Path) -> None:
    params = load_parameters()
    generator = ReferenceGenerator(params, load_config().reference)
    p_ref, q_ref = 10450.0, 3430.0  # 11 kVA at pf 0.95
    generator.set_power(p_ref, q_ref)
    with Graph(tmp_path, udp_only=True) as graph:
        graph.start("plant", "inverter_plant.plant_node", {"run_until_step": 0, "min_readers": 2})
        graph.start("controller", "gfvsi_testing.proportional_controller", {"i_ref_amplitude": 30.0})
        graph.start("refgen", "pll_refgen.refgen_node", {"min_readers": 1})

        with GraphClient(graph.domain_id) as client:
            references: list[io.Reference] = []
            subscription = client.node.create_subscription(
                Float64MultiArray, io.REFERENCE_TOPIC, lambda m: references.append(wire.REFERENCE.decode(m)),
                wire.STEP_QOS,
            )
            client.spin_until(lambda: client.held_at(0), 30.0, "the plant to hold at step 0", graph.first_death)
            # Volatile QoS: both ends of the reference path must be matched before the plant releases step 0.
            client.spin_until(
                lambda: subscription.get_publisher_count() >= 1
                and client.node.count_subscribers(io.MEASUREMENT_TOPIC) >= 2,
                30.0, "the reference node to match the measurement and reference topics", graph.first_death,
            )
            # 20 kW needs 118 A peak at 240 V, beyond 1.5 x 64.8 A.
            with pytest.raises(GraphError, match="beyond the limit"):
                client.set_parameters("pll_refgen", {"p_ref": 2e4})
            client.set_parameters("pll_refgen", {"p_ref": p_ref, "q_ref": q_ref})
            client.run_to(N_STEPS, 60.0, graph.first_death)
            spin_until_collected(client, lambda: len(references) >= N_STEPS, "a reference per measurement",
                                 graph.first_death, count=lambda: len(references))
            client.executor.spin_once(timeout_sec=0.2)  # anything beyond one per measurement would show up here
    assert not any(node.alive() for node in graph.processes)

    # Measurements 0..N-1 were published; the reference for step 0 does not exist.
    assert [r.step for r in references] == list(range(1, N_STEPS + 1))
    for step, t, i_ref, theta, v_rms, _freq in references:
        assert t == pytest.approx(step * params.ts, rel=1e-12)
        # i_ref is the accepted set-point's current at the published (predicted) phase; only rounding differs.
        assert i_ref == pytest.approx(generator.i_ref(theta, v_rms), abs=1e-9)
    locked = [r for r in references if r.t >= 5.0 / F_GRID]  # the PLL settles in ~3 cycles (pll.yaml)
    assert len(locked) > 300
    for _step, t, _i_ref, theta, v_rms, _freq in locked:
        # L_Th = 0: v_pcc is the grid emf sqrt(2) 240 sin(2 pi 60 t). 0.5 deg, not the lock test's 2 deg: a phase
        # one sample late (no step-ahead advance) is 360 * 60 Hz * 50 us = 1.08 deg off and must fail here.
        error = (theta - 2.0 * math.pi * F_GRID * t + math.pi) % (2.0 * math.pi) - math.pi
        assert abs(math.degrees(error)) < 0.5
        assert v_rms == pytest.approx(V_GRID, rel=0.01)
