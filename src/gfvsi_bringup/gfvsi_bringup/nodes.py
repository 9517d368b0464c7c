"""Which node runs which code: one table for the runner, the launch files and the tests.

Node names come from :mod:`gfvsi_interfaces.schema` (scenario events and parameters address nodes by them); each
preset of a controller package runs on its package's node. Each node's package ships its parameters at their
defaults in ``config/<node name>.params.yaml`` (``--ros-args --params-file``).
"""

from __future__ import annotations

import importlib
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Literal

from gfvsi_common.config import shipped_config
from gfvsi_interfaces import schema as io
from hinf_controller.design_file import PRESETS as HINF_PRESETS
from pr_baseline.gains import PRESETS as PR_PRESETS

__all__ = ["CONTROLLER_NODES", "NODES", "PRESETS", "NodeSpec", "Preset"]


@dataclass(frozen=True)
class NodeSpec:
    """A node of the graph: its name, package, executable, that executable's module and the node's class in it.

    ``composed`` builds several node classes in one process.
    """

    name: str
    package: str
    executable: str
    module: str
    node_class: str

    def load(self) -> type:
        """Import the node's class (rclpy and the node's algorithms load only here)."""
        node_class: type = getattr(importlib.import_module(self.module), self.node_class)
        return node_class

    @property
    def params_file(self) -> Path:
        """The package's params file for this node (standard ``ros__parameters`` format, every parameter)."""
        return shipped_config(self.package, f"{self.name}.params.yaml")


NODES = {
    spec.name: spec
    for spec in (
        NodeSpec(io.PLANT_NODE, "inverter_plant", "plant_node", "inverter_plant.plant_node", "PlantNode"),
        NodeSpec(io.REFGEN_NODE, "pll_refgen", "refgen_node", "pll_refgen.refgen_node", "RefgenNode"),
        NodeSpec(io.HINF_NODE, "hinf_controller", "hinf_node", "hinf_controller.hinf_node", "HinfNode"),
        NodeSpec(io.PR_NODE, "pr_baseline", "pr_node", "pr_baseline.pr_node", "PrNode"),
        NodeSpec(io.RECORDER_NODE, "gfvsi_bringup", "recorder", "gfvsi_bringup.recorder", "BagRecorder"),
    )
}
#: controller preset -> the name of the node that runs it
CONTROLLER_NODES = {preset: io.HINF_NODE for preset in HINF_PRESETS} | {preset: io.PR_NODE for preset in PR_PRESETS}
PRESETS = tuple(CONTROLLER_NODES)
# A preset's name, checked against PRESETS by pydantic; computed from the tables above, so a type checker sees str.
if TYPE_CHECKING:
    Preset = str
else:
    Preset = Literal[PRESETS]
