"""PR current controller with harmonic compensators and PCC voltage feed-forward: design helper and runtime node.

The algorithms are ROS-free: :mod:`.resonator` (resonators and their discretisation), :mod:`.gains`
(``config/pr.yaml``), :mod:`.controller` (the per-step controller),
:mod:`.loop` (discrete loop analysis), :mod:`.design` (design helper)
and :mod:`.design_cli` (the ``pr_design`` command).
"""

from .controller import PRController, feedback_controller, linear_law
from .gains import GainsError, PRGains, load_gains

__all__ = ["GainsError", "PRController", "PRGains", "feedback_controller", "linear_law", "load_gains"]
