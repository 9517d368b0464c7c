"""Single-phase grid-feeding VSI with an LCL filter and a Thevenin grid (paper Fig. 1, eqs. (1)-(4)).

The model is ROS-free; :mod:`inverter_plant.plant_node` wraps it in a lockstep rclpy node. The model functions are
loaded on first use, so a node that needs only the rated values (``load_parameters``) does not import
python-control.
"""

from typing import Any

from .parameters import ParameterError, SystemParameters, load_parameters

__all__ = [
    "ParameterError",
    "SystemParameters",
    "filter_branch",
    "load_parameters",
    "resonance_frequency",
    "state_space",
    "transfer_functions",
]

_MODEL = ("filter_branch", "resonance_frequency", "state_space", "transfer_functions")


def __getattr__(name: str) -> Any:
    if name in _MODEL:
        from . import model

        return getattr(model, name)
    raise AttributeError(f"module 'inverter_plant' has no attribute {name!r}")
