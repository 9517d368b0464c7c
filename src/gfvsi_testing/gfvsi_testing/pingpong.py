"""The bare rclpy ping-pong that the lockstep benchmarks are measured against.

``python -m gfvsi_testing.pingpong`` echoes every ``/bench/ping`` back on ``/bench/pong``; :func:`ping` sends N
round trips one at a time. Both use the same lean wait-set path as the plant and the controllers, with the same
message type and QoS, and do no other work, so their rate is the ceiling for a two-process lockstep.
"""

from __future__ import annotations

import sys
import time

import rclpy
from rclpy.context import Context
from rclpy.executors import ExternalShutdownException
from std_msgs.msg import Float64MultiArray

from gfvsi_common.lockstep import FastTake
from gfvsi_interfaces import schema as io
from gfvsi_interfaces import wire

PING, PONG = "/bench/ping", "/bench/pong"


def echo() -> None:
    """Echo every ping back until shutdown."""
    rclpy.init()
    node = rclpy.create_node("pingpong_echo")
    publisher = node.create_publisher(Float64MultiArray, PONG, wire.STEP_QOS)
    subscription = node.create_subscription(Float64MultiArray, PING, publisher.publish, wire.STEP_QOS)
    fast = FastTake(node.context, [subscription])
    try:
        while rclpy.ok():
            fast.wait(0.1)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        fast.close()
        node.destroy_node()
        rclpy.try_shutdown()


def ping(domain_id: int, round_trips: int, timeout: float = 30.0) -> float:
    """Round trips per second against a running :func:`echo` on ``domain_id``."""
    context = Context()
    rclpy.init(context=context, domain_id=domain_id)
    node = rclpy.create_node("pingpong_ping", context=context)
    received: list[int] = []
    publisher = node.create_publisher(Float64MultiArray, PING, wire.STEP_QOS)
    subscription = node.create_subscription(
        Float64MultiArray, PONG, lambda message: received.append(wire.COMMAND.decode(message).step), wire.STEP_QOS
    )
    fast = FastTake(node.context, [subscription])
    try:
        deadline = time.monotonic() + timeout
        while not (publisher.get_subscription_count() and subscription.get_publisher_count()):
            if time.monotonic() > deadline:
                raise RuntimeError("the ping-pong echo process was not discovered")
            time.sleep(0.01)
        start = time.perf_counter()
        for k in range(round_trips):
            publisher.publish(wire.COMMAND.encode(io.Command(k, 0.0, 0.0, 0.0)))
            while not received or received[-1] != k:
                if not fast.wait(max(0.0, deadline - time.monotonic())) and time.monotonic() > deadline:
                    raise RuntimeError(f"no pong for ping {k}")
        return round_trips / (time.perf_counter() - start)
    finally:
        fast.close()
        node.destroy_node()
        rclpy.try_shutdown(context=context)


if __name__ == "__main__":
    echo()
    sys.exit(0)
