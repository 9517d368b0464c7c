"""Controller presets for the tools: the registry's rows (:mod:`gfvsi_common.registry`), built ROS-free.

Each preset builds its runtime controller exactly as its node does (for the in-process loop, the fleet, the sweep),
and one with an LTI form gives it for the loop analysis (``loop_margins``, the sweep's loop columns, the fleet's
network loop); one without (e.g. an MPC) is named as skipped there. What each preset is: its row's ``summary``
(``hinf_controller.preset``, ``pr_baseline.preset``, a third party's), and the README's table. A preset's file is
the one made for the inverter (:func:`gfvsi_bringup.design_range.preset_file`).
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

from gfvsi_bringup.design_range import preset_file
from gfvsi_bringup.nodes import CONTROLLER_NODES, PRESETS
from gfvsi_common import registry
from gfvsi_common.controller import Controller
from inverter_plant import SystemParameters

if TYPE_CHECKING:
    import control

__all__ = ["ACTIVE_PARAMETER", "CONTROLLER_NODES", "PRESETS", "build_controller", "controller_system", "has_lti"]

ACTIVE_PARAMETER = "active"


def _file(preset: str, params: SystemParameters, system: str | Path | None) -> Path:
    """Return the preset's file for the inverter: beside ``system`` if given, else found by ``params``' identity."""
    return preset_file(preset, system if system is not None else params)


def build_controller(preset: str, params: SystemParameters, system: str | Path | None = None) -> Controller:
    """Build the preset's runtime controller exactly as its node does (its file for the system, the node's defaults).

    ``system`` is the inverter's system file when at hand (its own folder is searched first); else the preset's
    file is found by the identity of ``params`` among the shipped systems.
    """
    return registry.preset(preset).build(params, _file(preset, params, system))


def has_lti(preset: str) -> bool:
    """Whether ``preset`` has an LTI form (:func:`controller_system`)."""
    return registry.preset(preset).lti is not None


def controller_system(preset: str, params: SystemParameters, system: str | Path | None = None) -> control.StateSpace:
    """Return the preset as a discrete LTI system (no saturation) with output ``v_inv``.

    Its inputs are named for :func:`inverter_plant.sampled_loop.closed_loop` (``e``, ``i_ref``, ``i_inv``,
    ``v_pcc``, ``i_l``). ``system``: as for :func:`build_controller`.

    Raises
    ------
    RegistryError
        An unknown preset, or one without an LTI form (:func:`has_lti`).
    """
    row = registry.preset(preset)
    if row.lti is None:
        raise registry.RegistryError(f"preset {preset!r} has no LTI form; the loop analysis cannot take it")
    return row.lti(params, _file(preset, params, system))
