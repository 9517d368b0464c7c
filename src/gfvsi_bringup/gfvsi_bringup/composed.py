"""``composed``: several nodes of the graph in one process, on one lockstep executor (``run_scenario --composed``).

``composed --nodes bag_recorder,inverter_plant,pll_refgen,hinf_controller --ros-args --params-file F`` builds each
named node (``gfvsi_bringup.nodes.NODES``) in this process and runs them all on one
:class:`gfvsi_common.lockstep.LockstepExecutor`, one thread: the messages between them still go over the ROS topics
(DDS), so parameters, services, the recorder and every other reader see the same graph as with one process per
node, without a process switch per message. Per-node parameters come from the params file, each under the node's
full name (``/inverter_plant:`` or ``/inv1/inverter_plant:``); a ``-p`` would reach every node.
"""

from __future__ import annotations

import argparse
import sys

from gfvsi_common.lockstep import non_ros_args, run_nodes

from .nodes import NODES

__all__ = ["main"]


def main(args: list[str] | None = None) -> int:
    """Run the ``composed`` executable; return the exit code (2: bad arguments, or a node could not be built)."""
    argv = sys.argv if args is None else args
    parser = argparse.ArgumentParser(
        prog="composed",
        description="Run several gfvsi graph nodes in one process on one lockstep executor, until SIGINT/SIGTERM.",
        epilog=f"Nodes: {', '.join(NODES)}. ROS arguments follow --ros-args, e.g. --params-file with a section per "
        "node (its full name) and -r __ns:=/inv1 for the whole process.",
    )
    parser.add_argument("--nodes", required=True, help="comma-separated node names, e.g. inverter_plant,pll_refgen")
    names = parser.parse_args(non_ros_args(argv, "composed")).nodes.split(",")
    unknown = [name for name in names if name not in NODES]
    if unknown or len(set(names)) != len(names):
        parser.error(f"--nodes: {unknown or 'a repeated name'} in {names}; nodes are {list(NODES)}")
    return run_nodes([NODES[name].load() for name in names], "composed", argv)


if __name__ == "__main__":
    sys.exit(main())
