"""The lockstep controller node's machinery: buffering, the swap, the per-step loop (ROS, no controller of its own).

For every ``inverter/measurement`` of step k the node takes the ``inverter/current_reference`` labelled k (step 0
has none: ``i_ref`` = 0), buffering both by step since they may arrive in either order, and runs its controller
(:mod:`gfvsi_common.controller`'s protocol) on the sensed part of the two with
:func:`gfvsi_common.controller.apply_step`. The controller itself comes from the subclass's
:meth:`ControllerNode.configure` (:mod:`gfvsi_bringup.controller_node` builds any registered preset).

Parameter ``active`` (default true) makes controllers swappable at run time:

- active: publishes one ``inverter/voltage_command`` per measurement, labelled step k, ``t`` = t_k,
  ``controller`` = its id;
- inactive: publishes nothing; for step k it waits for the command of step k from the active controller (a
  command whose ``controller`` id is not its own) and updates its controller with it, so that taking over later is
  bumpless.

The output depends only on the messages' contents, never on their arrival order. The node is a plain callback node
(each message callback answers what it can), run on :class:`gfvsi_common.lockstep.LockstepExecutor`. A change of
``active`` set together with ``active_from_step`` = N (as the scenario runner does at a gate) applies exactly from
the measurement of step N: earlier steps are answered in the old role whenever their messages come, so a swap lands
at the same step whatever DDS delivers late. With ``active_from_step`` = -1 (the default, e.g. a change by hand) it
applies once the node has taken and handled every measurement delivered to it. Either way an idle timer applies it
after ``_SWAP_IDLE_S`` without progress since the request (with a step, only while a measurement waits for an
input), so a node can take over from a controller that died. Swapping one node alone leaves both or neither
publishing. The first command is published only once ``min_readers`` readers have matched (volatile QoS: a reader
that matches later misses what came before); until then measurements wait.

Readiness: the per-step endpoints (the command publisher, the three subscriptions) are created only after the
subclass's :meth:`ControllerNode.configure` has built its controller, so a node is never matched (and the plant
released towards it) while it still loads its design and cannot answer.

A controller with a ``notice()`` method (see :class:`gfvsi_common.controller.Controller`) has each line it returns
logged with the step it came at.
"""

from __future__ import annotations

import time
from collections import deque
from typing import Any

from rcl_interfaces.msg import ParameterType, SetParametersResult
from rclpy.node import Node
from rclpy.parameter import Parameter
from std_msgs.msg import Float64MultiArray

from gfvsi_interfaces import schema as io
from gfvsi_interfaces import wire

from .controller import Controller, Sensed, apply_step
from .descriptors import describe, integer_range
from .lockstep import fast_subscriptions, raw_publish, readers_matched, take_all

_BOOL, _INT = ParameterType.PARAMETER_BOOL, ParameterType.PARAMETER_INTEGER
# s (wall clock) without a message after which a requested swap applies although an input is missing (the active
# controller died). A command lost on UDP just before a gate, when traffic stops, comes at the writer's next
# heartbeat (50 ms with gfvsi_bringup's discovery profile, 3 s without); the old 50 ms wait took such a late command
# for a dead controller and answered old steps itself (test_controller_swap under load). Below the plant's 2 s
# watchdog, so a takeover from a dead controller still comes in time.
_SWAP_IDLE_S = 0.5
_TICK_S = 0.05  # s: the idle timer's period (the readers check before the first command, the idle swap)


class ControllerNode(Node):
    """Base of the controller node; a subclass implements :meth:`configure`.

    Parameters
    ----------
    node_name : str
    """

    #: the controller it runs, set by :meth:`configure`
    controller: Controller
    #: the ``controller`` field of its commands (the preset's ``command_id``), set by :meth:`configure`
    controller_id: float
    #: the bridge's limit, V (the dc-bus voltage), set by :meth:`configure`
    v_limit: float

    def __init__(self, node_name: str, **kwargs: Any) -> None:
        super().__init__(node_name, **kwargs)
        self.active: bool = self.declare_parameter(
            "active", True, describe(_BOOL, "true: publish the voltage command; false: track the active controller's "
                                     "command (bumpless swap)")
        ).value
        self._switch_step: int = self.declare_parameter(
            "active_from_step", -1, describe(_INT, "the step from whose measurement a change of 'active' applies (set "
                                            "with it, as the runner does at a gate); -1: once every measurement "
                                            "delivered is handled", value_range=integer_range(-1))
        ).value
        self.min_readers: int = self.declare_parameter(
            "min_readers", 1, describe(_INT, "publish the first command only once this many readers have matched "
                                       "(volatile QoS: a reader that matches later misses what came before)",
                                       read_only=True, value_range=integer_range(0))
        ).value
        self._requested_active = self.active
        self.configure()
        self._notice = getattr(self.controller, "notice", None)
        self.add_on_set_parameters_callback(self._validate_parameters)
        self.add_post_set_parameters_callback(self._apply_parameters)

        # Only now, with the controller built: matched endpoints tell the graph this node can answer.
        self._publisher = self.create_publisher(Float64MultiArray, io.COMMAND_TOPIC, wire.STEP_QOS)
        self._publish_command = raw_publish(self._publisher)
        self._measurements: deque[io.Measurement] = deque()
        self._references: dict[int, float] = {}
        self._commands: dict[int, float] = {}
        self._subscriptions_per_step = [
            # raw: the records are read from the CDR in place (wire.Layout.decode_raw), no rclpy message is built
            self.create_subscription(Float64MultiArray, io.MEASUREMENT_TOPIC, self._on_measurement, wire.STEP_QOS,
                                     raw=True),
            self.create_subscription(Float64MultiArray, io.REFERENCE_TOPIC, self._on_reference, wire.STEP_QOS,
                                     raw=True),
            self.create_subscription(Float64MultiArray, io.COMMAND_TOPIC, self._on_command, wire.STEP_QOS, raw=True),
        ]
        fast_subscriptions(self, self._subscriptions_per_step)
        self._readers_matched = False
        self._last_progress = time.monotonic()
        self.create_timer(_TICK_S, self._on_idle_timer)

    def configure(self) -> None:
        """Declare the subclass's parameters and build the controller; called before any per-step endpoint exists.

        Sets :attr:`controller`, :attr:`controller_id` and :attr:`v_limit`.
        """
        raise NotImplementedError

    # -- parameters ----------------------------------------------------------------------------------------
    def _validate_parameters(self, parameters: list[Parameter]) -> SetParametersResult:
        for parameter in parameters:
            if parameter.name == "active" and not isinstance(parameter.value, bool):
                return SetParametersResult(successful=False, reason=f"'active' must be true or false, got "
                                                                    f"{parameter.value!r}")
        return SetParametersResult(successful=True)

    def _apply_parameters(self, parameters: list[Parameter]) -> None:
        for parameter in parameters:
            if parameter.name == "active":
                # Everything delivered before the request is handled in the old role first: "no measurement
                # waiting" below must mean none delivered either, not only none taken yet.
                take_all(self._subscriptions_per_step)
                self._requested_active = parameter.value
                self._last_progress = time.monotonic()  # the idle swap counts from the request, not from before
            elif parameter.name == "active_from_step":
                self._switch_step = parameter.value
        if self._requested_active != self.active and self._switch_step < 0 and not self._measurements:
            self._switch()  # e.g. at a gate: every measurement so far is answered

    def _switch(self) -> None:
        """Make the requested ``active`` the current one (between steps)."""
        self.active = self._requested_active
        at = f"step {self._measurements[0].step}" if self._measurements else "the next measurement"
        if self._measurements:  # tracking starts afresh from the step the node is at
            self._drop_before(self._commands, self._measurements[0].step)
        else:
            self._commands.clear()
        self.get_logger().info(f"{'active: publishing' if self.active else 'inactive: tracking'} from {at}")

    # -- the per-step path ---------------------------------------------------------------------------------
    def _on_measurement(self, data: bytes) -> None:
        try:
            self._measurements.append(wire.MEASUREMENT.decode_raw(data))
        except io.LabelError as error:
            self.get_logger().error(f"ignored a measurement: {error}")
            return
        self._answer()

    def _on_reference(self, data: bytes) -> None:
        try:
            reference = wire.REFERENCE.decode_raw(data)
        except io.LabelError as error:
            self.get_logger().error(f"ignored a current reference: {error}")
            return
        self._references[reference.step] = reference.i_ref
        self._answer()

    def _on_command(self, data: bytes) -> None:
        # Only an inactive node uses commands, and only the active controller's (its own are echoes); a node about
        # to become inactive at a step keeps them, as the new active one may answer that step first.
        if self.active and self._requested_active:
            return
        try:
            command = wire.COMMAND.decode_raw(data)
        except io.LabelError as error:
            self.get_logger().error(f"ignored a voltage command: {error}")
            return
        if command.controller != self.controller_id:
            self._commands[command.step] = command.v_inv
            self._answer()

    @staticmethod
    def _drop_before(table: dict[int, float], step: int) -> None:
        """Forget entries older than ``step``: they belong to measurements this node never saw."""
        if table:
            for stale in [s for s in table if s < step]:
                del table[stale]

    def _answer_ready(self) -> int:
        """Handle every queued measurement whose inputs are all here, in step order; returns how many."""
        handled = 0
        measurements, references, commands = self._measurements, self._references, self._commands
        while measurements:
            sample = measurements[0]
            step = sample.step
            if self._requested_active != self.active and 0 <= self._switch_step <= step:
                self._switch()
            if step == 0:
                i_ref = 0.0  # there is no reference for step 0
            elif step in references:
                i_ref = references[step]
            else:
                break
            if self.active:
                v_inv = apply_step(self.controller, Sensed.of(sample, i_ref), self.v_limit)
                self._publish_command(wire.COMMAND.serialize(io.Command(step, sample.t, v_inv, self.controller_id)))
            elif step in commands:
                apply_step(self.controller, Sensed.of(sample, i_ref), self.v_limit, commands.pop(step))
                self._drop_before(commands, step)
            else:
                break
            if self._notice is not None and (notice := self._notice()) is not None:
                self.get_logger().info(f"step {step}: {notice}")
            references.pop(step, None)
            self._drop_before(references, step)
            measurements.popleft()
            handled += 1
        return handled

    def _answer(self) -> None:
        """Answer what the inputs allow; apply a requested swap once no measurement is left waiting."""
        if not self._readers_matched:
            return
        if self._answer_ready():
            self._last_progress = time.monotonic()
        if self._requested_active != self.active and self._switch_step < 0 and not self._measurements:
            self._switch()

    def _on_idle_timer(self) -> None:
        if not self._readers_matched:
            if not readers_matched(self, self._publisher, self.min_readers):
                return
            self._readers_matched = True
        if (self._requested_active != self.active and time.monotonic() - self._last_progress >= _SWAP_IDLE_S
                and (self._switch_step < 0 or self._measurements)):
            self._switch()  # idle: an input is missing (e.g. the active controller died)
            self._last_progress = time.monotonic()
        self._answer()
