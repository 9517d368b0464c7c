"""Run a scenario with the pr preset as the only controller (the scenario's own controllers are replaced).

``ros2 launch gfvsi_bringup gfvsi_pr.launch.py scenario:=case3.yaml``
"""

from gfvsi_bringup.launch_graph import generate


def generate_launch_description():
    """Return the scenario runner's launch description with controller:=pr as the default."""
    return generate("pr")
