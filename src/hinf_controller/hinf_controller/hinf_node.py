"""The H-infinity controller node: the design file's discrete controller on the lockstep loop.

``v_inv = K(z) u`` with ``u`` the design's inputs (``e``, ``i_ref``, ``i_inv``, ``v_pcc``) and
:class:`StateSpaceController` (saturated to +-V_dc, anti-windup); the buffering, the ``active`` swap and the loop
are :class:`gfvsi_common.controller_node.ControllerNode`'s. Parameter ``preset`` picks a shipped design
(:data:`PRESETS`): ``hinf`` the robust two-degree-of-freedom default, ``hinf_paper`` the paper's 1-DOF design.
A design with a feed-forward schedule logs each change of its running realisation with the L_Th estimate.
Parameter ``backend`` picks what computes the step: ``python`` (:class:`StateSpaceController`) or ``c``, the design
exported to C, compiled by gcc and loaded by ctypes (:mod:`.c_backend`), in ``c_real`` (float32 by default, as on
the DSP), so a scenario runs the very code a DSP would.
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

from .c_backend import BACKENDS, REALS, make_controller
from .design_file import PRESETS, default_design_path, load_design

NODE_NAME = io.HINF_NODE
_STRING = ParameterType.PARAMETER_STRING


class HinfNode(ControllerNode):
    """rclpy wrapper of :class:`StateSpaceController`; see the module docstring."""

    def __init__(self, **kwargs: Any) -> None:
        super().__init__(NODE_NAME, io.CONTROLLER_IDS["hinf"], **kwargs)

    def configure(self) -> None:
        """Load the preset's design and build the controller (before the per-step endpoints exist)."""
        preset = self.declare_preset(PRESETS, "hinf")
        system_file = self.declare_parameter("system_file", "", ParameterDescriptor(
            type=_STRING, read_only=True,
            description="the inverter's system file (config/system.yaml format); empty: the shipped one")
        ).value
        design_file = self.declare_parameter("design_file", "", ParameterDescriptor(
            type=_STRING, read_only=True,
            description="design file written by hinf_design / hinf_tune; empty: the preset's file for the "
                        "system (design_file.default_design_path)")
        ).value
        backend = self.declare_parameter("backend", "python", ParameterDescriptor(
            type=_STRING, read_only=True,
            description=f"what computes the step {list(BACKENDS)}: the Python runtime, or the design exported to C "
                        "(hinf_export_c), built by gcc into the user's cache and loaded by ctypes")
        ).value
        c_real = self.declare_parameter("c_real", "float32", ParameterDescriptor(
            type=_STRING, read_only=True,
            description=f"the C back-end's number type {list(REALS)} (float32: as on the DSP's FPU)")
        ).value
        params = load_parameters(system_file or None)
        design_file = design_file or default_design_path(preset, system_file or None)
        design = load_design(design_file, plant=params)  # refused if made for another inverter
        if design.plant is None:  # the loader refused a stamp of another inverter; none cannot be checked
            self.get_logger().warning(unstamped(design_file))
        self.controller = make_controller(design, design_file, params.v_dc, backend, c_real)
        self._weak_variant = False
        self.get_logger().info(
            f"{preset}: design {design_file}, inputs {list(design.inputs)}, order {design.order}, backend "
            f"{self.controller.backend}; {'active' if self.active else 'inactive (tracking)'}"
        )

    def compute(self, i_ref: float, sample: io.Measurement) -> float:
        """Return the design's saturated command (V) for ``sample`` and ``i_ref`` (A)."""
        v = self.controller.step(i_ref, sample.i_inv, sample.v_pcc)
        if self.controller.weak_variant != self._weak_variant:
            self._report_switch(sample.step)
        return v

    def follow(self, v_applied: float, i_ref: float, sample: io.Measurement) -> None:
        """Track the active controller's command ``v_applied`` (V), so a swap to this one is bumpless."""
        self.controller.track(v_applied, i_ref, sample.i_inv, sample.v_pcc)
        if self.controller.weak_variant != self._weak_variant:
            self._report_switch(sample.step)

    def _report_switch(self, step: int) -> None:
        self._weak_variant = self.controller.weak_variant
        l_th = self.controller.estimator.l_th_h
        estimate = "none" if l_th is None else f"{l_th * 1e3:.2f} mH"  # none only after the controller's reset
        self.get_logger().info(
            f"step {step}: {'weak' if self._weak_variant else 'stiff'}-grid feed-forward from here "
            f"(L_Th estimate {estimate})")


def main(args: list[str] | None = None) -> int:
    """Run the hinf_controller node until Ctrl-C or shutdown; return the exit code (2: it could not be built)."""
    return run_nodes([HinfNode], NODE_NAME, args)


if __name__ == "__main__":
    sys.exit(main())
