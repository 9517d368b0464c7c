"""Model-based current controllers on the sampled LCL model: deadbeat and constrained MPC, ROS-free.

:mod:`.model` builds the prediction model from the system file (the filter, the computation delay, the PCC voltage
and the reference as exosystems); :mod:`.deadbeat` and :mod:`.mpc` are two feedbacks on its error system.
"""

from .deadbeat import DeadbeatController, DeadbeatTuning
from .mpc import MpcController, MpcTuning

__all__ = ["DeadbeatController", "DeadbeatTuning", "MpcController", "MpcTuning"]
