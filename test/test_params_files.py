"""The params file each package ships for its node (``config/<node>.params.yaml``, standard ``ros__parameters``):
rclpy reads it, it names every parameter of the node at its default, and the node started as a real process with
``--ros-args --params-file`` takes it, and takes a changed copy too; in a namespace, its services move with it."""

from __future__ import annotations

import contextlib
import re
import subprocess
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest
import rclpy
import yaml
from rclpy.context import Context
from rclpy.node import Node
from rclpy.parameter import Parameter, parameter_dict_from_yaml_file
from std_srvs.srv import Trigger

from gfvsi_bringup.graph_client import GraphClient
from gfvsi_bringup.nodes import NODES, NodeSpec
from gfvsi_bringup.processes import Graph, claim_domain_id
from gfvsi_interfaces import schema as io
from hinf_controller.preset import NODE as HINF_NODE
from pr_baseline.preset import NODE as PR_NODE

NODE_CLASSES: dict[str, Callable[..., Node]] = {name: spec.load() for name, spec in NODES.items()}
ROS_OWN = {"use_sim_time", "start_type_description_service"}  # what rclpy declares on every node
# A commented-out entry: the parameter takes its default from a file the node reads (or only reports a value).
COMMENTED = re.compile(r" {4}# ([a-z0-9_]+): (.+)")
# One change per node for the copy: settable and read-only parameters, and an entry that was commented out.
CHANGES: dict[str, dict[str, Any]] = {
    io.PLANT_NODE: {"l_th": 1.0e-4, "run_until_step": 0, "time_origin": 0.01, "trip_current": 100.0},
    io.REFGEN_NODE: {"p_ref": 5000.0, "q_ref": -1000.0, "damping": 0.8},
    HINF_NODE: {"preset": "hinf_paper", "active": False},
    PR_NODE: {"preset": "pr_paper", "min_readers": 2},
    "deadbeat_controller": {"active": False},
    "mpc_controller": {"min_readers": 2},
    io.RECORDER_NODE: {},
}


def entries(spec: NodeSpec) -> tuple[dict[str, Any], dict[str, Any]]:
    """The parameters a node's params file sets, and those it shows commented out, each with its value."""
    text = spec.params_file.read_text()
    data = yaml.safe_load(text)
    assert list(data) == ["/**"], "one node per file, under any name and namespace"
    commented: dict[str, Any] = {}
    for line in text.splitlines():
        if match := COMMENTED.fullmatch(line):
            commented.update(yaml.safe_load(f"{match[1]}: {match[2]}"))
    return data["/**"]["ros__parameters"], commented


def write_params(path: Path, values: dict[str, Any]) -> Path:
    path.write_text(yaml.safe_dump({"/**": {"ros__parameters": values}}))
    return path


@pytest.mark.parametrize("name", sorted(NODES))
def test_rclpy_reads_the_shipped_file(name: str) -> None:
    spec = NODES[name]
    values, commented = entries(spec)
    package = spec.config_package or spec.package
    assert spec.params_file.parent.name == "config" and spec.params_file.parent.parent.name == package
    # The /** key is rclpy's wildcard: parameter_dict_from_yaml_file takes it when asked to.
    read = parameter_dict_from_yaml_file(str(spec.params_file), use_wildcard=True)
    assert {key: Parameter.from_parameter_msg(message).value for key, message in read.items()} == values
    assert not set(values) & set(commented)


def test_every_parameter_is_in_the_file_at_the_nodes_default(tmp_path: Path) -> None:
    """The files repeat the nodes' defaults for the reader; this keeps them equal, and complete."""
    with claim_domain_id() as lease:
        context = Context()
        rclpy.init(context=context, domain_id=lease.domain_id)
        try:
            for name, make in NODE_CLASSES.items():
                values, commented = entries(NODES[name])
                # The recorder has no default bag: the file leaves 'output' empty, which the node refuses.
                needed = {"output": str(tmp_path / "bag")} if name == io.RECORDER_NODE else {}
                node = make(context=context, parameter_overrides=[Parameter(k, value=v) for k, v in needed.items()])
                try:
                    names = set(node.list_parameters([], 0).names) - ROS_OWN
                    defaults = {p.name: p.value for p in node.get_parameters(sorted(names))}
                finally:
                    node.destroy_node()
                assert names == set(values) | set(commented), f"{name}: parameters missing from or unknown to its file"
                assert {**values, **commented, **needed} == defaults, name
        finally:
            rclpy.try_shutdown(context=context)


@pytest.mark.graph
def test_each_node_takes_its_params_file_and_a_changed_copy(tmp_path: Path) -> None:
    expected: dict[str, dict[str, Any]] = {}  # node's full name -> the values it must report
    with claim_domain_id() as lease, contextlib.ExitStack() as stack:
        graphs: list[Graph] = []

        def start(namespace: str, spec: NodeSpec, params_file: Path, parameters: dict[str, Any]) -> Graph:
            # A namespace per node: none finds the readers it waits for, so each holds, serving its parameters.
            graph = stack.enter_context(Graph(tmp_path / namespace.strip("/"), udp_only=True, namespace=namespace,
                                              domain=lease))
            graph.start(spec.name, spec.module, parameters, params_file=params_file, arguments=spec.arguments)
            graphs.append(graph)
            return graph

        for name, spec in NODES.items():
            values, commented = entries(spec)
            # The recorder's bag: a -p after the file overrides its /** entry.
            output = {"output": str(tmp_path / f"{name}_bag")} if name == io.RECORDER_NODE else {}
            start(f"/shipped_{name}", spec, spec.params_file, output)
            expected[f"/shipped_{name}/{name}"] = {**values, **commented, **output}
            changed = {**values, **CHANGES[name], "output": str(tmp_path / "changed_bag")} if output else \
                {**values, **CHANGES[name]}
            start(f"/changed_{name}", spec, write_params(tmp_path / f"{name}.params.yaml", changed), {})
            expected[f"/changed_{name}/{name}"] = {**values, **commented, **changed}
        # A value outside a declared range: the node refuses to start, naming it.
        plant = NODES[io.PLANT_NODE]
        bad = start("/bad", plant, write_params(tmp_path / "bad.params.yaml",
                                                {**entries(plant)[0], "grid_frequency": 2000.0}), {})

        def died() -> str | None:
            return next((death for graph in graphs if graph is not bad and (death := graph.first_death())), None)

        with GraphClient(lease.domain_id) as client:
            client.spin_until(lambda: {f"{ns}/{node}" if ns != "/" else f"/{node}" for node, ns in
                                       client.node.get_node_names_and_namespaces()} >= set(expected),
                              120.0, "every node to be discovered", died)
            for full_name, values in expected.items():
                reported = client.get_parameters(full_name)
                assert {key: reported[key] for key in values} == values, full_name
                assert set(reported) - set(values) == ROS_OWN, full_name
            # The plant's private service moved into its namespace with it.
            reset = client.node.create_client(Trigger, f"/shipped_{io.PLANT_NODE}/{io.PLANT_NODE}/reset_trip")
            client.spin_until(reset.service_is_ready, 30.0, "the plant's reset_trip service", died)
            answer = reset.call_async(Trigger.Request())
            client.spin_until(answer.done, 10.0, "reset_trip to answer", died)
            assert (answer.result().success, answer.result().message) == (True, "was not tripped")
        [process] = bad.processes
        assert process.process.wait(60.0) == 2
    assert "grid_frequency out of range" in process.log_path.read_text()


@pytest.mark.parametrize(("name", "bad"), [*((name, "invalid") for name in NODES), (io.PLANT_NODE, "missing"),
                                           ("composed", "missing"), ("composed", "invalid")])
def test_a_params_file_rcl_cannot_read_stops_the_node_in_one_line(tmp_path: Path, name: str, bad: str) -> None:
    # rclpy.init raised RCLError (and the recorder's and composed's argument parsing RCLInvalidROSArgsError)
    # past run_nodes: a traceback instead of the reason.
    file = tmp_path / "params.yaml"
    if bad == "invalid":
        file.write_text("a: [\n")
    module = (["gfvsi_bringup.composed", "--nodes", "pll_refgen"] if name == "composed" else
              [NODES[name].module, *NODES[name].arguments])
    done = subprocess.run([sys.executable, "-m", *module, "--ros-args", "--params-file", str(file)],
                          capture_output=True, text=True, timeout=60, check=False)
    mine = [line for line in done.stderr.splitlines() if not line.startswith("[ERROR] [")]  # rcl's own log line
    assert done.returncode == 2 and "Traceback" not in done.stderr, done.stderr
    assert len(mine) == 1 and mine[0].startswith(f"{name}: cannot start: ")
    assert str(file) in mine[0]
    assert ("Error opening YAML file" if bad == "missing" else "Error at line 1") in mine[0]
