"""Which node runs which code: one table for the runner, the launch files and the tests.

Node names come from :mod:`gfvsi_interfaces.schema` (scenario events and parameters address nodes by them) and, for
the controller nodes, from the controller registry (:mod:`gfvsi_common.registry`): every node a registered preset
names is run by :mod:`gfvsi_bringup.controller_node`. Each node's package ships its parameters at their defaults in
``config/<node name>.params.yaml`` (``--ros-args --params-file``); a controller node's is in the package its presets
come from (that of their factory).
"""

from __future__ import annotations

import functools
import importlib
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Literal

from gfvsi_common import registry
from gfvsi_common.config import shipped_config
from gfvsi_interfaces import schema as io

if TYPE_CHECKING:
    from rclpy.node import Node

__all__ = ["CONTROLLER_NODES", "NODES", "PRESETS", "NodeSpec", "Preset"]


@dataclass(frozen=True)
class NodeSpec:
    """A node of the graph: its name, package, executable, that executable's module and the node's class in it.

    ``arguments`` are the executable's own (before ``--ros-args``); a node whose class takes the node's name
    (``named``, the controller node) gets ``--node <name>``. ``config_package`` holds its params file (default: its
    package).
    """

    name: str
    package: str
    executable: str
    module: str
    node_class: str
    named: bool = False
    config_package: str = ""

    @property
    def arguments(self) -> tuple[str, ...]:
        """The executable's arguments before ``--ros-args``."""
        return ("--node", self.name) if self.named else ()

    def load(self) -> Callable[..., Node]:
        """Import the node's class (rclpy and the node's algorithms load only here); return what builds the node."""
        node_class: Callable[..., Node] = getattr(importlib.import_module(self.module), self.node_class)
        return functools.partial(node_class, self.name) if self.named else node_class

    @property
    def params_file(self) -> Path:
        """The package's params file for this node (standard ``ros__parameters`` format, every parameter)."""
        return shipped_config(self.config_package or self.package, f"{self.name}.params.yaml")


def _controller_node(name: str) -> NodeSpec:
    factory = registry.node_presets(name)[0].factory
    return NodeSpec(name, "gfvsi_bringup", "controller_node", "gfvsi_bringup.controller_node", "ControllerPresetNode",
                    named=True, config_package=factory.__module__.split(".")[0])


#: controller preset -> the name of the node that runs it
CONTROLLER_NODES = {row.name: row.node for row in registry.rows()}
NODES = {
    spec.name: spec
    for spec in (
        NodeSpec(io.PLANT_NODE, "inverter_plant", "plant_node", "inverter_plant.plant_node", "PlantNode"),
        NodeSpec(io.REFGEN_NODE, "pll_refgen", "refgen_node", "pll_refgen.refgen_node", "RefgenNode"),
        *(_controller_node(name) for name in dict.fromkeys(CONTROLLER_NODES.values())),
        NodeSpec(io.RECORDER_NODE, "gfvsi_bringup", "recorder", "gfvsi_bringup.recorder", "BagRecorder"),
    )
}
PRESETS = tuple(CONTROLLER_NODES)
# A preset's name, checked against PRESETS by pydantic; computed from the registry, so a type checker sees str.
if TYPE_CHECKING:
    Preset = str
else:
    Preset = Literal[PRESETS]
