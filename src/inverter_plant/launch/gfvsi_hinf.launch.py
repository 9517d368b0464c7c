"""The gfvsi graph with the H-infinity controller.

`ros2 launch inverter_plant gfvsi_hinf.launch.py scenario:=<yaml>`
"""

from inverter_plant.launch_graph import generate


def generate_launch_description():
    return generate("hinf")
