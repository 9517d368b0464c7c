"""``controller_node --node NAME``: the one controller node, running any registered preset of node NAME.

The node named NAME (``hinf_controller``, ``pr_baseline``, or the node a third party's preset names) runs the preset
of its read-only ``preset`` parameter (:mod:`gfvsi_common.registry`; default: the node's first preset by name), built
by the preset's factory for the system file (``system_file``) from its tuning file (the preset's file parameter, e.g.
``design_file`` or ``gains_file``; empty: the file it ships) with the node's options (e.g. hinf's ``backend``).
Commands carry the preset's ``command_id``. The buffering, the ``active`` swap, readiness and the per-step loop are
:class:`gfvsi_common.controller_node.ControllerNode`'s. What the factory warns about (e.g. a file that records no
plant) is logged as a warning.

``ros2 run gfvsi_bringup controller_node --node hinf_controller --ros-args --params-file hinf_controller.params.yaml``
"""

from __future__ import annotations

import argparse
import functools
import sys
import warnings
from pathlib import Path

from rcl_interfaces.msg import ParameterType

from gfvsi_common import registry
from gfvsi_common.controller_node import ControllerNode
from gfvsi_common.descriptors import describe
from gfvsi_common.lockstep import run_nodes
from inverter_plant import load_parameters

__all__ = ["ControllerPresetNode", "main"]

_STRING = ParameterType.PARAMETER_STRING


class ControllerPresetNode(ControllerNode):
    """The controller node ``node_name``, running one of its registered presets; see the module docstring.

    Raises
    ------
    ValueError
        No preset runs on ``node_name``, ``preset`` is not one of its presets, or the controller cannot be built
        (its file, an option).
    """

    def configure(self) -> None:
        """Declare ``preset``, the system and tuning files and the options; build the preset's controller."""
        rows = registry.node_presets(self.get_name())
        if not rows:
            nodes = sorted({row.node for row in registry.rows()})
            raise ValueError(f"no controller preset runs on node {self.get_name()!r}; controller nodes are {nodes}")
        names = [row.name for row in rows]
        preset: str = self.declare_parameter("preset", names[0], describe(
            _STRING, f"the controller preset to run, one of {names}; also the command's controller id",
            read_only=True)).value
        if preset not in names:
            raise ValueError(f"parameter 'preset' must be one of {names}, got {preset!r}")
        row = registry.preset(preset)
        system_file: str = self.declare_parameter("system_file", "", describe(
            _STRING, "the inverter's system file (config/system.yaml format); empty: the shipped one",
            read_only=True)).value
        given: str = self.declare_parameter(row.file_parameter, "", describe(
            _STRING, "the preset's tuning file; empty: the file the preset ships", read_only=True)).value
        options: dict[str, str] = {
            option.name: self.declare_parameter(option.name, option.default, describe(
                _STRING, option.description + (f" {list(option.choices)}" if option.choices else ""),
                read_only=True)).value
            for option in row.options}
        params = load_parameters(system_file or None)
        file = Path(given) if given else row.shipped_file(Path(system_file) if system_file else params)
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            self.controller = row.build(params, file, **options)
        for warning in caught:
            self.get_logger().warning(str(warning.message))
        self.controller_id = float(row.command_id)
        self.v_limit = params.v_dc
        shown = "".join(f", {name} {value}" for name, value in options.items())
        self.get_logger().info(
            f"{preset}: {row.file_parameter} {file}, {type(self.controller).__name__} reading "
            f"{list(self.controller.inputs)}{shown}; "
            f"{'active' if self.active else 'inactive (tracking)'}")


def main(args: list[str] | None = None) -> int:
    """Run ``controller_node --node NAME [--ros-args ...]``; return the exit code (2: it could not be built)."""
    argv = list(sys.argv if args is None else args)
    own = argv[1:argv.index("--ros-args")] if "--ros-args" in argv else argv[1:]
    parser = argparse.ArgumentParser(
        prog="controller_node", description="Run the controller node NAME with one of its registered presets "
        "(parameter 'preset') on the lockstep loop, until SIGINT/SIGTERM.",
        epilog=f"Controller nodes: {', '.join(sorted({row.node for row in registry.rows()}))}.")
    parser.add_argument("--node", required=True, help="the node's name, which its presets' registry rows give")
    node = parser.parse_args(own).node
    return run_nodes([functools.partial(ControllerPresetNode, node)], node, argv)


if __name__ == "__main__":
    sys.exit(main())
