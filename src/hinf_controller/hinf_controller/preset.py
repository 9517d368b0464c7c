"""The H-infinity presets as rows of the controller registry (:mod:`gfvsi_common.registry`).

``hinf`` (the robust two-degree-of-freedom default) and ``hinf_paper`` (the paper's 1-DOF design) run the shipped
design file (:data:`.design_file.PRESETS`) or another one written by ``hinf_design`` / ``hinf_tune`` on
:class:`.runtime.StateSpaceController`, or on its C export (:mod:`.c_backend`; the node's ``backend`` option).
Registered through the entry point group ``gfvsi.controllers`` in ``setup.py``.
"""

from __future__ import annotations

import functools
import warnings
from pathlib import Path
from typing import TYPE_CHECKING

from gfvsi_common.design_box import DesignBox
from gfvsi_common.registry import ControllerPreset, NodeOption
from inverter_plant.identity import unstamped

from .c_backend import BACKENDS, REALS, CStateSpaceController, make_controller
from .design_file import default_design_path, load_design
from .runtime import StateSpaceController

if TYPE_CHECKING:
    import control

    from inverter_plant import SystemParameters

__all__ = ["NODE", "PRESETS"]

NODE = "hinf_controller"


def build(params: SystemParameters, file: Path, backend: str = "python",
          c_real: str = "float32") -> StateSpaceController | CStateSpaceController:
    """Return the controller of design ``file`` for ``params``, computed by ``backend`` (``c``: in ``c_real``).

    Warns when the file records no plant (it cannot be checked to be made for this inverter).
    """
    design = load_design(file, plant=params)  # refused if made for another inverter
    if design.plant is None:
        warnings.warn(unstamped(str(file)), stacklevel=2)
    return make_controller(design, file, params.v_dc, backend, c_real)


def design_box(file: Path, params: SystemParameters | None) -> DesignBox | None:
    """Return the grid box design ``file`` was made for (checked against ``params`` if given)."""
    return load_design(file, plant=params).design_box


def lti(params: SystemParameters, file: Path) -> control.StateSpace:
    """Return design ``file`` as a discrete LTI system (inputs as the file names them, output ``v_inv``)."""
    return load_design(file, plant=params).to_statespace()


def shipped_file(preset: str, system: SystemParameters | Path) -> Path:
    """Return the file preset ``preset`` runs on the inverter ``system`` (its system file or parameters) by default.

    Found per inverter (:func:`.design_file.default_design_path`); raises
    :class:`inverter_plant.identity.NoFileForSystem` naming the command that makes one if there is none.
    """
    return Path(default_design_path(preset, system))


OPTIONS = (
    NodeOption("backend", "python", "what computes the step: the Python runtime, or the design exported to C "
               "(hinf_export_c), built by gcc into the user's cache and loaded by ctypes", BACKENDS),
    NodeOption("c_real", "float32", "the C back-end's number type (float32: as on the DSP's FPU)", REALS),
)


def _row(name: str, command_id: int, summary: str) -> ControllerPreset:
    return ControllerPreset(name, command_id, NODE, build, functools.partial(shipped_file, name), design_box, lti,
                            file_parameter="design_file", options=OPTIONS, summary=summary)


PRESETS = (
    _row("hinf", 0, "robust default: observer-based, internal model, band-pass v_pcc feed-forward"),
    _row("hinf_paper", 2, "the paper's 1-DOF H-infinity design (LFT box L_Th <= 0.53 mH)"),
)
