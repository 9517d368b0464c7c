"""``run_scenario --composed``: every node in one process on one lockstep executor gives the very bag of one process
per node — the same bytes on every per-step topic, no step lost or reordered — and says in ``run.json`` how it ran;
a node that raises in a composed process is named, and the bag of the recorder beside it still reads."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from rosbags.highlevel import AnyReader

from gfvsi_bringup.processes import Graph
from gfvsi_bringup.runner import run_scenario
from gfvsi_bringup.scenario import shipped_scenario
from gfvsi_interfaces import schema as io
from gfvsi_interfaces import wire

pytestmark = pytest.mark.graph
STEP_TOPICS = (io.MEASUREMENT_TOPIC, io.REFERENCE_TOPIC, io.COMMAND_TOPIC)


def _messages(bag: Path) -> dict[str, list[bytes]]:
    """The raw CDR of every message on each per-step topic, in the order written."""
    with AnyReader([bag]) as reader:
        found: dict[str, list[bytes]] = {f"/{topic}": [] for topic in STEP_TOPICS}
        for connection, _stamp, data in reader.messages(
                connections=[c for c in reader.connections if c.topic in found]):
            found[connection.topic].append(bytes(data))
    return found


def test_composed_run_equals_the_separate_processes_byte_for_byte(tmp_path: Path) -> None:
    # case6: two controllers, a grid-impedance jump and a PR -> H-infinity swap at a gate, so the parameters, the
    # gates and the swap all act in both modes.
    scenario = shipped_scenario("case6_swap.yaml")
    separate = run_scenario(scenario, tmp_path / "separate", show=lambda _line: None)
    composed = run_scenario(scenario, tmp_path / "composed", show=lambda _line: None, composed=True)
    expected, got = _messages(separate.bag), _messages(composed.bag)
    for topic in expected:
        assert len(got[topic]) == len(expected[topic]) == separate.steps, topic
        assert got[topic] == expected[topic], f"{topic} differs between the composed and the separate run"
    # ... and no step lost or reordered: each topic's steps in the order written (the reference starts at step 1)
    for topic, layout, first in ((io.MEASUREMENT_TOPIC, wire.MEASUREMENT, 0), (io.REFERENCE_TOPIC, wire.REFERENCE, 1),
                                 (io.COMMAND_TOPIC, wire.COMMAND, 0)):
        assert [layout.step_of(data) for data in got[f"/{topic}"]] == list(range(first, first + separate.steps))
    assert sorted(p.name for p in (tmp_path / "composed" / "logs").glob("*.log")) == ["composed.log"]
    for result, flag in ((separate, False), (composed, True)):
        record = json.loads((result.out / "run.json").read_text())
        assert record["composed"] is flag and record["steps"] == result.steps == separate.steps
        assert record["controller"] == "pr+hinf" and record["bridge"] == "averaged"
        assert record["steps_per_s"] == pytest.approx(record["steps"] / record["sim_wall_s"], rel=1e-12)
        assert 0.0 < record["startup_s"] < record["wall_s"] and record["sim_wall_s"] < record["wall_s"]
        assert len(record["warnings"]) == 1 and "pr was designed for" in record["warnings"][0]


def test_a_raising_node_in_a_composed_process_is_named_and_the_bag_still_reads(tmp_path: Path) -> None:
    # Plant, recorder and a controller that raises at step 500, in one process: the process names the node, exits
    # with 1, and the recorder in the same process has closed its bag (metadata.yaml, readable) with every step
    # recorded before the fault.
    bag = tmp_path / "bag"
    with Graph(tmp_path / "logs", udp_only=True) as graph:
        process = graph.start("fault_graph", "gfvsi_testing.fault_graph",
                              {"output": str(bag), "min_readers": 2, "fail_at_step": 500})
        assert process.process.wait(120.0) == 1
    log = process.log_path.read_text()
    assert "fault_graph: node 'proportional_controller' raised RuntimeError: injected fault at step 500" in log
    assert (bag / "metadata.yaml").is_file()
    with AnyReader([bag]) as reader:
        [measurements] = [c for c in reader.connections if c.topic == f"/{io.MEASUREMENT_TOPIC}"]
        steps = [wire.MEASUREMENT.step_of(bytes(data)) for _, _, data in reader.messages(connections=[measurements])]
    assert steps == list(range(len(steps))) and len(steps) >= 500  # every step before the fault, once, in order
