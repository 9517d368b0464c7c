"""Run a scenario through the node graph and record it (MCAP bag, scenario.yaml, parameters).

``ros2 launch gfvsi_bringup scenario.launch.py scenario:=case4_weak_grid.yaml controller:=hinf out:=runs/x``
"""

from gfvsi_bringup.launch_graph import generate


def generate_launch_description():
    """Return the scenario runner's launch description, with the launch arguments."""
    return generate()
