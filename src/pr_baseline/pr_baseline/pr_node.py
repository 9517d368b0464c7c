"""The PR baseline controller node: :class:`PRController` with the gains file on the lockstep loop.

``v_inv = C(z) (i_ref - i_inv) + v_pcc - k_ad (i_l - i_inv)`` (PCC voltage feed-forward and capacitor-current active
damping from the same measurement; saturated to +-V_dc, anti-windup); the buffering, the ``active`` swap and the
loop are :class:`gfvsi_common.controller_node.ControllerNode`'s. Parameter ``preset`` picks shipped gains
(:data:`pr_baseline.gains.PRESETS`): ``pr`` with active damping, ``pr_paper`` the paper's recipe without it,
``pr_paper_il`` the paper's recipe on the inverter-side current (the error then is
``i_ref + C_f dv_pcc/dt - i_l``, :mod:`pr_baseline.controller`).
"""

from __future__ import annotations

import sys
from typing import Any

from rcl_interfaces.msg import ParameterDescriptor, ParameterType

from gfvsi_common.controller_node import ControllerNode
from gfvsi_common.lockstep import run_nodes
from gfvsi_interfaces import schema as io
from inverter_plant import load_parameters
from inverter_plant.identity import unstamped

from .controller import PRController
from .gains import PRESETS, default_gains_path, load_gains

NODE_NAME = io.PR_NODE
_STRING = ParameterType.PARAMETER_STRING


class PrNode(ControllerNode):
    """rclpy wrapper of :class:`PRController`; see the module docstring."""

    def __init__(self, **kwargs: Any) -> None:
        super().__init__(NODE_NAME, io.CONTROLLER_IDS["pr"], **kwargs)

    def configure(self) -> None:
        """Load the preset's gains and build the controller (before the per-step endpoints exist)."""
        preset = self.declare_preset(PRESETS, "pr")
        system_file = self.declare_parameter("system_file", "", ParameterDescriptor(
            type=_STRING, read_only=True,
            description="the inverter's system file (config/system.yaml format); empty: the shipped one")
        ).value
        gains_file = self.declare_parameter("gains_file", "", ParameterDescriptor(
            type=_STRING, read_only=True, description="YAML with the PR gains; empty: the preset's file for the system "
                                        "(gains.default_gains_path)")
        ).value
        params = load_parameters(system_file or None)
        gains_file = gains_file or str(default_gains_path(preset, system_file or None))
        gains = load_gains(gains_file, plant=params)  # refused if made for another inverter
        if gains.plant is None:  # the loader refused a stamp of another inverter; none cannot be checked
            self.get_logger().warning(unstamped(gains_file))
        self.controller = PRController(gains, params.omega0, params.ts, params.v_dc, c_f=params.c_f)
        self.get_logger().info(
            f"{preset}: gains {gains_file}: kp {self.controller.gains.kp:g} Ohm, active damping "
            f"{self.controller.gains.active_damping:g} Ohm; {'active' if self.active else 'inactive (tracking)'}"
        )

    def compute(self, i_ref: float, sample: io.Measurement) -> float:
        """Return the PR controller's saturated command (V) for ``sample`` and ``i_ref`` (A)."""
        return self.controller.step(i_ref, sample.i_inv, sample.v_pcc, sample.i_l)

    def follow(self, v_applied: float, i_ref: float, sample: io.Measurement) -> None:
        """Track the active controller's command ``v_applied`` (V), so a swap to this one is bumpless."""
        self.controller.track(v_applied, i_ref, sample.i_inv, sample.v_pcc, sample.i_l)


def main(args: list[str] | None = None) -> int:
    """Run the pr_baseline node until Ctrl-C or shutdown; return the exit code (2: it could not be built)."""
    return run_nodes([PrNode], NODE_NAME, args)


if __name__ == "__main__":
    sys.exit(main())
