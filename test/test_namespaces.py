"""Two scenario runs at once in ONE ROS domain, under ``/inv1`` and ``/inv2``: every name the graph uses is relative,
so each run's nodes, topics, clock, recorder status and parameter services stay in its namespace, and each bag holds
its own run only."""

from __future__ import annotations

from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np
import pytest
from rclpy.parameter import Parameter, parameter_dict_from_yaml_file
from rosbags.highlevel import AnyReader
from rosbags.typesys import Stores, get_typestore

from gfvsi_bringup.processes import claim_domain_id
from gfvsi_bringup.runner import RunResult, run_scenario
from gfvsi_bringup.scenario import ScenarioError, shipped_scenario
from gfvsi_interfaces import schema as io
from gfvsi_tools.analysis.bag_reader import read_run
from inverter_plant import load_parameters
from pll_refgen import load_config

PARAMS = load_parameters()
# Different set-points and lengths: a runner that saw the other run's recorder counts or set the other run's plant
# would stop at the wrong step or record the wrong number of messages.
RUNS = {"/inv1": (10450.0, 0.03), "/inv2": (5000.0, 0.02)}
SCENARIO = """duration_s: {duration}
controller: pr
initial:
  pll_refgen: {{p_ref: {p_ref}, q_ref: 0.0}}
events: []
"""
# Below this PLL amplitude estimate the reference generator divides by the floor instead (start-up).
V_FLOOR = load_config().reference.v_floor_pu * PARAMS.v_rms


def run(tmp_path: Path, namespace: str, domain: object) -> RunResult:
    p_ref, duration = RUNS[namespace]
    scenario = tmp_path / f"{namespace.strip('/')}.yaml"
    scenario.write_text(SCENARIO.format(duration=duration, p_ref=p_ref))
    return run_scenario(scenario, tmp_path / namespace.strip("/"), show=lambda _line: None, udp_only=True,
                        namespace=namespace, domain=domain)


@pytest.mark.graph
def test_two_runs_in_one_domain_under_two_namespaces_record_their_own_graphs(tmp_path: Path) -> None:
    with claim_domain_id() as domain, ThreadPoolExecutor(max_workers=len(RUNS)) as pool:
        futures = {namespace: pool.submit(run, tmp_path, namespace, domain) for namespace in RUNS}
        results = {namespace: future.result() for namespace, future in futures.items()}

    for namespace, result in results.items():
        p_ref, duration = RUNS[namespace]
        n_steps = round(duration / PARAMS.ts)
        assert result.steps == n_steps
        with AnyReader([result.bag], default_typestore=get_typestore(Stores.ROS2_JAZZY)) as reader:
            counts = {connection.topic: connection.msgcount for connection in reader.connections}
            loggers = {reader.deserialize(raw, connection.msgtype).name for connection, _, raw in
                       reader.messages(connections=[c for c in reader.connections if c.topic == "/rosout"])}
            messages = [reader.deserialize(raw, connection.msgtype) for connection, _, raw in reader.messages(
                connections=[c for c in reader.connections if c.topic == f"{namespace}/{io.REFERENCE_TOPIC}"])]
        assert {message.layout.dim[0].label for message in messages} == {",".join(io.Reference._fields)}
        references = np.array([message.data for message in messages])
        # Only this namespace's topics, the clock among them; /rosout is global, but holds this graph's lines only.
        assert set(counts) == {f"{namespace}/{topic}" for topic in (
            io.MEASUREMENT_TOPIC, io.REFERENCE_TOPIC, io.COMMAND_TOPIC, io.STATUS_TOPIC, io.TRIP_TOPIC, io.CLOCK_TOPIC)
        } | {"/rosout"}
        assert loggers and all(name.startswith(namespace.strip("/") + ".") for name in loggers), loggers
        # Exactly one measurement, reference and command per step (read_run refuses gaps and duplicates).
        data = read_run(result.bag)
        assert data.step.tolist() == list(range(n_steps))
        assert {counts[f"{namespace}/{topic}"] for topic in
                (io.MEASUREMENT_TOPIC, io.REFERENCE_TOPIC, io.COMMAND_TOPIC)} == {n_steps}
        assert data.controller == "pr" and not data.tripped.any()
        assert counts[f"{namespace}/{io.CLOCK_TOPIC}"] >= n_steps // 20  # every 20 steps, this graph's own

        # Its own set-point: with q_ref = 0 each reference is sqrt(2) P / v_rms sin(theta) of its own PLL fields
        # (the PLL is still settling over these 1-2 cycles, so its fields, not the nominal voltage, are the
        # yardstick). The node computes the same float64 expression, so they agree to rounding (~1e-12 A); the
        # other run's P would be off by tens of A.
        fields = {name: references[:, i] for i, name in enumerate(io.Reference._fields)}
        above = fields["v_rms"] > V_FLOOR
        assert above[-1], "the PLL estimate never left the start-up floor: nothing to compare"
        expected = np.sqrt(2.0) * p_ref / fields["v_rms"][above] * np.sin(fields["theta"][above])
        assert np.max(np.abs(fields["i_ref"][above] - expected)) < 1e-9

        # parameters.yaml addresses this namespace's nodes by their full names.
        file = str(result.out / "parameters.yaml")
        refgen = parameter_dict_from_yaml_file(file, target_nodes=[f"{namespace}/{io.REFGEN_NODE}"])
        assert Parameter.from_parameter_msg(refgen["p_ref"]).value == p_ref
        assert parameter_dict_from_yaml_file(file, target_nodes=[f"{namespace}/{io.PLANT_NODE}"])


@pytest.mark.parametrize("namespace", ["inv1", "/inv1/", "/inv-1"])
def test_an_invalid_namespace_is_refused_before_anything_starts(tmp_path: Path, namespace: str) -> None:
    with pytest.raises(ScenarioError, match="--namespace: Invalid namespace"):
        run_scenario(shipped_scenario("case1.yaml"), tmp_path / "run", namespace=namespace)
    assert not (tmp_path / "run").exists()
