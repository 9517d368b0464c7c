"""Run a scenario with the hinf preset as the only controller (the scenario's own controllers are replaced).

``ros2 launch gfvsi_bringup gfvsi_hinf.launch.py scenario:=case3.yaml``
"""

from gfvsi_bringup.launch_graph import generate


def generate_launch_description():
    """Return the scenario runner's launch description with controller:=hinf as the default."""
    return generate("hinf")
