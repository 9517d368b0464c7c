"""The H-infinity controller node: the design file's discrete controller on the lockstep loop.

``v_inv = K(z) u`` with ``u`` the design's inputs (``e``, ``i_ref``, ``i_inv``, ``v_pcc``) and
:class:`StateSpaceController` (saturated to +-V_dc, anti-windup); the buffering, the ``active`` swap and the loop
are :class:`inverter_plant.controller_node.ControllerNode`'s. Parameter ``preset`` picks a shipped design
(:data:`PRESETS`): ``hinf`` the robust two-degree-of-freedom default, ``hinf_paper`` the paper's 1-DOF design.
"""

from __future__ import annotations

import sys
from typing import Any

from rcl_interfaces.msg import ParameterDescriptor, ParameterType

from inverter_plant import interfaces as io
from inverter_plant import load_parameters
from inverter_plant.controller_node import ControllerNode
from inverter_plant.lockstep import run_node
from inverter_plant.simulator import MEASUREMENT_FIELDS

from .design_file import PRESETS, default_design_path, load_design
from .runtime import StateSpaceController

NODE_NAME = "hinf_controller"
_STRING = ParameterType.PARAMETER_STRING
_I_INV, _V_PCC = MEASUREMENT_FIELDS.index("i_inv"), MEASUREMENT_FIELDS.index("v_pcc")


class HinfNode(ControllerNode):
    """rclpy wrapper of :class:`StateSpaceController`; see the module docstring."""

    def __init__(self, **kwargs: Any) -> None:
        super().__init__(NODE_NAME, io.CONTROLLER_IDS["hinf"], **kwargs)
        preset = self.declare_preset(PRESETS, "hinf")
        system_file = self.declare_parameter("system_file", "", ParameterDescriptor(
            type=_STRING, read_only=True, description="YAML with the Table I parameters; empty: the shipped file")
        ).value
        design_file = self.declare_parameter("design_file", "", ParameterDescriptor(
            type=_STRING, read_only=True,
            description="design file written by hinf_design / hinf_tune; empty: the preset's shipped file")
        ).value
        params = load_parameters(system_file or None)
        design_file = design_file or default_design_path(preset)
        design = load_design(design_file, expected_ts=params.ts)
        self.controller = StateSpaceController(design, v_limit=params.v_dc)
        self.get_logger().info(
            f"{preset}: design {design_file}, inputs {list(design.inputs)}, order {design.order}, backend "
            f"{self.controller.backend}; {'active' if self.active else 'inactive (tracking)'}"
        )

    def compute(self, i_ref: float, sample: tuple[float, ...]) -> float:
        return self.controller.step(i_ref, sample[_I_INV], sample[_V_PCC])

    def follow(self, v_applied: float, i_ref: float, sample: tuple[float, ...]) -> None:
        self.controller.track(v_applied, i_ref, sample[_I_INV], sample[_V_PCC])


def main(args: list[str] | None = None) -> int:
    return run_node(HinfNode, NODE_NAME, args)


if __name__ == "__main__":
    sys.exit(main())
