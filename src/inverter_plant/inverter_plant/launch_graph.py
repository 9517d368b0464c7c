"""The node graph as a ROS 2 launch description, for users with a full ROS install (``ros2 launch``).

The same nodes the scenario runner starts, with the ``initial`` parameters of a scenario YAML. The launch and
launch_ros packages are not on PyPI, so they are imported only when a launch file calls :func:`generate`.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import yaml

# (package, executable, node name) of each node; the controller is chosen per launch file.
NODES = {
    "plant": ("inverter_plant", "plant_node", "inverter_plant"),
    "refgen": ("pll_refgen", "refgen_node", "pll_refgen"),
    "hinf": ("hinf_controller", "hinf_node", "hinf_controller"),
    "pr": ("pr_baseline", "pr_node", "pr_baseline"),
}


def initial_parameters(scenario_file: str | Path) -> dict[str, dict[str, Any]]:
    """node name -> parameters of the scenario's ``initial`` section."""
    data = yaml.safe_load(Path(scenario_file).read_text()) or {}
    return {str(node): dict(values) for node, values in (data.get("initial") or {}).items()}


def generate(controller: str) -> Any:
    """A ``LaunchDescription`` with the plant, pll_refgen and ``controller`` ('hinf' or 'pr'); the launch argument
    ``scenario`` names the YAML whose ``initial`` parameters the nodes start with."""
    from launch import LaunchDescription
    from launch.actions import DeclareLaunchArgument, OpaqueFunction
    from launch.substitutions import LaunchConfiguration
    from launch_ros.actions import Node

    def nodes(context: Any) -> list[Any]:
        scenario = LaunchConfiguration("scenario").perform(context)
        initial = initial_parameters(scenario) if scenario else {}
        return [
            Node(package=package, executable=executable, name=name, output="screen",
                 parameters=[initial.get(name, {})])
            for package, executable, name in (NODES["plant"], NODES["refgen"], NODES[controller])
        ]

    return LaunchDescription([
        DeclareLaunchArgument("scenario", default_value="", description="scenario YAML with the initial parameters"),
        OpaqueFunction(function=nodes),
    ])
