"""The middleware floor of the lockstep graph: its nodes without their work, for ``make bench``.

The same topics, QoS and message sizes as the graph and the same :class:`gfvsi_common.lockstep.LockstepExecutor`,
but no physics, PLL, controller or bag writing (messages are taken raw, and only their step is read, in place): the
plant publishes a measurement-sized message and waits for the command of the previous step, pll_refgen answers each
measurement with a reference, the controller each measurement and reference with a command, and the recorder takes
the three topics raw and drops them. The rate this reaches is what the middleware and the executor allow; the
graph's rate against it is the cost of the nodes' own work.

``python -m gfvsi_testing.floor_nodes --nodes plant,refgen,controller[,recorder] --ros-args -p steps:=N
-p result_file:=F -p readers:=R``: each node publishes only once its publisher has matched ``R`` readers (2
without the recorder, 3 with; the controller's and pll_refgen's topics have one reader less, since the plant does
not read the reference and the controller not its own command), and the plant runs ``steps`` steps and writes
``{"steps_per_s": ...}`` to ``result_file``. ``-p publish_bytes:=true`` publishes the messages as CDR bytes
(:meth:`gfvsi_interfaces.wire.Layout.serialize`, as the graph's nodes do) instead of message objects, which rclpy
converts (the floor the speed targets are set against).
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from rclpy.node import Node
from std_msgs.msg import Float64MultiArray

from gfvsi_common.lockstep import IDLE_S, fast_subscriptions, non_ros_args, readers_matched, run_nodes
from gfvsi_interfaces import schema as io
from gfvsi_interfaces import wire

__all__ = ["ROLES", "main"]

_MEASUREMENT = io.Measurement(0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, False)


def _packer(node: Node) -> Callable[[wire.Layout[Any], Any], Float64MultiArray | bytes]:
    """How ``node`` turns a record into what it publishes: a message object, or its CDR bytes."""
    if node.declare_parameter("publish_bytes", False).value:
        return lambda layout, record: layout.serialize(record)
    return lambda layout, record: layout.encode(record)


class _Answering(Node):
    """A floor node whose answers wait until its publisher has matched its readers."""

    def __init__(self, name: str, topic: str, readers_less: int, **kwargs: Any) -> None:
        super().__init__(name, **kwargs)
        self.readers = self.declare_parameter("readers", 3).value - readers_less
        self._publisher = self.create_publisher(Float64MultiArray, topic, wire.STEP_QOS)
        self._pack = _packer(self)
        self._held: list[Float64MultiArray | bytes] = []
        self._matched = False
        self._timer = self.create_timer(IDLE_S, self._check)

    def _check(self) -> None:
        if readers_matched(self, self._publisher, self.readers):
            self._matched = True
            self._timer.cancel()
            for message in self._held:
                self._publisher.publish(message)
            self._held.clear()

    def send(self, message: Float64MultiArray | bytes) -> None:
        """Publish ``message`` (a copy, if it must wait for the readers)."""
        if self._matched:
            self._publisher.publish(message)
        elif isinstance(message, bytes):
            self._held.append(message)
        else:
            copy = Float64MultiArray()
            copy.layout, copy.data = message.layout, message.data
            self._held.append(copy)


class FloorPlant(Node):
    """Publishes measurement k once the command of step k - 1 is in; ``steps`` steps, then writes its rate."""

    def __init__(self, **kwargs: Any) -> None:
        super().__init__("floor_plant", **kwargs)
        self.steps = self.declare_parameter("steps", 10_000).value
        self.readers = self.declare_parameter("readers", 3).value
        self.result_file = self.declare_parameter("result_file", "").value
        self._pack = _packer(self)
        self._publisher = self.create_publisher(Float64MultiArray, io.MEASUREMENT_TOPIC, wire.STEP_QOS)
        self._command_sub = self.create_subscription(Float64MultiArray, io.COMMAND_TOPIC, self._on_command,
                                                     wire.STEP_QOS, raw=True)
        fast_subscriptions(self, [self._command_sub])
        self._step, self._start = -1, 0.0
        self._timer = self.create_timer(IDLE_S, self._start_when_matched)

    def _start_when_matched(self) -> None:
        if (readers_matched(self, self._publisher, self.readers) and self._command_sub.get_publisher_count()
                and self._step < 0):
            self._timer.cancel()
            self._start, self._step = time.perf_counter(), 0
            self._publisher.publish(self._pack(wire.MEASUREMENT, _MEASUREMENT))

    def _on_command(self, data: bytes) -> None:
        if wire.COMMAND.step_of(data) != self._step:
            return
        self._step += 1
        if self._step < self.steps:
            self._publisher.publish(self._pack(wire.MEASUREMENT, _MEASUREMENT._replace(step=self._step)))
        elif self.result_file:
            rate = self.steps / (time.perf_counter() - self._start)
            Path(self.result_file).write_text(json.dumps({"steps_per_s": rate}))


class FloorRefgen(_Answering):
    """Answers measurement k with a reference labelled k + 1."""

    def __init__(self, **kwargs: Any) -> None:
        super().__init__("floor_refgen", io.REFERENCE_TOPIC, 1, **kwargs)
        sub = self.create_subscription(Float64MultiArray, io.MEASUREMENT_TOPIC, self._on_measurement, wire.STEP_QOS,
                                       raw=True)
        fast_subscriptions(self, [sub])

    def _on_measurement(self, data: bytes) -> None:
        step = wire.MEASUREMENT.step_of(data)
        self.send(self._pack(wire.REFERENCE, io.Reference(step + 1, 0.0, 0.0, 0.0, 0.0, 0.0)))


class FloorController(_Answering):
    """Answers measurement k with command k once the reference of step k is in (none for step 0)."""

    def __init__(self, **kwargs: Any) -> None:
        super().__init__("floor_controller", io.COMMAND_TOPIC, 1, **kwargs)
        subs = [self.create_subscription(Float64MultiArray, topic, callback, wire.STEP_QOS, raw=True)
                for topic, callback in ((io.MEASUREMENT_TOPIC, self._on_measurement),
                                        (io.REFERENCE_TOPIC, self._on_reference))]
        fast_subscriptions(self, subs)
        self._measured: set[int] = set()
        self._referenced: set[int] = {0}

    def _answer(self, step: int) -> None:
        if step in self._measured and step in self._referenced:
            self._measured.discard(step)
            self._referenced.discard(step)
            self.send(self._pack(wire.COMMAND, io.Command(step, 0.0, 0.0, 0.0)))

    def _on_measurement(self, data: bytes) -> None:
        step = wire.MEASUREMENT.step_of(data)
        self._measured.add(step)
        self._answer(step)

    def _on_reference(self, data: bytes) -> None:
        step = wire.REFERENCE.step_of(data)
        self._referenced.add(step)
        self._answer(step)


class FloorRecorder(Node):
    """Takes the three per-step topics raw and drops them (a recorder without the bag)."""

    def __init__(self, **kwargs: Any) -> None:
        super().__init__("floor_recorder", **kwargs)
        self.taken = 0
        fast_subscriptions(self, [
            self.create_subscription(Float64MultiArray, topic, self._drop, wire.STEP_QOS, raw=True)
            for topic in (io.MEASUREMENT_TOPIC, io.REFERENCE_TOPIC, io.COMMAND_TOPIC)
        ])

    def _drop(self, _data: bytes) -> None:
        self.taken += 1


ROLES = {"plant": FloorPlant, "refgen": FloorRefgen, "controller": FloorController, "recorder": FloorRecorder}


def main(args: list[str] | None = None) -> int:
    """Run floor nodes (``--nodes``) in this process on one lockstep executor; return the exit code."""
    argv = sys.argv if args is None else args
    parser = argparse.ArgumentParser(prog="floor_nodes", description=__doc__.split("\n\n")[0])
    parser.add_argument("--nodes", required=True, help=f"comma-separated roles from {list(ROLES)}")
    names = parser.parse_args(non_ros_args(argv, "floor_nodes")).nodes.split(",")
    if any(name not in ROLES for name in names):
        parser.error(f"--nodes: roles are {list(ROLES)}, got {names}")
    return run_nodes([ROLES[name] for name in names], "floor_nodes", argv)


if __name__ == "__main__":
    sys.exit(main())
