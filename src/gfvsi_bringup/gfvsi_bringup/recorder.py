"""The bag recorder: every graph topic, raw, into an MCAP rosbag2 bag with the Jazzy message definitions.

``python -m gfvsi_bringup.recorder --ros-args -p output:=runs/x/bag`` (or ``record_bag``) records until SIGINT,
SIGTERM or an rclpy shutdown, then closes the bag (MCAP summary and ``metadata.yaml``) so it reads.

Messages are taken raw (CDR with its encapsulation header, exactly what a rosbag2 bag stores) on the lean path of
:class:`gfvsi_common.lockstep.LockstepExecutor`, so the recorder keeps up with thousands of messages per second; the
per-step topics use the reliable keep-all QoS of their publishers, so none is dropped. Each message is stamped with the
simulated time of its step, k Ts in ns from step 0 (:func:`bag_stamper`, the ``clock`` topic's origin), so tools
that plot by bag time show the simulation's time axis; the wall-clock receive time is not kept.

Topics are resolved in the recorder's namespace (``-r __ns:=/inv1`` records ``/inv1/inverter/...`` and the plant's
clock ``/inv1/clock``). ``/rosout`` is global, shared by every graph in the domain, so in a namespace only the lines
of the graph's own nodes are recorded (their logger names start with the namespace, dotted: ``inv1.``); in the root
namespace, every line. The recorder publishes its counts on ``recorder/status`` (latched,
:class:`gfvsi_interfaces.schema.RecorderStatus`) at least every
:data:`STATUS_PERIOD_S` while messages arrive and as soon as it is idle after a change (its timer ticks every
:data:`gfvsi_common.lockstep.IDLE_S`), so a runner can wait until
the bag holds exactly N messages of each per-step topic, and how many publishers each per-step topic has matched.
The counts are those of the sealed chunks (on disk, see below), never of messages held in memory only: what a runner
has seen reported survives a SIGKILL of the recorder the moment after.

Crash safety: the MCAP file is written in chunks, and the recorder seals the open chunk (writes it and flushes it to
the operating system) once it spans :data:`CHUNK_SPAN_S` of simulated time, and whenever no message has come for
50 ms (the runner's gates), besides rosbags' own 1 MiB limit. A SIGKILLed recorder cannot finalise its bag
(``metadata.yaml``, MCAP summary and footer are missing, so readers refuse it) but loses at most the open chunk:
:func:`gfvsi_bringup.recover.recover_bag` (``recover_bag``) rebuilds a readable bag from the sealed chunks.

``metadata.yaml`` is written at close into the directory the recorder created, through a descriptor held open on it:
it lists what the recorder wrote into that MCAP file, and lands beside it even if someone moved the directory
meanwhile (never into another bag put in its place).
"""

from __future__ import annotations

import argparse
import contextlib
import os
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal, cast

from rcl_interfaces.msg import Log, ParameterDescriptor, ParameterType
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rclpy.serialization import deserialize_message
from rclpy.subscription import Subscription
from rosbags.interfaces import Connection, Qos, QosDurability, QosHistory, QosLiveliness, QosReliability, QosTime
from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.rosbag2.storage_mcap import McapWriter
from rosbags.typesys import Stores, get_typestore
from rosgraph_msgs.msg import Clock
from std_msgs.msg import Float64MultiArray, String

from gfvsi_common.lockstep import IDLE_S, fast_subscriptions, non_ros_args, run_nodes
from gfvsi_interfaces import schema as io
from gfvsi_interfaces import wire
from inverter_plant import load_parameters

NODE_NAME = io.RECORDER_NODE
STATUS_PERIOD_S = 0.2
# Seal the open MCAP chunk once it spans this much simulated time (a SIGKILL loses at most 0.25 s of simulation);
# the span is checked every CHUNK_CHECK_STEPS measurements (5 ms at Ts = 50 us, 10 ms at 100 us), so a chunk
# never exceeds 0.25 s at either.
CHUNK_SPAN_S = 0.24
CHUNK_CHECK_STEPS = 100
BAG_VERSION: Literal[9] = 9  # rosbag2 metadata version of Jazzy

ROSOUT = "/rosout"  # global by rcl convention: every node of the domain logs there
# rcl's rosout publisher QoS (reliable, transient local, depth 1000): a late recorder still gets recent logs.
ROSOUT_QOS = QoSProfile(
    history=HistoryPolicy.KEEP_LAST, depth=1000, reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.TRANSIENT_LOCAL,
)


@dataclass(frozen=True)
class RecordedTopic:
    """One recorded topic: its name, message class, subscription QoS and its count's field in ``RecorderStatus``."""

    name: str
    message_type: type
    qos: QoSProfile
    field: str

    @property
    def type_name(self) -> str:
        """The ROS type name, e.g. ``std_msgs/msg/Float64MultiArray``."""
        return f"{self.message_type.__module__.split('.')[0]}/msg/{self.message_type.__name__}"


TOPICS = (
    RecordedTopic(io.MEASUREMENT_TOPIC, Float64MultiArray, wire.STEP_QOS, "measurement"),
    RecordedTopic(io.REFERENCE_TOPIC, Float64MultiArray, wire.STEP_QOS, "reference"),
    RecordedTopic(io.COMMAND_TOPIC, Float64MultiArray, wire.STEP_QOS, "command"),
    RecordedTopic(io.STATUS_TOPIC, Float64MultiArray, wire.LATCHED_QOS, "sim_status"),
    RecordedTopic(io.TRIP_TOPIC, String, wire.LATCHED_QOS, "trip_reason"),
    RecordedTopic(io.CLOCK_TOPIC, Clock, wire.CLOCK_QOS, "clock"),
    RecordedTopic(ROSOUT, Log, ROSOUT_QOS, "rosout"),
)
STEP_TOPICS = TOPICS[:3]

# The status record has a count per recorded topic and a publisher count per per-step topic, in this order.
assert io.RecorderStatus._fields == (
    "step", "t", *(topic.field for topic in TOPICS), *(f"{topic.field}_publishers" for topic in STEP_TOPICS)
), "gfvsi_interfaces.schema.RecorderStatus must follow recorder.TOPICS"


def _bag_qos(qos: QoSProfile) -> Qos:
    """Convert an rclpy QoS profile to the rosbags form (deadline, lifespan, lease: 0 = the rmw default, infinite)."""
    zero = QosTime(0, 0)
    return Qos(
        history=QosHistory[qos.history.name], depth=qos.depth, reliability=QosReliability[qos.reliability.name],
        durability=QosDurability[qos.durability.name], deadline=zero, lifespan=zero,
        liveliness=QosLiveliness.AUTOMATIC, liveliness_lease_duration=zero, avoid_ros_namespace_conventions=False,
    )


#: the labelled per-step and status topics: their layouts, which carry ``step`` first
_LAYOUTS: dict[str, wire.Layout[Any]] = {io.MEASUREMENT_TOPIC: wire.MEASUREMENT, io.REFERENCE_TOPIC: wire.REFERENCE,
                                         io.COMMAND_TOPIC: wire.COMMAND, io.STATUS_TOPIC: wire.STATUS}


def bag_stamper(topic: str, message_type: type, ts: float) -> Callable[[bytes, int], int]:
    """Return how a recorded message of ``topic`` is stamped in the bag: the simulated time of its step, ns from step 0.

    Chosen once per topic, so the per-step messages are stamped without a look-up of their topic each.

    Parameters
    ----------
    topic : str
        The topic as :data:`TOPICS` names it (relative).
    message_type : type
        The topic's message class.
    ts : float
        Control period Ts, s.

    Returns
    -------
    Callable[[bytes, int], int]
        ``stamp(data, latest_ns)`` of the CDR-serialised message ``data`` and the latest simulated time stamped so
        far (ns): a labelled ``Float64MultiArray`` (:mod:`gfvsi_interfaces.schema`): its step's
        ``sim_time_ns(step, ts)`` (read in place, :meth:`gfvsi_interfaces.wire.Layout.step_of`); a ``Clock``: its
        time (the plant counts it the same way); anything else (the trip reason, log lines, a message without a
        step): ``latest_ns``, the simulated time the graph had reached when it came.
    """
    layout = _LAYOUTS.get(topic)
    if layout is not None:
        step_of = layout.step_of

        def labelled(data: bytes, latest_ns: int) -> int:
            try:
                return io.sim_time_ns(step_of(data), ts)
            except io.LabelError:
                return latest_ns

        return labelled
    if message_type is Clock:
        return _clock_ns
    return lambda _data, latest_ns: latest_ns


def _clock_ns(data: bytes, _latest_ns: int) -> int:
    """Return the time a CDR-serialised ``Clock`` holds, ns (one every ``clock_period_steps``: rclpy decodes it)."""
    clock = deserialize_message(data, Clock).clock
    ns: int = clock.sec * 1_000_000_000 + clock.nanosec
    return ns


class BagRecorder(Node):
    """Records :data:`TOPICS` into the MCAP bag at parameter ``output`` (a directory that must not exist yet).

    Raises
    ------
    ValueError
        If ``output`` is empty or already exists.
    """

    def __init__(self, **kwargs: Any) -> None:
        super().__init__(NODE_NAME, **kwargs)
        string, strings = ParameterType.PARAMETER_STRING, ParameterType.PARAMETER_STRING_ARRAY
        output = self.declare_parameter(
            "output", "", ParameterDescriptor(type=string, read_only=True,
                                              description="bag directory to create (must not exist)")
        ).value
        recorded = [topic.name for topic in TOPICS]
        topics = self.declare_parameter(
            "topics", recorded,
            ParameterDescriptor(type=strings, read_only=True, description="the recorded topics (reports them only)"),
        ).value
        if list(topics) != recorded:
            raise ValueError(f"parameter 'topics' only reports what is recorded, {recorded}; it cannot be changed")
        system_file = self.declare_parameter(
            "system_file", "", ParameterDescriptor(
                type=string, read_only=True,
                description="system file of the inverter (its Ts stamps the bag); empty: the shipped one"),
        ).value
        if not output:
            raise ValueError("parameter 'output' is required: the bag directory to create, e.g. runs/x/bag")
        self._ts = load_parameters(system_file or None).ts
        self.output = Path(output)
        if self.output.exists():
            raise ValueError(f"output {self.output} exists already; give a new directory (bags are never overwritten)")
        self.counts = [0] * len(TOPICS)
        self._sealed_counts = [0] * len(TOPICS)  # what the sealed chunks hold: what the status reports
        self._sealed_measurement: bytes | None = None  # the last measurement in them
        self._chunk_start_t: float | None = None  # simulated time of the first measurement in the open chunk
        self._unchecked = 0  # measurements since the chunk span was last checked
        self._last_measurement: bytes | None = None
        self._latest_ns = 0  # simulated time of the latest step stamped, ns
        self._status_pub = self.create_publisher(Float64MultiArray, io.RECORDER_STATUS_TOPIC, wire.LATCHED_QOS)

        self.output.parent.mkdir(parents=True, exist_ok=True)
        typestore = get_typestore(Stores.ROS2_JAZZY)
        self._writer: Writer | None = Writer(self.output, version=BAG_VERSION, storage_plugin=StoragePlugin.MCAP)
        self._writer.open()
        self._dir_fd = os.open(self.output, os.O_RDONLY | os.O_DIRECTORY | os.O_CLOEXEC)
        self._dir_path = self.output.resolve()
        self._writer.metapath = Path(f"/proc/self/fd/{self._dir_fd}") / "metadata.yaml"  # rosbags writes it at close
        self._subscriptions_recorded: list[Subscription] = []
        for index, topic in enumerate(TOPICS):
            connection = self._writer.add_connection(
                self.resolve_topic_name(topic.name), topic.type_name, typestore=typestore,
                offered_qos_profiles=[_bag_qos(topic.qos)],
            )
            self._subscriptions_recorded.append(self.create_subscription(
                topic.message_type, topic.name, self._recorder_for(index, connection), topic.qos, raw=True
            ))
        fast_subscriptions(self, self._subscriptions_recorded)
        self._published_counts: list[int] = []
        self._counts_at_tick: list[int] = []
        self._last_status = -1.0
        self.create_timer(IDLE_S, self._on_timer)

    def _recorder_for(self, index: int, connection: Connection) -> Callable[[bytes], None]:
        writer = self._writer
        assert writer is not None
        write, counts, is_measurement = writer.write, self.counts, TOPICS[index].name == io.MEASUREMENT_TOPIC
        stamp_of = bag_stamper(TOPICS[index].name, TOPICS[index].message_type, self._ts)
        keep = self._own_log_line() if TOPICS[index].name == ROSOUT else None

        def record(data: bytes) -> None:
            if keep is not None and not keep(data):
                return
            stamp = stamp_of(data, self._latest_ns)
            self._latest_ns = max(self._latest_ns, stamp)
            write(connection, stamp, data)
            counts[index] += 1
            if is_measurement:
                self._last_measurement = data
                self._unchecked += 1
                if self._unchecked >= CHUNK_CHECK_STEPS:
                    self._check_chunk_span()

        return record

    def _last_t(self) -> float | None:
        """Return the simulated time (s) of the last measurement recorded; None before the first or if foreign."""
        if self._last_measurement is None:
            return None
        try:
            return wire.MEASUREMENT.decode_raw(self._last_measurement).t
        except io.LabelError:
            return None

    def _check_chunk_span(self) -> None:
        self._unchecked = 0
        t = self._last_t()
        if t is None:
            return
        if self._chunk_start_t is None:
            self._chunk_start_t = t
        elif t - self._chunk_start_t >= CHUNK_SPAN_S:
            self.seal_chunk()

    def seal_chunk(self) -> None:
        """Write the open MCAP chunk and flush the file, so a SIGKILL cannot lose what it holds.

        Uses the chunking of rosbags' MCAP writer (``Writer.storage``: ``close_chunk``, ``bio``), pinned in
        requirements.txt; ``test_recorder`` kills a recorder and recovers every sealed chunk.
        """
        # Typed as the storage protocol; the writer was opened with StoragePlugin.MCAP.
        storage = cast(McapWriter | None, self._writer.storage if self._writer is not None else None)
        if storage is None:
            return
        if storage.chunk.bio.tell():
            storage.close_chunk()
        storage.bio.flush()
        self._chunk_start_t = None
        self._sealed_counts, self._sealed_measurement = list(self.counts), self._last_measurement


    def _own_log_line(self) -> Callable[[bytes], bool] | None:
        """Return a test for log lines of the graph's own nodes in a namespace; None in the root namespace.

        rcl names a node's logger after its namespace, dotted: ``/inv1/inverter_plant`` logs as
        ``inv1.inverter_plant``.
        """
        namespace = self.get_namespace().strip("/")
        if not namespace:
            return None
        prefix = namespace.replace("/", ".") + "."
        return lambda data: deserialize_message(data, Log).name.startswith(prefix)

    def status(self) -> io.RecorderStatus:
        """Return what the sealed chunks hold (the last step and time, the counts per topic) and the publishers."""
        step, t = -1, float("nan")
        if self._sealed_measurement is not None:
            with contextlib.suppress(io.LabelError):  # a foreign layout is recorded all the same
                last = wire.MEASUREMENT.decode_raw(self._sealed_measurement)
                step, t = last.step, last.t
        publishers = [self._subscriptions_recorded[i].get_publisher_count() for i in range(len(STEP_TOPICS))]
        return io.RecorderStatus(step, t, *map(float, self._sealed_counts), *map(float, publishers))

    def _publish_status(self) -> None:
        self._status_pub.publish(wire.RECORDER_STATUS.encode(self.status()))

    def _on_timer(self) -> None:
        """Seal the chunk when idle (e.g. at a gate); publish the sealed counts when due or once they changed."""
        now = time.monotonic()
        idle = self.counts == self._counts_at_tick
        self._counts_at_tick = list(self.counts)
        if idle:
            self.seal_chunk()  # nothing in memory only, and sealed before it is reported
        if now - self._last_status >= STATUS_PERIOD_S or (idle and self._sealed_counts != self._published_counts):
            self._publish_status()
            self._published_counts, self._last_status = list(self._sealed_counts), now

    def close_bag(self) -> None:
        """Finalise the bag (idempotent): MCAP summary and footer, then ``metadata.yaml``."""
        writer, self._writer = self._writer, None
        if writer is None:
            return
        writer.close()
        where = Path(os.readlink(f"/proc/self/fd/{self._dir_fd}"))
        os.close(self._dir_fd)
        counts = ", ".join(f"{topic.field} {count}" for topic, count in zip(TOPICS, self.counts, strict=True))
        if where != self._dir_path:
            print(f"{NODE_NAME}: {self.output} was moved to {where} while it was recorded; closed it there "
                  f"({counts})", file=sys.stderr)
            return
        print(f"{NODE_NAME}: closed {self.output} ({counts})", file=sys.stderr)

    def destroy_node(self) -> None:
        """Finalise the bag (:meth:`close_bag`), publish the final counts, then destroy the node."""
        self.close_bag()
        with contextlib.suppress(Exception):  # the context may be gone already
            self._publish_status()
        super().destroy_node()  # type: ignore[no-untyped-call]  # unannotated in rclpy (py.typed)


def main(args: list[str] | None = None) -> int:
    """Run the ``record_bag`` executable: record until SIGINT/SIGTERM; return the exit code."""
    argv = sys.argv if args is None else args
    parser = argparse.ArgumentParser(
        prog="record_bag",
        description="Record the gfvsi graph topics into an MCAP rosbag2 bag until SIGINT/SIGTERM.",
        epilog="ROS parameters (after --ros-args): -p output:=DIR (required, must not exist: the bag directory); "
        f"read-only 'topics' lists what is recorded: {', '.join(topic.name for topic in TOPICS)}. "
        f"Counts are published on {io.RECORDER_STATUS_TOPIC} (labels {wire.RECORDER_STATUS.label}).",
    )
    parser.parse_args(non_ros_args(argv, NODE_NAME))
    return run_nodes([BagRecorder], NODE_NAME, argv)


if __name__ == "__main__":
    sys.exit(main())
