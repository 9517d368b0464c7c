"""Controller presets: the names a scenario or ``--controller`` uses and the node that runs each.

Each preset is also available as a ROS-free back-end (for the in-process loop) and as an LTI system (for loop
analysis).

| preset       | node              | what                                                                       |
| ------------ | ----------------- | -------------------------------------------------------------------------- |
| ``hinf``       | hinf_controller   | robust default: observer-based, internal model, band-pass v_pcc feed-forward |
| ``hinf_paper`` | hinf_controller   | the paper's 1-DOF H-infinity design (LFT box: the system's L_Th box)        |
| ``pr``         | pr_baseline       | PR with capacitor-current active damping and unit v_pcc feed-forward        |
| ``pr_paper``   | pr_baseline       | the paper's PR recipe: no active damping, PM >= 45 deg on the stiff grid     |
| ``pr_paper_il``| pr_baseline       | the same recipe on i_l, the reference corrected for the capacitor current  |
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import control

from gfvsi_bringup.design_range import preset_file
from gfvsi_bringup.nodes import CONTROLLER_NODES, PRESETS
from gfvsi_interfaces.schema import Measurement
from hinf_controller.design_file import PRESETS as HINF_PRESETS
from hinf_controller.design_file import load_design
from hinf_controller.runtime import StateSpaceController
from inverter_plant import SystemParameters
from pr_baseline.controller import PRController, linear_law
from pr_baseline.gains import load_gains

__all__ = ["ACTIVE_PARAMETER", "CONTROLLER_NODES", "PRESETS", "build_controller", "controller_system"]

ACTIVE_PARAMETER = "active"


def _check(preset: str) -> None:
    if preset not in CONTROLLER_NODES:
        raise ValueError(f"unknown controller preset {preset!r}; presets are {list(PRESETS)}")


@dataclass
class _Hinf:
    controller: StateSpaceController

    def step(self, i_ref: float, sample: Measurement) -> float:
        return self.controller.step(i_ref, sample.i_inv, sample.v_pcc)

    def track(self, v_applied: float, i_ref: float, sample: Measurement) -> None:
        self.controller.track(v_applied, i_ref, sample.i_inv, sample.v_pcc)


@dataclass
class _Pr:
    controller: PRController

    def step(self, i_ref: float, sample: Measurement) -> float:
        return self.controller.step(i_ref, sample.i_inv, sample.v_pcc, sample.i_l)

    def track(self, v_applied: float, i_ref: float, sample: Measurement) -> None:
        self.controller.track(v_applied, i_ref, sample.i_inv, sample.v_pcc, sample.i_l)


def _file(preset: str, params: SystemParameters, system: str | Path | None) -> Path:
    """Return the preset's file for the inverter: beside ``system`` if given, else found by ``params``' identity."""
    _check(preset)
    return preset_file(preset, system if system is not None else params)


def build_controller(preset: str, params: SystemParameters, system: str | Path | None = None) -> _Hinf | _Pr:
    """Build the preset's runtime controller exactly as its node does (its file for the system, saturation at V_dc).

    ``system`` is the inverter's system file when at hand (its own folder is searched first); else the preset's
    file is found by the identity of ``params`` among the shipped systems
    (:func:`gfvsi_bringup.design_range.preset_file`).
    """
    file = _file(preset, params, system)
    if preset in HINF_PRESETS:
        design = load_design(file, plant=params)
        return _Hinf(StateSpaceController(design, v_limit=params.v_dc))
    return _Pr(PRController(load_gains(file, plant=params), params.omega0, params.ts, params.v_dc, c_f=params.c_f))


def controller_system(preset: str, params: SystemParameters, system: str | Path | None = None) -> control.StateSpace:
    """Return the preset as a discrete LTI system (no saturation) with output ``v_inv``.

    Its inputs are named for :func:`inverter_plant.sampled_loop.closed_loop` (``e``, ``i_ref``, ``i_inv``,
    ``v_pcc``, ``i_l``). ``system``: as for :func:`build_controller`.
    """
    file = _file(preset, params, system)
    if preset in HINF_PRESETS:
        return load_design(file, plant=params).to_statespace()
    return linear_law(load_gains(file, plant=params), params.omega0, params.ts, params.c_f)
