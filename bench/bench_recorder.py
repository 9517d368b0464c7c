"""Messages/s the bag recorder sustains (``make bench``)."""

from __future__ import annotations

import tempfile
import time
from collections.abc import Callable
from pathlib import Path

import rclpy
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from std_msgs.msg import Float64MultiArray

from gfvsi_bringup.processes import Graph
from gfvsi_interfaces import schema as io
from gfvsi_interfaces import wire


def bench_recorder(n_messages: int = 20_000) -> dict[str, float]:
    """Messages/s a recorder process sustains: one publisher sends ``n_messages`` measurements as fast as it can.

    Returns the publisher's rate and the recorder's (first publish until ``/recorder/status`` counts them all); when
    the two are close, the publisher was the limit and the recorder keeps up with at least that rate.
    """
    status: list[io.RecorderStatus] = []
    with tempfile.TemporaryDirectory(prefix="gfvsi-bench-recorder-") as tmp, Graph(Path(tmp)) as graph:
        graph.start("recorder", "gfvsi_bringup.recorder", {"output": str(Path(tmp) / "bag")})
        context = Context()
        rclpy.init(context=context, domain_id=graph.domain_id)
        node = rclpy.create_node("bench_recorder", context=context)
        executor = SingleThreadedExecutor(context=context)
        executor.add_node(node)
        try:
            publisher = node.create_publisher(Float64MultiArray, io.MEASUREMENT_TOPIC, wire.STEP_QOS)
            node.create_subscription(Float64MultiArray, io.RECORDER_STATUS_TOPIC,
                                     lambda message: status.append(wire.RECORDER_STATUS.decode(message)),
                                     wire.LATCHED_QOS)

            def spin_until(condition: Callable[[], bool], what: str) -> None:
                deadline = time.monotonic() + 60.0
                while not condition():
                    if time.monotonic() > deadline or graph.dead():
                        raise RuntimeError(f"bench_recorder: no {what}; see the log in {tmp}")
                    executor.spin_once(timeout_sec=0.01)

            spin_until(lambda: bool(status) and status[-1].measurement_publishers >= 1.0, "matched recorder")
            blank = io.Measurement(0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, False)
            start = time.perf_counter()
            for k in range(n_messages):
                publisher.publish(wire.MEASUREMENT.encode(blank._replace(step=k)))
            published = time.perf_counter()
            spin_until(lambda: status[-1].measurement >= n_messages, f"{n_messages} recorded measurements")
            recorded = time.perf_counter()
        finally:
            executor.shutdown()
            node.destroy_node()
            rclpy.try_shutdown(context=context)
    return {"published_per_s": n_messages / (published - start), "recorded_per_s": n_messages / (recorded - start)}
