"""The bag recorder over DDS with real processes: nothing lost, bags that read after SIGTERM, SIGINT and a trip."""

from __future__ import annotations

import contextlib
import os
import signal
import struct
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path

import pytest
import rclpy
import yaml
from mcap.exceptions import McapError
from mcap.reader import make_reader
from mcap.records import Chunk
from mcap.stream_reader import StreamReader
from mcap_ros2.decoder import DecoderFactory
from rclpy.context import Context
from rclpy.parameter import Parameter
from rosbags.highlevel import AnyReader
from std_msgs.msg import Float64MultiArray

from gfvsi_bringup.graph_client import GraphClient
from gfvsi_bringup.processes import Graph, NodeProcess
from gfvsi_bringup.recorder import CHUNK_SPAN_S, TOPICS, BagRecorder
from gfvsi_bringup.recover import recover_bag
from gfvsi_interfaces import schema as io
from gfvsi_interfaces import wire
from inverter_plant import load_parameters

pytestmark = pytest.mark.graph

N_STEPS = 2000
TS = load_parameters().ts
TS_NS = 50_000  # Table I: f_sw = 20 kHz
# The bag's names of the graph topics (root namespace).
MEASUREMENT, COMMAND, REFERENCE = "/" + io.MEASUREMENT_TOPIC, "/" + io.COMMAND_TOPIC, "/" + io.REFERENCE_TOPIC
STATUS, TRIP = "/" + io.STATUS_TOPIC, "/" + io.TRIP_TOPIC


class RecorderWatch:
    """Follows ``recorder/status`` on a :class:`GraphClient`'s node."""

    def __init__(self, client: GraphClient) -> None:
        self.status: io.RecorderStatus | None = None
        client.node.create_subscription(Float64MultiArray, io.RECORDER_STATUS_TOPIC, self._on_status,
                                        wire.LATCHED_QOS)

    def _on_status(self, message: Float64MultiArray) -> None:
        self.status = wire.RECORDER_STATUS.decode(message)

    def __getitem__(self, field: str) -> float:
        return -1.0 if self.status is None else getattr(self.status, field)


def _start(graph: Graph, bag: Path, watchdog_s: float = 2.0,
           measurement_readers: int = 2) -> tuple[NodeProcess, NodeProcess, NodeProcess]:
    recorder = graph.start("recorder", "gfvsi_bringup.recorder", {"output": str(bag)})
    plant = graph.start("plant", "inverter_plant.plant_node",
                        {"run_until_step": 0, "watchdog_timeout": watchdog_s, "min_readers": measurement_readers})
    controller = graph.start("controller", "gfvsi_testing.proportional_controller",
                             {"i_ref_amplitude": 30.0, "min_readers": 2})
    return recorder, plant, controller


def _wait_matched(client: GraphClient, watch: RecorderWatch, died: Callable[[], str | None]) -> None:
    client.spin_until(lambda: client.held_at(0), 30.0, "the plant to hold at step 0", died)
    client.spin_until(
        lambda: watch["measurement_publishers"] >= 1 and watch["command_publishers"] >= 1, 30.0,
        "the recorder to match the measurement and command publishers", died,
    )


def _read(bag: Path) -> dict[str, list]:
    """Every message of the bag, deserialised with the definitions stored in it, per topic in bag order."""
    with AnyReader([bag]) as reader:
        messages: dict[str, list] = {connection.topic: [] for connection in reader.connections}
        for connection, _stamp, raw in reader.messages():
            messages[connection.topic].append(reader.deserialize(raw, connection.msgtype))
        assert {c.topic: c.msgcount for c in reader.connections} == {k: len(v) for k, v in messages.items()}
    return messages


def _decode(record: type, message: object) -> tuple[float, ...]:
    """A rosbags Float64MultiArray as the schema record its label names."""
    label = message.layout.dim[0].label  # type: ignore[attr-defined]
    assert label == ",".join(record._fields)  # type: ignore[attr-defined]
    return record._make(float(v) for v in message.data)  # type: ignore[attr-defined]


@dataclass
class Recording:
    """A plant, a proportional controller and a recorder, matched and held at step 0 (see :func:`_recording`)."""

    graph: Graph
    client: GraphClient
    watch: RecorderWatch
    recorder: NodeProcess
    plant: NodeProcess
    controller: NodeProcess

    def died(self) -> str | None:
        return self.graph.first_death()


@contextlib.contextmanager
def _recording(tmp_path: Path, bag: Path, watchdog_s: float = 2.0, measurement_readers: int = 2) -> Iterator[Recording]:
    # UDP only, as in the plant's graph test: a killed process would leave Fast DDS shared-memory files behind.
    with Graph(tmp_path / "logs", udp_only=True) as graph:
        recorder, plant, controller = _start(graph, bag, watchdog_s, measurement_readers)
        with GraphClient(graph.domain_id) as client:
            watch = RecorderWatch(client)
            _wait_matched(client, watch, graph.first_death)
            yield Recording(graph, client, watch, recorder, plant, controller)


def _steps(bag: Path) -> list[int]:
    """The steps of the measurements in a bag, in bag order."""
    return [int(_decode(io.Measurement, m).step) for m in _read(bag)[MEASUREMENT]]


def test_bag_holds_every_step_once_in_order_and_reads_after_sigterm(tmp_path: Path) -> None:
    bag = tmp_path / "run" / "bag"
    with _recording(tmp_path, bag) as run:
        client, watch = run.client, run.watch
        client.set_parameters("inverter_plant", {"run_until_step": N_STEPS})
        client.spin_until(lambda: client.held_at(N_STEPS), 60.0, f"the plant to reach step {N_STEPS}", run.died)
        client.spin_until(
            lambda: watch["measurement"] == N_STEPS and watch["command"] == N_STEPS, 10.0,
            f"the recorder to count {N_STEPS} measurements and commands", run.died,
        )
        assert watch["step"] == N_STEPS - 1
        os.killpg(run.recorder.process.pid, signal.SIGTERM)
        assert run.recorder.process.wait(10.0) == 0
    assert (bag / "metadata.yaml").is_file()

    messages = _read(bag)
    assert set(messages) == {"/" + topic.name.lstrip("/") for topic in TOPICS}
    measurements = [_decode(io.Measurement, m) for m in messages[MEASUREMENT]]
    commands = [_decode(io.Command, m) for m in messages[COMMAND]]
    # Exactly one of each per step, in step order: reliable keep-all lost nothing, and the bag keeps arrival order.
    assert [int(m.step) for m in measurements] == list(range(N_STEPS))
    assert [int(c.step) for c in commands] == list(range(N_STEPS))
    assert not any(m.tripped for m in measurements)
    assert messages[REFERENCE] == []  # no pll_refgen in this graph
    assert messages[TRIP] == []
    statuses = [_decode(io.Status, s) for s in messages[STATUS]]
    assert statuses and all(0 <= s.step <= N_STEPS for s in statuses)
    # /clock comes every 20 steps (1 ms) and at each hold; the hold at 0 and steps 20..N-20 precede the last
    # measurement, so at least N / 20 of them are in the bag whatever the race with SIGTERM.
    assert len(messages["/clock"]) >= N_STEPS // 20
    assert any("running" in log.msg for log in messages["/rosout"])



def test_a_bag_moved_while_it_is_recorded_gets_its_metadata_and_the_bag_put_in_its_place_keeps_its_own(
        tmp_path: Path) -> None:
    # A second run's recovery moved a live bag away and put a partial copy in its place; the recorder then wrote
    # its metadata.yaml (all its messages) beside the partial copy.
    bag = tmp_path / "run" / "bag"
    with _recording(tmp_path, bag) as run:
        client, watch = run.client, run.watch
        client.set_parameters("inverter_plant", {"run_until_step": N_STEPS})
        client.spin_until(lambda: watch["measurement"] == N_STEPS, 60.0, f"{N_STEPS} measurements", run.died)
        bag.rename(tmp_path / "run" / "moved")
        bag.mkdir()
        (bag / "metadata.yaml").write_text("another bag's\n")
        os.killpg(run.recorder.process.pid, signal.SIGTERM)
        assert run.recorder.process.wait(10.0) == 0
    assert (bag / "metadata.yaml").read_text() == "another bag's\n"
    assert _steps(tmp_path / "run" / "moved") == list(range(N_STEPS))  # _read checks metadata against the file
    assert f"{bag} was moved to {tmp_path / 'run' / 'moved'}" in run.recorder.log_path.read_text()

def test_bag_reads_after_a_watchdog_trip_and_sigint(tmp_path: Path) -> None:
    bag = tmp_path / "run" / "bag"
    with _recording(tmp_path, bag, watchdog_s=1.0) as run:
        client, watch = run.client, run.watch
        client.set_parameters("inverter_plant", {"run_until_step": 1_000_000})
        client.spin_until(lambda: watch["measurement"] >= 500, 30.0, "500 recorded measurements", run.died)
        # The controller ends (SIGTERM: its participant leaves DDS at once; after a SIGKILL the plant sees it go
        # only when its 20 s lease runs out, as test_plant_graph checks) and the plant's watchdog trips.
        os.killpg(run.controller.process.pid, signal.SIGTERM)
        run.controller.process.wait(10.0)
        client.spin_until(lambda: client.status is not None and client.status.tripped == 1.0, 15.0, "the trip")
        assert client.status is not None
        stopped_at = client.status.step
        # The plant publishes the sample of the step it stopped at, with tripped = 1, after the trip reason.
        client.spin_until(
            lambda: watch["step"] == stopped_at and watch["trip_reason"] >= 1, 10.0,
            "the recorder to hold the trip reason and the tripped sample",
        )
        assert run.plant.alive()
        os.killpg(run.recorder.process.pid, signal.SIGINT)
        assert run.recorder.process.wait(10.0) == 0

    messages = _read(bag)
    [reason] = messages[TRIP]
    assert "watchdog: no voltage command for step" in reason.data
    measurements = [_decode(io.Measurement, m) for m in messages[MEASUREMENT]]
    assert [int(m.step) for m in measurements] == list(range(stopped_at + 1))
    tripped = [m.tripped for m in measurements]
    assert tripped[-1] == 1.0 and not any(tripped[:-1])
    assert any("watchdog" in log.msg for log in messages["/rosout"])


@pytest.mark.parametrize(("output", "problem"), [("", "is required"), (".", "exists already")])
def test_bad_output_is_refused_before_anything_is_written(tmp_path: Path, output: str, problem: str) -> None:
    context = Context()
    rclpy.init(context=context)
    try:
        path = str(tmp_path) if output == "." else output
        with pytest.raises(ValueError, match=problem):
            BagRecorder(context=context, parameter_overrides=[Parameter("output", value=path)])
    finally:
        rclpy.try_shutdown(context=context)
    assert list(tmp_path.iterdir()) == []


def test_a_sigkilled_recorder_loses_at_most_the_open_chunk_and_recover_bag_rebuilds_the_rest(tmp_path: Path) -> None:
    bag = tmp_path / "run" / "bag"
    with _recording(tmp_path, bag) as run:
        # Held at a gate, the recorder is idle and seals its chunk; it reports only what its sealed chunks hold, so
        # the kill may come the moment the count is seen (it once raced the seal, and a composed run lost its bag).
        run.client.run_to(N_STEPS, 60.0, run.died)
        run.client.spin_until(lambda: run.watch["measurement"] == N_STEPS, 10.0, "every measurement recorded",
                              run.died)
        os.killpg(run.recorder.process.pid, signal.SIGKILL)
        run.recorder.process.wait(10.0)
    assert not (bag / "metadata.yaml").exists()
    result = recover_bag(bag)
    assert result.damaged == bag.with_name("bag.damaged") and result.damaged.is_dir()
    assert _steps(bag) == list(range(N_STEPS))


def _sealed_chunk_spans_s(mcap_file: Path) -> list[float]:
    """The simulated time (s) each complete chunk of an MCAP file spans, first to last message."""
    spans = []
    with mcap_file.open("rb") as stream:
        with contextlib.suppress(McapError, EOFError, struct.error):  # the chunk the kill cut short ends the list
            for record in StreamReader(stream, emit_chunks=True).records:
                if isinstance(record, Chunk):
                    spans.append((record.message_end_time - record.message_start_time) * 1e-9)
    return spans


def test_a_recorder_killed_while_the_plant_runs_keeps_every_step_but_the_last_quarter_second(tmp_path: Path) -> None:
    bag = tmp_path / "run" / "bag"
    with _recording(tmp_path, bag) as run:
        run.client.set_parameters("inverter_plant", {"run_until_step": 1_000_000})
        target = 3 * round(CHUNK_SPAN_S / TS)  # three chunk spans: at least two sealed by time
        run.client.spin_until(lambda: run.watch["measurement"] >= target, 120.0, f"{target} recorded measurements",
                              run.died)
        seen = int(run.watch["measurement"])  # reported: in its sealed chunks
        os.killpg(run.recorder.process.pid, signal.SIGKILL)
        run.recorder.process.wait(10.0)
    recover_bag(bag)
    steps = _steps(bag)
    assert steps == list(range(len(steps)))  # a gap-free prefix of the run
    print(f"recorder killed having reported {seen} measurements sealed; recovered {len(steps)}")
    # Nothing it reported is lost; what came after was sealed since or is in the open chunk, lost. No chunk spans
    # 0.25 s of simulated time (CHUNK_SPAN_S + one check interval; stamps are simulated time), so neither does that.
    assert len(steps) >= seen
    [damaged] = bag.with_name("bag.damaged").glob("*.mcap")
    spans_s = _sealed_chunk_spans_s(damaged)
    assert len(spans_s) >= 2 and max(spans_s) < 0.25, spans_s


def test_a_changed_topics_list_is_refused(tmp_path: Path) -> None:
    """'topics' reports what is recorded; a params file that sets another list would otherwise be ignored."""
    context = Context()
    rclpy.init(context=context)
    try:
        with pytest.raises(ValueError, match="only reports what is recorded"):
            BagRecorder(context=context, parameter_overrides=[Parameter("output", value=str(tmp_path / "bag")),
                                                              Parameter("topics", value=["/chatter"])])
    finally:
        rclpy.try_shutdown(context=context)
    assert list(tmp_path.iterdir()) == []


def _mcap_messages(bag: Path) -> dict[str, list[tuple[int, object]]]:
    """(log time in ns, decoded message) per topic, read by the ``mcap`` reader with ``mcap-ros2-support`` decoding
    (the schemas stored in the file, not rosbags' or rclpy's), in the file's log-time order."""
    [path] = bag.glob("*.mcap")
    out: dict[str, list[tuple[int, object]]] = {}
    with path.open("rb") as stream:
        reader = make_reader(stream, decoder_factories=[DecoderFactory()])
        for _schema, channel, message, decoded in reader.iter_decoded_messages(log_time_order=True):
            out.setdefault(channel.topic, []).append((message.log_time, decoded))
    return out


def test_every_message_is_stamped_with_the_simulated_time_of_its_step_and_reads_with_mcap_ros2(tmp_path: Path) -> None:
    assert round(TS * 1e9) == TS_NS
    bag = tmp_path / "run" / "bag"
    # The plant waits for pll_refgen's reader too (volatile topic: a reader matched late misses the first steps).
    with _recording(tmp_path, bag, watchdog_s=1.0, measurement_readers=3) as run:
        refgen = run.graph.start("refgen", "pll_refgen.refgen_node", {"p_ref": 5000.0})
        run.client.spin_until(lambda: run.watch["reference_publishers"] >= 1, 30.0, "the recorder to match pll_refgen",
                              run.died)
        run.client.run_to(N_STEPS, 60.0, run.died)
        # A trip as well, so the trip reason (a message without a step) is in the bag: the controller ends (SIGTERM,
        # so the plant sees it go at once rather than after its 20 s DDS lease).
        os.killpg(run.controller.process.pid, signal.SIGTERM)
        run.controller.process.wait(10.0)
        run.client.set_parameters("inverter_plant", {"run_until_step": N_STEPS + 100})
        run.client.spin_until(lambda: run.watch["trip_reason"] >= 1, 15.0, "the trip reason recorded")
        os.killpg(refgen.process.pid, signal.SIGTERM)
        os.killpg(run.recorder.process.pid, signal.SIGTERM)
        assert run.recorder.process.wait(10.0) == 0

    messages = _mcap_messages(bag)
    assert {topic: len(items) for topic, items in messages.items()} == \
        {topic: len(items) for topic, items in _read(bag).items() if items}
    # Each labelled array: step first; its bag time is step x Ts from step 0, exactly (integer ns).
    for topic in (MEASUREMENT, REFERENCE, COMMAND, STATUS):
        stamps = [(stamp, round(message.data[0])) for stamp, message in messages[topic]]
        assert stamps and all(stamp == step * TS_NS for stamp, step in stamps), topic
    steps = [round(message.data[0]) for _stamp, message in messages[MEASUREMENT]]
    assert steps[:N_STEPS] == list(range(N_STEPS))
    # The clock is stamped with its own time, which counts from step 0 too (a whole step; every 20 steps and at holds).
    clock = [(stamp, m.clock.sec * 1_000_000_000 + m.clock.nanosec) for stamp, m in messages["/clock"]]
    assert len(clock) >= N_STEPS // 20 and all(stamp == value and value % TS_NS == 0 for stamp, value in clock)
    # Messages without a step come at the simulated time the graph had reached: within the run, not wall clock.
    last_ns = steps[-1] * TS_NS
    for topic in (TRIP, "/rosout"):
        assert messages[topic] and all(0 <= stamp <= last_ns + TS_NS for stamp, _ in messages[topic]), topic
    # metadata.yaml: rosbag2 Jazzy's version 9, its times those of the messages.
    info = yaml.safe_load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    every = [stamp for items in messages.values() for stamp, _ in items]
    assert info["version"] == 9 and info["storage_identifier"] == "mcap"
    assert all(t["topic_metadata"]["type_description_hash"].startswith("RIHS01_")  # new in version 9
               for t in info["topics_with_message_count"])
    assert info["starting_time"]["nanoseconds_since_epoch"] == min(every) == 0
    assert info["duration"]["nanoseconds"] == max(every) - min(every)
    assert info["message_count"] == len(every)
