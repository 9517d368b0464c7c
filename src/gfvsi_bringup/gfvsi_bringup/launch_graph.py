"""A whole scenario as a ROS 2 launch description: the graph, the events and the recording (``ros2 launch``).

A scenario is driven by :mod:`gfvsi_bringup.runner`, which starts the nodes, gates simulated time at every event and
records the bag, so the launch description runs the installed ``run_scenario`` executable with the launch
arguments. :func:`scenario_processes` says what it runs; the launch and launch_ros packages are not on PyPI, so they
are imported only when a launch file calls :func:`generate`, and the tests execute :func:`scenario_processes`
itself.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from .scenario import resolve_scenario

__all__ = ["ARGUMENTS", "LaunchProcess", "generate", "scenario_processes"]

PACKAGE = "gfvsi_bringup"
EXECUTABLE = "run_scenario"
#: launch argument -> (default, description); an empty default leaves the runner's own default.
ARGUMENTS = {
    "scenario": ("case3.yaml", "scenario YAML: a path, or a file name in gfvsi_bringup's scenarios/"),
    "controller": ("", "a registered preset replacing the scenario's controller(s), e.g. hinf or pr"),
    "out": ("", "run directory (default: runs/<timestamp>-<scenario>-<controller>)"),
    "bridge": ("averaged", "bridge model: averaged or switched"),
    "namespace": ("", "ROS namespace of the whole graph, e.g. /inv1"),
    "composed": ("false", "true: every node in one process on one lockstep executor (faster, the same bag)"),
}


@dataclass(frozen=True)
class LaunchProcess:
    """One process of the launch description: ``executable`` of ``package`` with ``arguments``."""

    package: str
    executable: str
    arguments: tuple[str, ...]


def scenario_processes(scenario: str, controller: str = "", out: str = "", bridge: str = "averaged",
                       namespace: str = "", composed: str = "false") -> list[LaunchProcess]:
    """Return the processes that run ``scenario`` with recording (the values of :data:`ARGUMENTS`).

    Raises ``ValueError`` if ``composed`` is not ``true`` or ``false``.
    """
    if composed.lower() not in ("true", "false"):
        raise ValueError(f"composed:= must be true or false, got {composed!r}")
    arguments = [str(resolve_scenario(scenario)), "--bridge", bridge]
    for flag, value in (("--controller", controller), ("--out", out), ("--namespace", namespace)):
        if value:
            arguments += [flag, value]
    if composed.lower() == "true":
        arguments.append("--composed")
    return [LaunchProcess(PACKAGE, EXECUTABLE, tuple(arguments))]


def generate(controller: str = "") -> Any:
    """Build a ``LaunchDescription`` running a scenario; ``controller`` defaults the ``controller`` argument."""
    from launch import LaunchDescription
    from launch.actions import DeclareLaunchArgument, OpaqueFunction
    from launch.substitutions import LaunchConfiguration
    from launch_ros.actions import Node

    def processes(context: Any) -> list[Any]:
        values = {name: LaunchConfiguration(name).perform(context) for name in ARGUMENTS}
        return [Node(package=p.package, executable=p.executable, arguments=list(p.arguments), output="screen")
                for p in scenario_processes(**values)]

    defaults = {**{name: default for name, (default, _) in ARGUMENTS.items()}, **({"controller": controller}
                                                                                   if controller else {})}
    return LaunchDescription([
        *(DeclareLaunchArgument(name, default_value=defaults[name], description=text)
          for name, (_, text) in ARGUMENTS.items()),
        OpaqueFunction(function=processes),
    ])
