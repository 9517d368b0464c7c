"""The deadbeat and MPC presets as rows of the controller registry (:mod:`gfvsi_common.registry`).

Registered through the entry point group ``gfvsi.controllers`` in ``setup.py``, as any package outside gfvsi
would: no table of gfvsi names them. Each runs on its own node, so either can run beside ``hinf`` or ``pr`` and
swap with it (``active``). Their tuning files hold no plant values (the gains follow from the system file), so one
shipped file serves every inverter.
"""

from __future__ import annotations

from collections.abc import Callable
from types import ModuleType
from typing import TYPE_CHECKING

from gfvsi_common.controller import Controller
from gfvsi_common.registry import ControllerPreset

from . import deadbeat, mpc

if TYPE_CHECKING:
    import control

__all__ = ["PRESETS"]


def _row(name: str, command_id: int, module: ModuleType, controller: Callable[..., Controller],
         law: Callable[..., control.StateSpace], summary: str) -> ControllerPreset:
    """Return the row of a preset whose ``module`` loads its tuning file (``load_tuning``) and ships one."""
    return ControllerPreset(
        name, command_id, f"{name}_controller",
        lambda params, file: controller(params, module.load_tuning(file)),
        lambda params: module.default_tuning_path(),
        lambda file, params: module.load_tuning(file).design_box,
        # the MPC's LTI form is its LQ feedback: what it is while no constraint binds (the Riccati terminal cost)
        lambda params, file: law(params, module.load_tuning(file)),
        file_parameter="tuning_file", summary=summary)


PRESETS = (
    _row("deadbeat", 5, deadbeat, deadbeat.DeadbeatController, deadbeat.deadbeat_law,
         "deadbeat state feedback on the sampled LCL model, exosystem feed-forward"),
    _row("mpc", 6, mpc, mpc.MpcController, mpc.mpc_law,
         "constrained MPC (bridge limit, current limit) on the sampled LCL model, DAQP"),
)
