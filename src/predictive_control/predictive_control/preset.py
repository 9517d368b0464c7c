"""The deadbeat and MPC presets as rows of the controller registry (:mod:`gfvsi_common.registry`).

Registered through the entry point group ``gfvsi.controllers`` in ``setup.py``, as any package outside gfvsi
would: no table of gfvsi names them. Each runs on its own node, so either can run beside ``hinf`` or ``pr`` and
swap with it (``active``). Their tuning files hold no plant values (the gains follow from the system file), so one
shipped file serves every inverter.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

from gfvsi_common.design_box import DesignBox
from gfvsi_common.registry import ControllerPreset

from . import deadbeat, mpc

if TYPE_CHECKING:
    import control

    from inverter_plant import SystemParameters

__all__ = ["PRESETS"]


def _deadbeat(params: SystemParameters, file: Path) -> deadbeat.DeadbeatController:
    return deadbeat.DeadbeatController(params, deadbeat.load_tuning(file))


def _deadbeat_box(file: Path, params: SystemParameters | None) -> DesignBox | None:
    return deadbeat.load_tuning(file).design_box


def _deadbeat_lti(params: SystemParameters, file: Path) -> control.StateSpace:
    return deadbeat.deadbeat_law(params, deadbeat.load_tuning(file))


def _mpc(params: SystemParameters, file: Path) -> mpc.MpcController:
    return mpc.MpcController(params, mpc.load_tuning(file))


def _mpc_box(file: Path, params: SystemParameters | None) -> DesignBox | None:
    return mpc.load_tuning(file).design_box


def _mpc_lti(params: SystemParameters, file: Path) -> control.StateSpace:
    # while no constraint binds the MPC is its LQ feedback (the Riccati terminal cost): the loop analysis of that
    return mpc.mpc_law(params, mpc.load_tuning(file))


PRESETS = (
    ControllerPreset("deadbeat", 5, "deadbeat_controller", _deadbeat, lambda params: deadbeat.default_tuning_path(),
                     _deadbeat_box, _deadbeat_lti, file_parameter="tuning_file",
                     summary="deadbeat state feedback on the sampled LCL model, exosystem feed-forward"),
    ControllerPreset("mpc", 6, "mpc_controller", _mpc, lambda params: mpc.default_tuning_path(), _mpc_box, _mpc_lti,
                     file_parameter="tuning_file",
                     summary="constrained MPC (bridge limit, current limit) on the sampled LCL model, DAQP"),
)
