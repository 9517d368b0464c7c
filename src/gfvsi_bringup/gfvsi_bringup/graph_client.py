"""A node in its own rclpy context that watches and drives a graph: the scenario runner's and the tests' handle.

It follows ``inverter/sim_status`` and ``inverter/trip_reason`` of the graph's namespace, sets parameters of any node
through its standard SetParameters service, and can collect the per-step measurements as typed records.
"""

from __future__ import annotations

import functools
import os
import time
from collections.abc import Callable
from typing import Any

import rclpy
from rcl_interfaces.msg import Parameter as ParameterMsg
from rcl_interfaces.srv import GetParameters, ListParameters, SetParametersAtomically
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.parameter import Parameter
from std_msgs.msg import Float64MultiArray, String

from gfvsi_interfaces import schema as io
from gfvsi_interfaces import wire

from .processes import PROFILES_VARIABLE, discovery_profile

# s (wall clock) of waiting after which spin_until says what it waits for, and how often it says so again.
NOTICE_AFTER_S = 5.0
NOTICE_EVERY_S = 30.0


class GraphError(RuntimeError):
    """The graph did not do what was asked in time, or a node rejected a request."""


class GraphClient:
    """A handle on one graph.

    Parameters
    ----------
    domain_id : int
        The graph's ROS domain.
    namespace : str
        The graph's namespace (``""`` or e.g. ``"/inv1"``): topics and node names are resolved in it.
    collect : bool
        Keep every measurement, reference and command (decoded, in arrival order) in :attr:`measurements`,
        :attr:`references` and :attr:`commands`.
    """

    def __init__(self, domain_id: int, collect: bool = False, name: str = "graph_client",
                 namespace: str = "") -> None:
        # The graph's discovery profile for this process too, if its first participant is still to come (Fast DDS
        # reads the variable once): with it, nodes that start after this client are found at once.
        os.environ.setdefault(PROFILES_VARIABLE, str(discovery_profile()))
        self.context = Context()
        rclpy.init(context=self.context, domain_id=domain_id)
        self.node = rclpy.create_node(name, namespace=namespace, context=self.context)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self.status: io.Status | None = None
        self.trip_reason = ""
        self.measurements: list[io.Measurement] = []
        self.node.create_subscription(Float64MultiArray, io.STATUS_TOPIC, self._on_status, wire.LATCHED_QOS)
        self.node.create_subscription(String, io.TRIP_TOPIC, self._on_trip, wire.LATCHED_QOS)
        self.references: list[io.Reference] = []
        self.commands: list[io.Command] = []
        if collect:
            for topic, layout, store in ((io.MEASUREMENT_TOPIC, wire.MEASUREMENT, self.measurements),
                                         (io.REFERENCE_TOPIC, wire.REFERENCE, self.references),
                                         (io.COMMAND_TOPIC, wire.COMMAND, self.commands)):
                self.node.create_subscription(
                    Float64MultiArray, topic, functools.partial(_append_decoded, layout, store), wire.STEP_QOS,
                )
        self._parameter_clients: dict[str, Any] = {}
        #: checked by every wait that is given no ``abort`` of its own (see :meth:`spin_until`), e.g. whether a node of
        #: the graph has died: set it once, and no wait of the client outlives a death
        self.abort: Callable[[], str | None] | None = None

    def close(self) -> None:
        """End the client's node and context."""
        self.executor.shutdown()
        self.node.destroy_node()
        rclpy.try_shutdown(context=self.context)

    def __enter__(self) -> GraphClient:
        """Return the client itself, closed again by ``__exit__``."""
        return self

    def __exit__(self, *exc: object) -> None:
        """Close the client (:meth:`close`), also when the body raised."""
        self.close()

    def _on_status(self, message: Float64MultiArray) -> None:
        self.status = wire.STATUS.decode(message)

    def _on_trip(self, message: String) -> None:
        self.trip_reason = message.data

    def spin_until(self, condition: Callable[[], bool], timeout: float, what: str,
                   abort: Callable[[], str | None] | None = None,
                   notice: Callable[[str], None] | None = None) -> None:
        """Serve callbacks until ``condition()`` holds.

        Raises :class:`GraphError` naming ``what`` on time-out, or with ``abort()``'s message as soon as it returns
        one (e.g. a node process died; :attr:`abort` when none is given, checked every 20 ms). ``notice`` hears
        what is awaited after :data:`NOTICE_AFTER_S` and then every :data:`NOTICE_EVERY_S` (a stalled node says
        nothing itself).
        """
        start = time.monotonic()
        deadline, next_notice = start + timeout, start + NOTICE_AFTER_S
        abort = abort if abort is not None else self.abort
        while not condition():
            if abort is not None and (reason := abort()):
                raise GraphError(reason)
            now = time.monotonic()
            if now > deadline:
                raise GraphError(f"timed out after {timeout:g} s waiting for {what}")
            if notice is not None and now > next_notice:
                notice(f"  still waiting for {what} after {now - start:.0f} s (gives up after {timeout:g} s)")
                next_notice = now + NOTICE_EVERY_S
            self.executor.spin_once(timeout_sec=0.02)

    def run_to(self, step: int, timeout: float, abort: Callable[[], str | None] | None = None) -> None:
        """Release the plant to hold again before ``step``; returns once it holds there."""
        self.set_parameters(io.PLANT_NODE, {"run_until_step": step})
        self.spin_until(lambda: self.held_at(step), timeout, f"the plant to reach step {step}", abort)

    def held_at(self, step: int) -> bool:
        """Return True once the plant reports that it holds before ``step``."""
        return self.status is not None and self.status.step == step and self.status.held == 1.0

    def set_parameters(self, node_name: str, values: dict[str, Any], timeout: float = 10.0,
                       notice: Callable[[str], None] | None = None) -> None:
        """Set parameters of ``node_name`` atomically: all of them or, with the node's reason, none.

        ``notice`` hears what is awaited while the node takes long to answer (see :meth:`spin_until`).

        Raises
        ------
        GraphError
            If the node rejects the set (naming the values and the reason, or the parameters it does not have) or
            does not answer within ``timeout`` s.
        """
        client = self._parameter_clients.get(node_name)
        if client is None:
            client = self.node.create_client(SetParametersAtomically, f"{node_name}/set_parameters_atomically")
            self._parameter_clients[node_name] = client
        self.spin_until(client.service_is_ready, timeout, f"the parameter service of {node_name}", notice=notice)
        request = SetParametersAtomically.Request()
        request.parameters = [Parameter(name, value=value).to_parameter_msg() for name, value in values.items()]
        future = client.call_async(request)
        self.spin_until(future.done, timeout, f"{node_name} to answer set_parameters_atomically", notice=notice)
        result = future.result().result
        if result.successful:
            return
        reason = result.reason
        if reason.startswith("Invalid access to undeclared parameter"):  # rclpy's message names none of them
            known = set(self.get_parameters(node_name, timeout))
            reason = f"it has no parameter(s) {sorted(set(values) - known)}; it has {sorted(known)}"
        shown = ", ".join(_show(message) for message in request.parameters)
        raise GraphError(f"{node_name} rejected {shown} (none was applied): {reason}")

    def get_parameters(self, node_name: str, timeout: float = 10.0) -> dict[str, Any]:
        """Every parameter of ``node_name`` with its current value."""
        lister = self.node.create_client(ListParameters, f"{node_name}/list_parameters")
        getter = self.node.create_client(GetParameters, f"{node_name}/get_parameters")
        try:
            self.spin_until(lambda: lister.service_is_ready() and getter.service_is_ready(), timeout,
                            f"the parameter services of {node_name}")
            listed = lister.call_async(ListParameters.Request())
            self.spin_until(listed.done, timeout, f"{node_name} to list its parameters")
            names = sorted(listed.result().result.names)
            got = getter.call_async(GetParameters.Request(names=names))
            self.spin_until(got.done, timeout, f"{node_name} to report its parameters")
            return {name: Parameter.from_parameter_msg(ParameterMsg(name=name, value=value)).value
                    for name, value in zip(names, got.result().values, strict=True)}
        finally:
            self.node.destroy_client(lister)
            self.node.destroy_client(getter)


def _append_decoded(layout: wire.Layout[Any], store: list[Any], message: Float64MultiArray) -> None:
    store.append(layout.decode(message))


def _show(message: ParameterMsg) -> str:
    value = Parameter.from_parameter_msg(message).value
    return f"{message.name} = {value!r}"
