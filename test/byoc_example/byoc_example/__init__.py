"""byoc_pr1: P + one resonator at w0, v_pcc feed-forward, capacitor-current active damping, as a gfvsi preset.

Per step, from what the controller senses (``gfvsi_common.controller.Sensed``)::

    e = i_ref - i_inv
    v = (kp + R(z)) e + v_pcc - k_ad (i_l - i_inv),   R(s) = k_r 2 w_c s / (s^2 + 2 w_c s + w0^2)

with R discretised by Tustin prewarped at w0 (its peak stays at the grid frequency). ``compute`` returns v and
changes nothing; ``update`` conditions the resonator on the command the bridge got (Hanus: the error that would have
given it, ``e + (v_applied - v) / (kp + b0)``), which is anti-windup when the bridge clipped and the bumpless
tracking of another controller when this one is inactive. ``PRESET`` is the registry row the entry point names.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

from pydantic import Field

from gfvsi_common.config import ConfigModel, ParameterError, load_model
from gfvsi_common.controller import Sensed
from gfvsi_common.design_box import DesignBox
from gfvsi_common.registry import ControllerPreset

TUNING = Path(__file__).with_name("byoc_pr1.yaml")


class Tuning(ConfigModel):
    """The tuning file (SI; the YAML keys carry the unit)."""

    kp: float = Field(alias="kp_ohm", gt=0.0)
    resonant_gain: float = Field(alias="resonant_gain_ohm", ge=0.0)
    cutoff: float = Field(alias="cutoff_rad_s", gt=0.0)
    active_damping: float = Field(alias="active_damping_ohm", ge=0.0)
    design_box: DesignBox | None = None


def load_tuning(file: Path) -> Tuning:
    """Read and validate a tuning file; ``ParameterError`` names the file, line and key of every problem."""
    return load_model(file, Tuning, "byoc_pr1 tuning file", ParameterError)


def resonator(tuning: Tuning, omega0: float, ts: float) -> tuple[float, float, float, float, float]:
    """Return ``(b0, b1, b2, a1, a2)`` of R(z) = (b0 + b1/z + b2/z^2) / (1 + a1/z + a2/z^2)."""
    k = omega0 / math.tan(omega0 * ts / 2.0)  # Tustin's s = k (z - 1) / (z + 1), prewarped at w0
    wc, kr = tuning.cutoff, tuning.resonant_gain
    a0 = k * k + 2.0 * wc * k + omega0 * omega0
    gain = kr * 2.0 * wc * k / a0
    return gain, 0.0, -gain, (2.0 * omega0 * omega0 - 2.0 * k * k) / a0, (k * k - 2.0 * wc * k + omega0 * omega0) / a0


class OneResonator:
    """The controller (the module docstring's law) on gfvsi's controller protocol."""

    inputs = ("i_ref", "i_inv", "v_pcc", "i_l")

    def __init__(self, tuning: Tuning, omega0: float, ts: float) -> None:
        self.design_box = tuning.design_box
        self._kp, self._kad = tuning.kp, tuning.active_damping
        self._b0, self._b1, self._b2, self._a1, self._a2 = resonator(tuning, omega0, ts)
        self._feedthrough = self._kp + self._b0
        self.reset()

    def reset(self) -> None:
        """Zero the resonator; forget a step computed but not committed."""
        self._s1 = self._s2 = 0.0
        self._pending: Sensed | None = None
        self._e = self._v = 0.0

    def compute(self, sensed: Sensed) -> float:
        """Return the unsaturated command (V) of this step; changes no state."""
        e = sensed.i_ref - sensed.i_inv
        v = (self._kp + self._b0) * e + self._s1 + sensed.v_pcc - self._kad * (sensed.i_l - sensed.i_inv)
        self._pending, self._e, self._v = sensed, e, v
        return v

    def update(self, v_applied: float) -> None:
        """Commit the step last computed with the command (V) the bridge got."""
        if self._pending is None:
            raise RuntimeError("update() without compute()")
        self._pending = None
        e = self._e + (v_applied - self._v) / self._feedthrough  # the error that gives exactly v_applied
        y = self._b0 * e + self._s1
        self._s1 = self._b1 * e - self._a1 * y + self._s2
        self._s2 = self._b2 * e - self._a2 * y


def build(params: Any, file: Path) -> OneResonator:
    """The factory: the controller for the system ``params`` (inverter_plant.SystemParameters) from ``file``."""
    return OneResonator(load_tuning(file), params.omega0, params.ts)


def lti(params: Any, file: Path) -> Any:
    """The unsaturated law as a discrete LTI system, inputs ``e, v_pcc, i_l, i_inv``, output ``v_inv`` (for the loop
    analysis: ``loop_margins``, the sweep)."""
    import control

    tuning = load_tuning(file)
    b0, b1, b2, a1, a2 = resonator(tuning, params.omega0, params.ts)
    law = control.ss(control.tf([tuning.kp + b0, tuning.kp * a1 + b1, tuning.kp * a2 + b2], [1.0, a1, a2],
                                params.ts))
    k = tuning.active_damping
    b = [[row[0], 0.0, 0.0, 0.0] for row in law.B.tolist()]
    return control.ss(law.A, b, law.C, [[float(law.D[0, 0]), 1.0, -k, k]], params.ts,
                      inputs=["e", "v_pcc", "i_l", "i_inv"], outputs="v_inv")


PRESET = ControllerPreset(
    name="byoc_pr1", command_id=100, node="byoc_controller", factory=build, shipped_file=lambda _params: TUNING,
    design_box=lambda file, _params: load_tuning(file).design_box, lti=lti, file_parameter="tuning_file",
    summary="P + one resonator at w0, v_pcc feed-forward, capacitor-current active damping (the byoc example)")
