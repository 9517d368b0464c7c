"""A minimal lockstep controller for smoke tests and benchmarks of the plant node.

``v_inv = v_pcc + k_p (i_ref - i_l)`` with a fixed sinusoidal ``i_ref`` in phase with the nominal grid. It feeds back
the inverter-side current ``i_l``: proportional feedback of the grid current ``i_inv`` is unstable on this LCL filter
with the one-sample delay for any useful gain (closed-loop pole radius > 1 from k_p = 0.5 V/A), while ``i_l`` feedback
with k_p = 10 V/A keeps every pole inside radius 0.98 for L_Th in [0, 0.53] mH. It answers every measurement with
one command, labelled with the measurement's step (``controller`` = -1), through the same lean wait-set path as the
real controllers.
"""

from __future__ import annotations

import math
import sys
from typing import Any

from rcl_interfaces.msg import ParameterDescriptor, ParameterType
from rclpy.node import Node
from std_msgs.msg import Float64MultiArray

from gfvsi_common.lockstep import IDLE_S, fast_subscriptions, readers_matched, run_nodes
from gfvsi_interfaces import schema as io
from gfvsi_interfaces import wire


class ProportionalController(Node):
    """Test controller ``v_inv = v_pcc + k_p (i_ref - i_l)``; see the module docstring."""

    def __init__(self, **kwargs: Any) -> None:
        super().__init__("proportional_controller", **kwargs)
        double = ParameterType.PARAMETER_DOUBLE
        self.k_p: float = self.declare_parameter(
            "k_p", 10.0, ParameterDescriptor(type=double, description="proportional gain, V/A")
        ).value
        self.i_ref_amplitude: float = self.declare_parameter(
            "i_ref_amplitude", 20.0, ParameterDescriptor(type=double, description="reference peak current, A")
        ).value
        self.frequency: float = self.declare_parameter(
            "frequency", 60.0, ParameterDescriptor(type=double, description="reference frequency, Hz")
        ).value
        self.fail_at_step = self.declare_parameter(
            "fail_at_step", -1, ParameterDescriptor(type=ParameterType.PARAMETER_INTEGER,
                                                    description="raise in the measurement callback of this step "
                                                    "(a fault for the tests); -1: never")
        ).value
        self.min_readers = self.declare_parameter(
            "min_readers", 1, ParameterDescriptor(type=ParameterType.PARAMETER_INTEGER, read_only=True,
                                                  description="publish only once this many readers have matched")
        ).value
        self._publisher = self.create_publisher(Float64MultiArray, io.COMMAND_TOPIC, wire.STEP_QOS)
        self._pending: list[io.Measurement] = []
        self._subscription = self.create_subscription(
            Float64MultiArray, io.MEASUREMENT_TOPIC, self._on_measurement, wire.STEP_QOS
        )
        fast_subscriptions(self, [self._subscription])
        self._readers_matched = False
        self.create_timer(IDLE_S, self._answer)

    def _on_measurement(self, message: Float64MultiArray) -> None:
        self._pending.append(wire.MEASUREMENT.decode(message))
        self._answer()

    def _answer(self) -> None:
        if not self._readers_matched:
            if not readers_matched(self, self._publisher, self.min_readers):
                return
            self._readers_matched = True
        for sample in self._pending:
            if sample.step == self.fail_at_step:
                raise RuntimeError(f"injected fault at step {sample.step} (fail_at_step)")
            command = io.Command(sample.step, sample.t, self.command(sample), -1.0)
            self._publisher.publish(wire.COMMAND.encode(command))
        self._pending.clear()

    def command(self, sample: io.Measurement) -> float:
        """Return the command (V): ``v_pcc`` plus ``k_p`` times the error of ``i_l`` to the sine reference at ``t``."""
        i_ref = self.i_ref_amplitude * math.sin(2.0 * math.pi * self.frequency * sample.t)
        return sample.v_pcc + self.k_p * (i_ref - sample.i_l)


def main(args: list[str] | None = None) -> int:
    """Run the test-only proportional controller node until Ctrl-C or shutdown; return the exit code."""
    return run_nodes([ProportionalController], "proportional_controller", args)

if __name__ == "__main__":
    sys.exit(main())
