"""SOGI-SRF-PLL and the current-reference generator (P/Q set-points to i_ref).

ROS-free: :class:`SogiPll` synchronises to ``v_pcc`` one sample at a time, :class:`ReferenceGenerator` turns the
P/Q set-point and the PLL outputs into ``i_ref`` for the next step; :func:`load_config` reads ``config/pll.yaml``.
"""

from .config import PllSettings, ReferenceSettings, RefgenConfig, config_from_dict, load_config
from .reference import ReferenceGenerator, SetpointError, current_reference
from .sogi_pll import PllGains, SogiPll, design_pi_gains

__all__ = [
    "PllGains",
    "PllSettings",
    "ReferenceGenerator",
    "ReferenceSettings",
    "RefgenConfig",
    "SetpointError",
    "SogiPll",
    "config_from_dict",
    "current_reference",
    "design_pi_gains",
    "load_config",
]
