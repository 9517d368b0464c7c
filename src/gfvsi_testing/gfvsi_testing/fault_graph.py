"""A composed graph with a faulty controller, for the tests.

The recorder, the plant and the proportional controller in one process on one lockstep executor
(``gfvsi_common.lockstep.run_nodes``, as ``composed`` runs them). ``-p fail_at_step:=N`` makes the controller raise
at step N; the process must then name the node, close the bag and exit with code 1.
"""

from __future__ import annotations

import sys

from gfvsi_bringup.recorder import BagRecorder
from gfvsi_common.lockstep import run_nodes
from inverter_plant.plant_node import PlantNode

from .proportional_controller import ProportionalController


def main(args: list[str] | None = None) -> int:
    """Run the three nodes until the fault, SIGINT or SIGTERM; return the exit code."""
    argv = sys.argv if args is None else args
    return run_nodes([BagRecorder, PlantNode, ProportionalController], "fault_graph", argv)


if __name__ == "__main__":
    sys.exit(main())
