"""The plant node: owns simulation time and steps :class:`InverterPlant` in lockstep with the controller.

Per step k (control period ``ts``):

1. publish ``inverter/measurement`` for step k (samples at ``t_k``);
2. wait for the voltage command computed from the samples of step k - 1 (the one-sample computation delay of a
   controller board: a command computed from step k drives the bridge from ``t_{k+1}``);
3. integrate ``[t_k, t_{k+1})`` with it, k += 1.

The controller can therefore work on step k while the plant integrates with its previous command. A gate holds the
plant before step ``run_until_step`` (the scenario runner sets events there), and ``inverter/sim_status`` (latched)
says where the plant is.

Time is simulated, so a slow node only makes the run slower: the plant waits for a command as long as it takes
while its controller is there, and stops only when it is gone. Two wall-clock limits, both on the timer:

- start-up: the first command (step 0's) may take ``startup_timeout`` from the release (discovery, a controller
  still starting); without it the plant stops for good and ``inverter/trip_reason`` says ``start-up failed: ...``
  (:data:`gfvsi_interfaces.schema.STARTUP_FAILED`; not a trip, the bridge never ran);
- the watchdog, from the first command on: once a command is ``watchdog_timeout`` overdue, the plant trips if a
  voltage-command publisher it had matched has gone since it last moved on (its process ended, or DDS dropped its
  participant, whose lease is 20 s with Fast DDS's default: a node stopped for longer counts as dead). With every
  publisher still matched the controller is alive but slow (a loaded host, a stopped process): the plant says so
  once in its log and waits on, and the run comes out the same.

A callback node (see :mod:`gfvsi_common.lockstep`): the command callback advances the plant and publishes the next
measurement; a timer starts it once its readers and a controller have matched and runs both limits; changing
``run_until_step`` releases it.

Every name is relative, so in a namespace (``-r __ns:=/inv1``) the topics, the ``~/reset_trip`` service and the
simulated clock (:data:`gfvsi_interfaces.schema.CLOCK_TOPIC`) move with the graph.
"""

from __future__ import annotations

import copy
import math
import sys
import time
from typing import Any, Protocol

from rcl_interfaces.msg import ParameterType, SetParametersResult
from rclpy.node import Node
from rclpy.parameter import Parameter
from rosgraph_msgs.msg import Clock
from std_msgs.msg import Float64MultiArray, String
from std_srvs.srv import Trigger

from gfvsi_common.descriptors import describe, float_range, integer_range
from gfvsi_common.lockstep import IDLE_S, fast_subscriptions, raw_publish, readers_matched, run_nodes
from gfvsi_interfaces import schema as io
from gfvsi_interfaces import wire

from .grid import FREQUENCY_RANGE_HZ, HARMONIC_AMPLITUDE_RANGE, SCALE_RANGE, GridSource
from .parameters import HARMONIC_ORDERS, ParameterError, load_parameters
from .simulator import InverterPlant

NODE_NAME = io.PLANT_NODE

_DOUBLE, _INT, _STRING = ParameterType.PARAMETER_DOUBLE, ParameterType.PARAMETER_INTEGER, ParameterType.PARAMETER_STRING


# harmonic_<order>_{amplitude,phase} -> (order, part), for the orders the grid model has.
_HARMONIC_PARAMETERS = {f"harmonic_{order}_{part}": (order, part) for order in HARMONIC_ORDERS
                        for part in ("amplitude", "phase")}


class GridOwner(Protocol):
    """What holds a Thevenin grid: :class:`InverterPlant`, or a feeder's network (:mod:`.network`) at its head."""

    l_th: float
    r_th: float
    grid: GridSource

    def set_grid_impedance(self, l_th: float, r_th: float) -> None:
        """Change L_Th (H) and R_Th (Ohm)."""


def apply_grid_parameter(plant: GridOwner, name: str, value: Any) -> bool:
    """Apply one grid parameter (``l_th``, ``r_th``, ``grid_*``, ``harmonic_*``); False if ``name`` is not one.

    Raises
    ------
    ParameterError
        If the value is invalid (the message names the parameter).
    """
    if isinstance(value, float) and math.isnan(value):
        raise ParameterError(f"'{name}' must not be NaN")
    if name == "l_th":
        plant.set_grid_impedance(value, plant.r_th)
    elif name == "r_th":
        plant.set_grid_impedance(plant.l_th, value)
    elif name == "grid_voltage_scale":
        plant.grid.set_scale(value)
    elif name == "grid_frequency":
        plant.grid.set_frequency(value)
    elif (harmonic_part := _HARMONIC_PARAMETERS.get(name)) is not None:
        order, part = harmonic_part
        harmonic = plant.grid.harmonics[order]
        amplitude = value if part == "amplitude" else harmonic.amplitude
        phase = value if part == "phase" else harmonic.phase
        plant.grid.set_harmonic(order, amplitude, phase)
    else:
        return False
    return True


def apply_plant_parameter(plant: InverterPlant, name: str, value: Any) -> bool:
    """Apply one plant parameter; returns False if ``name`` is not a plant parameter.

    Raises
    ------
    ParameterError
        If the value is invalid (the message names the parameter).
    """
    if apply_grid_parameter(plant, name, value):
        return True
    if name == "bridge_model":
        plant.set_bridge_model(value)
    elif name == "trip_current":
        plant.set_trip_current(value)
    elif name == "sensor_noise_scale":
        if not (math.isfinite(value) and value >= 0.0):
            raise ParameterError(f"'sensor_noise_scale' must be a number >= 0, got {value!r}")
        plant.sensors.noise_scale = float(value)
    else:
        return False
    return True


class PlantNode(Node):
    """rclpy wrapper of :class:`InverterPlant`; see the module docstring for the lockstep protocol."""

    def __init__(self, **kwargs: Any) -> None:
        super().__init__(NODE_NAME, **kwargs)
        system_file = self.declare_parameter(
            "system_file", "",
            describe(_STRING, "the inverter's system file (config/system.yaml format); empty: the shipped one",
                     read_only=True),
        ).value
        params = load_parameters(system_file or None)
        self.plant = InverterPlant(params)
        self.ts = params.ts
        self._declare_plant_parameters(params)
        self.watchdog_timeout = self.declare_parameter(
            "watchdog_timeout", 2.0, describe(_DOUBLE, "s (wall clock) a command may be overdue before the plant looks "
                                              "for its controller: trips if a command publisher has gone, waits on "
                                              "while all are matched (a slow node), > 0",
                                              value_range=float_range(0.0))
        ).value
        self.startup_timeout = self.declare_parameter(
            "startup_timeout", 60.0, describe(_DOUBLE, "s (wall clock) from the release to the first command (step "
                                              "0's); without it the start-up fails, > 0",
                                              value_range=float_range(0.0))
        ).value
        self.run_until_step = self.declare_parameter(
            "run_until_step", -1, describe(_INT, "hold before this step until changed; -1: run freely",
                                           value_range=integer_range(-1))
        ).value
        self.plant.time_origin = self.declare_parameter(
            "time_origin", 0.0, describe(_DOUBLE, "s of warm-up before t = 0: sample k is at t = k ts - time_origin",
                                         read_only=True, value_range=float_range(0.0))
        ).value
        self.min_readers = self.declare_parameter(
            "min_readers", 1, describe(_INT, "start only once this many measurement readers have matched",
                                       read_only=True, value_range=integer_range(0))
        ).value
        self.clock_period_steps = self.declare_parameter(
            "clock_period_steps", 20, describe(_INT, "publish the clock every this many steps (20 = 1 ms)",
                                               value_range=integer_range(1))
        ).value
        for name in ("l_th", "r_th", "grid_voltage_scale", "grid_frequency", "bridge_model", "trip_current",
                     "sensor_noise_scale"):
            apply_plant_parameter(self.plant, name, self.get_parameter(name).value)
        for order in HARMONIC_ORDERS:
            apply_plant_parameter(self.plant, f"harmonic_{order}_amplitude",
                                  self.get_parameter(f"harmonic_{order}_amplitude").value)
            apply_plant_parameter(self.plant, f"harmonic_{order}_phase",
                                  self.get_parameter(f"harmonic_{order}_phase").value)
        self._check_node_parameter("watchdog_timeout", self.watchdog_timeout)
        self._check_node_parameter("startup_timeout", self.startup_timeout)
        self.add_on_set_parameters_callback(self._validate_parameters)
        self.add_post_set_parameters_callback(self._apply_parameters)

        self._measurement_pub = self.create_publisher(Float64MultiArray, io.MEASUREMENT_TOPIC, wire.STEP_QOS)
        self._publish_measurement = raw_publish(self._measurement_pub)
        self._clock_pub = self.create_publisher(Clock, io.CLOCK_TOPIC, wire.CLOCK_QOS)
        self._status_pub = self.create_publisher(Float64MultiArray, io.STATUS_TOPIC, wire.LATCHED_QOS)
        self._trip_pub = self.create_publisher(String, io.TRIP_TOPIC, wire.LATCHED_QOS)
        self._commands: dict[int, float] = {}
        self._command_sub = self.create_subscription(
            Float64MultiArray, io.COMMAND_TOPIC, self._on_command, wire.STEP_QOS, raw=True
        )
        fast_subscriptions(self, [self._command_sub])
        self.create_service(Trigger, "~/reset_trip", self._on_reset_trip)
        self._stopped = False  # a watchdog trip or a failed start-up ends the simulation: the controller is gone
        self._stop_reason = ""
        self._commanded = False  # a command has come: the watchdog, not the start-up limit, applies
        self._command_publishers = 0  # voltage-command publishers matched (the most since the last loss)
        self._lost_at_step = -1  # how far the plant gets with the commands it had when a publisher went; -1: none
        self._slow_reported_at = -1  # the step whose overdue command was last reported as slow
        self._steps_per_s = 0.0
        self._peers_matched = False
        self._published = -1  # the last step whose measurement is out
        self._waiting_since = 0.0  # time.monotonic() when the measurement of the current step went out
        self._held_reported = False
        self._logged_waiting = False
        self._window_start, self._window_steps = time.monotonic(), 0
        self._publish_status(held=self._held())
        self.create_timer(IDLE_S, self._on_timer)

    # -- parameters ----------------------------------------------------------------------------------------
    def _declare_plant_parameters(self, params: Any) -> None:
        self.declare_parameter("l_th", 0.0, describe(_DOUBLE, "Thevenin grid inductance, H (>= 0)",
                                                     value_range=float_range(0.0)))
        self.declare_parameter("r_th", 0.0, describe(_DOUBLE, "Thevenin grid resistance, Ohm (>= 0)",
                                                     value_range=float_range(0.0)))
        self.declare_parameter("grid_voltage_scale", 1.0, describe(
            _DOUBLE, "grid emf scale, 1 = nominal, 0.8 = 20 % sag", value_range=float_range(*SCALE_RANGE)))
        self.declare_parameter("grid_frequency", params.f0, describe(
            _DOUBLE, "grid frequency, Hz", value_range=float_range(*FREQUENCY_RANGE_HZ)))
        for order in HARMONIC_ORDERS:
            harmonic = params.harmonics[order]
            self.declare_parameter(f"harmonic_{order}_amplitude", harmonic.amplitude, describe(
                _DOUBLE, f"grid emf harmonic {order}, fraction of the fundamental",
                value_range=float_range(*HARMONIC_AMPLITUDE_RANGE)))
            self.declare_parameter(f"harmonic_{order}_phase", harmonic.phase,
                                   describe(_DOUBLE, f"phase of harmonic {order}, rad"))
        self.declare_parameter(
            "bridge_model", "averaged", describe(_STRING, "'averaged' (switching-cycle average) or 'switched'")
        )
        self.declare_parameter("trip_current", params.trip_current, describe(
            _DOUBLE, "over-current trip level on |i_l|, |i_inv|, A (> 0)", value_range=float_range(0.0)))
        self.declare_parameter("sensor_noise_scale", 1.0, describe(
            _DOUBLE, "multiplies every sensor's noise_rms of the system file's 'sensors' (0: no noise; no effect "
            "without sensors)", value_range=float_range(0.0, 100.0)))

    @staticmethod
    def _check_node_parameter(name: str, value: Any) -> None:
        """Check what the declared ranges cannot say (they are closed): the time limits must be above 0."""
        if name in ("watchdog_timeout", "startup_timeout") and not value > 0.0:
            raise ParameterError(f"'{name}' must be a positive number of seconds, got {value!r}")

    def _validate_parameters(self, parameters: list[Parameter]) -> SetParametersResult:
        trial = copy.deepcopy(self.plant)
        try:
            for parameter in parameters:
                if not apply_plant_parameter(trial, parameter.name, parameter.value):
                    self._check_node_parameter(parameter.name, parameter.value)
        except (ParameterError, ValueError, TypeError) as error:
            return SetParametersResult(successful=False, reason=str(error))
        return SetParametersResult(successful=True)

    def _apply_parameters(self, parameters: list[Parameter]) -> None:
        for parameter in parameters:
            if not apply_plant_parameter(self.plant, parameter.name, parameter.value) and parameter.name in (
                "watchdog_timeout",
                "startup_timeout",
                "run_until_step",
                "clock_period_steps",
            ):
                setattr(self, parameter.name, parameter.value)
        self._advance()  # a new run_until_step releases the gate

    # -- callbacks -----------------------------------------------------------------------------------------
    def _on_command(self, data: bytes) -> None:
        try:
            command = wire.COMMAND.decode_raw(data)
        except io.LabelError as error:
            self.get_logger().error(f"ignored a voltage command: {error}")
            return
        self._commands[command.step] = command.v_inv
        self._advance()

    def _on_reset_trip(self, _request: Trigger.Request, response: Trigger.Response) -> Trigger.Response:
        if self._stopped:
            response.success = False
            response.message = f"cannot reset: the simulation has stopped ({self._stop_reason}); restart the graph"
        else:
            response.success = True
            response.message = f"cleared: {self.plant.trip_reason}" if self.plant.tripped else "was not tripped"
            self.plant.reset_trip()
            self._publish_status(held=False)
        return response

    # -- publishing ----------------------------------------------------------------------------------------
    def _publish_status(self, held: bool) -> None:
        status = io.Status(self.plant.step_index, self.plant.time, float(held), float(self.plant.tripped),
                           self._steps_per_s)
        self._status_pub.publish(wire.STATUS.encode(status))

    def _publish_clock(self) -> None:
        nanoseconds = io.sim_time_ns(self.plant.step_index, self.ts)  # the ROS clock counts from step 0
        message = Clock()
        message.clock.sec, message.clock.nanosec = divmod(nanoseconds, 1_000_000_000)
        self._clock_pub.publish(message)

    def _report_trip(self) -> None:
        self.get_logger().error(f"tripped: {self.plant.trip_reason}")
        self._trip_pub.publish(String(data=self.plant.trip_reason))

    # -- the lockstep steps ---------------------------------------------------------------------------------
    def _held(self) -> bool:
        return self._stopped or 0 <= self.run_until_step <= self.plant.step_index

    def _on_timer(self) -> None:
        """Start once the readers and a controller have matched; then apply the start-up limit and the watchdog."""
        if not self._peers_matched:
            if not readers_matched(self, self._measurement_pub, self.min_readers):
                return
            if not self._command_sub.get_publisher_count():
                if not self._logged_waiting:
                    self.get_logger().info("waiting for a controller (a voltage command publisher)")
                    self._logged_waiting = True
                return
            self._peers_matched = True
            self.get_logger().info(f"running: ts = {self.ts * 1e6:.1f} us, bridge = {self.plant.bridge_model}")
            self._advance()
            return
        if self._stopped:
            return
        lost = self._controller_lost()
        if self._held() or self._published != self.plant.step_index or self.plant.step_index == 0:
            return  # not waiting for a command
        waited = time.monotonic() - self._waiting_since
        wanted = self.plant.step_index - 1
        if not self._commanded:
            if lost and waited > self.watchdog_timeout:
                self._fail_startup(f"the controller went (a voltage-command publisher unmatched) before it sent "
                                   f"the command of step {wanted}")
            elif waited > self.startup_timeout:
                self._fail_startup(f"no voltage command for step {wanted} within {self.startup_timeout:g} s (wall "
                                   "clock, startup_timeout) of the release, although a controller is matched")
        elif waited > self.watchdog_timeout:
            if lost:
                self._trip_watchdog(f"watchdog: no voltage command for step {wanted} within "
                                    f"{self.watchdog_timeout:g} s (wall clock) and a controller has gone (a "
                                    "voltage-command publisher unmatched: its node ended or lost DDS liveliness)")
            elif self._slow_reported_at != wanted:
                self._slow_reported_at = wanted
                self.get_logger().info(
                    f"the command of step {wanted} is {waited:.1f} s late; every controller is still matched (slow, "
                    "not dead), so the plant waits")

    def _controller_lost(self) -> bool:
        """Return True while a voltage-command publisher matched before has gone and the plant has not moved on.

        Once commands come again after a loss (another controller took over), the publishers left are the new
        baseline.
        """
        count = self._command_sub.get_publisher_count()
        step = self.plant.step_index
        if count >= self._command_publishers:
            self._command_publishers, self._lost_at_step = count, -1
        elif self._lost_at_step < 0:
            # The step the commands in hand reach (command j drives [t_{j+1}, t_{j+2})): beyond it, only a command
            # received after the loss can take the plant.
            self._lost_at_step = max(self._commands) + 2 if self._commands else step
        elif step > self._lost_at_step:
            self._command_publishers, self._lost_at_step = count, -1
        return self._lost_at_step >= 0

    def _fail_startup(self, why: str) -> None:
        """Stop for good before the bridge ever ran, saying why on the trip-reason topic (not a trip)."""
        self._stop_reason = f"{io.STARTUP_FAILED}: {why}"
        self._stopped = True
        self.get_logger().error(self._stop_reason)
        self._trip_pub.publish(String(data=self._stop_reason))
        self._advance()  # reports the hold

    def _trip_watchdog(self, reason: str) -> None:
        """Trip the bridge and stop for good: the controller is gone."""
        plant = self.plant
        plant.trip(reason)
        self._stop_reason = reason
        self._stopped = True
        plant.advance(0.0)
        self._report_trip()
        # One more sample so subscribers see tripped = 1, then hold for good.
        self._publish_measurement(wire.MEASUREMENT.serialize(plant.measure()))
        self._published = plant.step_index
        if plant.step_index % self.clock_period_steps == 0:
            self._publish_clock()
        self._advance()

    def _advance(self) -> None:
        """Step while the commands allow: publish each step's measurement, integrate with the previous command."""
        if not self._peers_matched:
            return
        plant, commands = self.plant, self._commands
        while True:
            if self._held():
                if not self._held_reported:
                    self._publish_clock()
                    self._publish_status(held=True)
                    self._held_reported = True
                self._window_start, self._window_steps = time.monotonic(), 0
                return
            if self._held_reported:
                self._publish_status(held=False)
                self._held_reported = False
            step = plant.step_index
            if self._published < step:
                self._publish_measurement(wire.MEASUREMENT.serialize(plant.measure()))
                self._published = step
                self._waiting_since = time.monotonic()
            command = 0.0
            if step > 0:
                wanted = step - 1
                if wanted not in commands:
                    return  # the command callback comes back here
                command = commands.pop(wanted)
                self._commanded = True
                if commands:  # only after a duplicate or late command: drop what can no longer be used
                    for stale in [s for s in commands if s < wanted]:
                        del commands[stale]
            was_tripped = plant.tripped
            plant.advance(command)
            if plant.tripped and not was_tripped:
                self._report_trip()
            if plant.step_index % self.clock_period_steps == 0:
                self._publish_clock()
            self._window_steps += 1
            if self._window_steps == 2000:
                now = time.monotonic()
                self._steps_per_s = self._window_steps / (now - self._window_start)
                self._window_start, self._window_steps = now, 0


def main(args: list[str] | None = None) -> int:
    """Run the inverter_plant node until Ctrl-C or shutdown; return the exit code (2: it could not be built)."""
    return run_nodes([PlantNode], NODE_NAME, args)

if __name__ == "__main__":
    sys.exit(main())
