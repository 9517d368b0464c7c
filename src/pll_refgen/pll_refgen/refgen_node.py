"""The reference node: SOGI-SRF-PLL on ``v_pcc`` and the current reference from the P/Q set-point.

For every ``inverter/measurement`` of step k it steps :class:`SogiPll` with that sample's ``v_pcc`` and publishes
one ``inverter/current_reference`` labelled step k + 1 (the graph's timing: the reference for step k + 1 is made
from the samples of step k, the phase advanced by ``2 pi f Ts``), so a controller working on step k + 1 never waits
for it. Step 0 has no reference; controllers treat it as zero. A callback node (see :mod:`gfvsi_common.lockstep`): the
first reference waits until ``min_readers`` readers have matched.

Fields: ``step`` = k + 1, ``t`` = t_k + Ts in s, ``i_ref`` in A, ``theta`` = the PLL phase predicted for step
k + 1 in rad [0, 2 pi), ``v_rms`` in V and ``freq`` in Hz (the PLL estimates from the sample of step k).
"""

from __future__ import annotations

import sys
from typing import Any

from rcl_interfaces.msg import ParameterType, SetParametersResult
from rclpy.node import Node
from rclpy.parameter import Parameter
from std_msgs.msg import Float64MultiArray

from gfvsi_common.descriptors import describe, integer_range
from gfvsi_common.lockstep import IDLE_S, fast_subscriptions, raw_publish, readers_matched, run_nodes
from gfvsi_interfaces import schema as io
from gfvsi_interfaces import wire
from inverter_plant import load_parameters

from .config import config_from_dict, load_config
from .reference import ReferenceGenerator, SetpointError
from .sogi_pll import SogiPll

NODE_NAME = io.REFGEN_NODE

_DOUBLE, _INT, _STRING = ParameterType.PARAMETER_DOUBLE, ParameterType.PARAMETER_INTEGER, ParameterType.PARAMETER_STRING

_TUNING = (
    ("pll", "k", "SOGI gain (sqrt(2): damping 0.707)"),
    ("pll", "settling_time", "2 % settling time of the linearised PLL, s (sets kp = 8/t_s)"),
    ("pll", "damping", "damping ratio of the linearised PLL (sets ki)"),
    ("reference", "current_limit_pu", "largest set-point current amplitude at nominal voltage, x rated peak"),
)


class RefgenNode(Node):
    """rclpy wrapper of :class:`SogiPll` and :class:`ReferenceGenerator`; see the module docstring."""

    def __init__(self, **kwargs: Any) -> None:
        super().__init__(NODE_NAME, **kwargs)
        system_file = self.declare_parameter(
            "system_file", "",
            describe(_STRING, "the inverter's system file (config/system.yaml format); empty: the shipped one",
                     read_only=True),
        ).value
        pll_file = self.declare_parameter(
            "pll_file", "",
            describe(_STRING, "YAML with the PLL and reference settings; empty: the shipped file", read_only=True),
        ).value
        params = load_parameters(system_file or None)
        config = load_config(pll_file or None)
        # Gains and limits: start-up parameters (read-only) whose defaults are the YAML's values, validated by the
        # same loader as the file (whose ranges are open intervals: no static range is declared).
        settings = config.model_dump()
        for section, name, text in _TUNING:
            settings[section][name] = self.declare_parameter(
                name, settings[section][name], describe(_DOUBLE, text, read_only=True)
            ).value
        config = config_from_dict(settings, where=f"{NODE_NAME} parameters", by_name=True)
        self.ts = params.ts
        self.pll = SogiPll.from_settings(config.pll, params.ts, params.f0, params.v_rms)
        self.reference = ReferenceGenerator(params, config.reference)
        self.min_readers = self.declare_parameter(
            "min_readers", 1, describe(_INT, "publish the first reference only once this many readers have matched",
                                       read_only=True, value_range=integer_range(0))
        ).value
        # The set-point's limit is a circle, sqrt(p_ref^2 + q_ref^2) <= S_max: checked across both, not a range.
        p_ref = self.declare_parameter(
            "p_ref", 0.0, describe(_DOUBLE, "active-power set-point, W (> 0: delivered to the grid)")
        ).value
        q_ref = self.declare_parameter(
            "q_ref", 0.0, describe(_DOUBLE, "reactive-power set-point, var (> 0: current lags the voltage)")
        ).value
        self.reference.set_power(p_ref, q_ref)
        self.add_on_set_parameters_callback(self._validate_parameters)
        self.add_post_set_parameters_callback(self._apply_parameters)

        self._publisher = self.create_publisher(Float64MultiArray, io.REFERENCE_TOPIC, wire.STEP_QOS)
        self._pending: list[io.Measurement] = []
        self._subscription = self.create_subscription(
            Float64MultiArray, io.MEASUREMENT_TOPIC, self._on_measurement, wire.STEP_QOS, raw=True
        )
        fast_subscriptions(self, [self._subscription])
        self._readers_matched = False
        self._matching_timer = self.create_timer(IDLE_S, self._check_readers)

    # -- parameters ----------------------------------------------------------------------------------------
    def _setpoint_after(self, parameters: list[Parameter]) -> tuple[float, float]:
        """Return the (p_ref, q_ref) in force once ``parameters`` are applied."""
        values = {"p_ref": self.reference.p_ref, "q_ref": self.reference.q_ref}
        for parameter in parameters:
            if parameter.name in values:
                values[parameter.name] = parameter.value
        return values["p_ref"], values["q_ref"]

    def _validate_parameters(self, parameters: list[Parameter]) -> SetParametersResult:
        try:
            self.reference.check_power(*self._setpoint_after(parameters))
        except (SetpointError, TypeError) as error:
            return SetParametersResult(successful=False, reason=str(error))
        return SetParametersResult(successful=True)

    def _apply_parameters(self, parameters: list[Parameter]) -> None:
        self.reference.set_power(*self._setpoint_after(parameters))

    # -- the per-step path ---------------------------------------------------------------------------------
    def _on_measurement(self, data: bytes) -> None:
        try:
            self._pending.append(wire.MEASUREMENT.decode_raw(data))
        except io.LabelError as error:
            self.get_logger().error(f"ignored a measurement: {error}")
            return
        if self._readers_matched:
            self._answer_pending()

    def _check_readers(self) -> None:
        if readers_matched(self, self._publisher, self.min_readers):
            self._readers_matched = True
            self._matching_timer.cancel()
            self._answer_pending()

    def _answer_pending(self) -> int:
        """Step the PLL with every queued sample and publish its reference; returns how many were published."""
        step_pll, publish = self.pll.step, raw_publish(self._publisher)
        reference = self.reference
        for sample in self._pending:
            theta, v_rms, freq = step_pll(sample.v_pcc)
            record = io.Reference(sample.step + 1, sample.t + self.ts, reference.i_ref_next(theta, v_rms, freq),
                                  reference.theta_next(theta, freq), v_rms, freq)
            publish(wire.REFERENCE.serialize(record))
        answered = len(self._pending)
        self._pending.clear()
        return answered


def main(args: list[str] | None = None) -> int:
    """Run the pll_refgen node until Ctrl-C or shutdown; return the exit code (2: it could not be built)."""
    return run_nodes([RefgenNode], NODE_NAME, args)

if __name__ == "__main__":
    sys.exit(main())
