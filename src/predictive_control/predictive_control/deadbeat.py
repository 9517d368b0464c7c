"""Deadbeat current control on the sampled LCL model: every pole of the error system at the origin.

The state feedback of :mod:`.regulator` with ``K`` from Ackermann's formula (:func:`.model.deadbeat_gain`): on the
model the error states reach zero within four periods (three filter states and the delayed command) after a step
of the reference; ``pole_radius`` > 0 places the poles there instead and trades speed for robustness. The gains are
computed from the system file when the controller is built, so one tuning file serves any inverter.

Tuning file (``config/deadbeat.yaml``)::

    pole_radius: 0.1          # poles of the error system, [0, 1); 0 is deadbeat
    pcc_bandwidth_hz: 50.0    # the PCC estimator's double pole (Hz): the speed of the loop through the grid
    design_box: {l_th_h: [lo, hi], r_th_ohm: [lo, hi]}   # the grid it was checked for (optional)
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
from pydantic import Field

from gfvsi_common.config import ConfigModel, ParameterError, load_model, shipped_config
from gfvsi_common.design_box import DesignBox
from inverter_plant import SystemParameters

from .model import PredictionModel, deadbeat_gain, prediction_model
from .regulator import RegulatorController, linear_law

if TYPE_CHECKING:
    import control

__all__ = ["DeadbeatController", "DeadbeatTuning", "deadbeat_law", "default_tuning_path", "load_tuning"]


class TuningError(ParameterError):
    """The deadbeat tuning file is missing or malformed; the message names the key and the problem."""


class DeadbeatTuning(ConfigModel):
    """The deadbeat controller's tuning (the module docstring's keys)."""

    pole_radius: float = Field(0.0, ge=0.0, lt=1.0)
    pcc_bandwidth: float = Field(alias="pcc_bandwidth_hz", gt=0.0)
    design_box: DesignBox | None = None


def default_tuning_path() -> Path:
    """Return the shipped ``config/deadbeat.yaml``."""
    return shipped_config("predictive_control", "deadbeat.yaml")


def load_tuning(path: str | Path | None = None) -> DeadbeatTuning:
    """Load and validate a deadbeat tuning file (the shipped one if omitted); errors name file, line and key."""
    return load_model(path if path is not None else default_tuning_path(), DeadbeatTuning,
                      "deadbeat tuning file", TuningError)


class DeadbeatController(RegulatorController):
    """Deadbeat state feedback with the exosystems' feed-forward (see :mod:`.regulator`).

    Parameters
    ----------
    params : SystemParameters
        The inverter: the model, the period and the nominal frequency come from it.
    tuning : DeadbeatTuning
    """

    def __init__(self, params: SystemParameters, tuning: DeadbeatTuning) -> None:
        model = prediction_model(params)
        super().__init__(model, tuning.pcc_bandwidth, tuning.design_box)
        self.tuning = tuning
        self.gain = deadbeat_gain(model, tuning.pole_radius)

    def feedback(self, error: np.ndarray, w: np.ndarray) -> float:
        """``K e_z`` (V)."""
        return float(self.gain @ error)


def deadbeat_law(params: SystemParameters, tuning: DeadbeatTuning) -> control.StateSpace:
    """Return the controller as a discrete LTI system (:func:`.regulator.linear_law`), for the loop analysis."""
    model: PredictionModel = prediction_model(params)
    return linear_law(model, deadbeat_gain(model, tuning.pole_radius), tuning.pcc_bandwidth)
