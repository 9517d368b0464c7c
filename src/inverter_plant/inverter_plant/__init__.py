"""Single-phase grid-feeding VSI with an LCL filter and a Thevenin grid (paper Fig. 1, eqs. (1)-(4)).

The model is ROS-free; :mod:`inverter_plant.plant_node` wraps it in a lockstep rclpy node.
"""

from .model import resonance_frequency, state_space, transfer_functions
from .parameters import ParameterError, SystemParameters, load_parameters

__all__ = [
    "ParameterError",
    "SystemParameters",
    "load_parameters",
    "resonance_frequency",
    "state_space",
    "transfer_functions",
]
