"""The PR presets as rows of the controller registry (:mod:`gfvsi_common.registry`).

``pr`` (with capacitor-current active damping), ``pr_paper`` (the paper's recipe) and ``pr_paper_il`` (the paper's
recipe on the inverter-side current, the reference corrected for the capacitor current) run the shipped gains file
(:data:`.gains.PRESETS`) or another one on :class:`.controller.PRController`. Registered through the entry point
group ``gfvsi.controllers`` in ``setup.py``.
"""

from __future__ import annotations

import functools
import warnings
from pathlib import Path
from typing import TYPE_CHECKING

from gfvsi_common.design_box import DesignBox
from gfvsi_common.registry import ControllerPreset
from inverter_plant.identity import unstamped

from .controller import PRController, linear_law
from .gains import default_gains_path, load_gains

if TYPE_CHECKING:
    import control

    from inverter_plant import SystemParameters

__all__ = ["NODE", "PRESETS"]

NODE = "pr_baseline"


def build(params: SystemParameters, file: Path) -> PRController:
    """Return the PR controller of gains ``file`` for ``params``; warns when the file records no plant."""
    gains = load_gains(file, plant=params)  # refused if made for another inverter
    if gains.plant is None:
        warnings.warn(unstamped(str(file)), stacklevel=2)
    return PRController(gains, params.omega0, params.ts, c_f=params.c_f)


def design_box(file: Path, params: SystemParameters | None) -> DesignBox | None:
    """Return the grid box gains ``file`` were made for (checked against ``params`` if given)."""
    return load_gains(file, plant=params).design_box


def lti(params: SystemParameters, file: Path) -> control.StateSpace:
    """Return the PR law of gains ``file`` as a discrete LTI system (:func:`.controller.linear_law`)."""
    return linear_law(load_gains(file, plant=params), params.omega0, params.ts, params.c_f)


def shipped_file(preset: str, system: SystemParameters | Path) -> Path:
    """Return the file preset ``preset`` runs on the inverter ``system`` (its system file or parameters) by default.

    Found per inverter (:func:`.gains.default_gains_path`); raises
    :class:`inverter_plant.identity.NoFileForSystem` naming the command that makes one if there is none.
    """
    return Path(default_gains_path(preset, system))


def _row(name: str, command_id: int, summary: str) -> ControllerPreset:
    return ControllerPreset(name, command_id, NODE, build, functools.partial(shipped_file, name), design_box, lti,
                            file_parameter="gains_file", summary=summary)


PRESETS = (
    _row("pr", 1, "PR with capacitor-current active damping and unit v_pcc feed-forward"),
    _row("pr_paper", 3, "the paper's PR recipe: no active damping, PM >= 45 deg on the stiff grid"),
    _row("pr_paper_il", 4, "the same recipe on i_l, the reference corrected for the capacitor current"),
)
