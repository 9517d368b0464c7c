"""The weights file (``config/hinf_weights.yaml``, input of ``hinf_design``): validated, then the run's constants.

The schema below is the file's; :class:`DesignConfig` is what the pipeline uses (weights built, frequencies in
rad/s where the weight classes want them). What follows from the plant is computed here from its system file: the
pole of W_CS at the switching frequency (``k2`` left out: ``f_sw / f0``) and the Tustin prewarp at the fundamental
(``prewarp_hz: f0``); on Table I they are the 333.33 and 60 Hz the file used to type.

A file ``written_for`` one inverter (the shipped one: Table I, the paper's) designs another per unit of it
(:func:`per_unit_design`): W_CS's gain, which caps ``|K S|`` in V/A, scales with the base impedance (the same cap
per unit), and the uncertainty box is that inverter's at the same per-unit impedance (L_Th with the base
inductance, R_Th with the base impedance: the paper's SCR range, 26.2 and up), since the paper's robust
performance (gamma < 1) does not hold on a wider box: on the 5 kVA, 10 kHz unit's own 0-3 mH (SCR 11.2) gamma
stays 1.43 even with the performance weights W_S, W_d cut to 1 % (the uncertainty channels and W_CS set it), and
reaches 1.02 only with W_CS cut 8.5x, at peak |S_i| 11.9. On the inverter it was written for the rule changes
nothing (every factor is x / x = 1). With ``synthesis.w_cs_backoff`` the gain is then cut until gamma < 1.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Annotated, Literal

from pydantic import Field, model_validator

from gfvsi_common.config import ConfigModel, FromList, ParameterError, read_document, shipped_config, validate
from inverter_plant import SystemParameters, load_parameters
from inverter_plant.parameters import system_path

from .weights import ControlWeight, DisturbanceWeight, SensitivityWeight

DEFAULT_CONFIG = shipped_config("hinf_controller", "hinf_weights.yaml")

Positive = Annotated[float, Field(gt=0.0)]


class DesignConfigError(ParameterError):
    """A weights or tuning file is invalid; the message names the file, the line and the key."""


class _Sensitivity(ConfigModel):
    """``w_s``: W_S = k_S1(s) peak(w0) peak(w_r), the sensitivity weight."""

    gain: Positive
    rolloff_hz: Positive
    rolloff_zeta: Positive
    peak_w0: Positive
    zeta_w0: Positive
    peak_wr: Positive
    zeta_wr: Positive
    f_r_hz: Positive | None


class _Control(ConfigModel):
    """``w_cs``: W_CS = k_CS (s + k1 w0) / (s + k2 w0), a high-pass on the control effort (k2 None: f_sw / f0)."""

    gain: Positive
    k1: Positive
    k2: Positive | None = None

    @model_validator(mode="after")
    def _high_pass(self) -> _Control:
        if self.k2 is not None and not self.k1 < self.k2:
            raise ValueError(f"need k1 < k2 (a high-pass), got k1 = {self.k1} and k2 = {self.k2}")
        return self


class _Disturbance(ConfigModel):
    """``w_d``: W_d = k_d(s) prod_h peak(h w0), the grid-voltage disturbance weight."""

    gain: Positive
    lowpass_hz: Positive
    zeta: Positive
    peaks: dict[Annotated[int, Field(ge=1)], Positive] = Field(min_length=1)


class _Delay(ConfigModel):
    """``delay``: the computation and PWM delay, in control periods, and its Pade order."""

    samples: float = Field(ge=0.0)
    pade_order: int = Field(ge=0)


class _Synthesis(ConfigModel):
    """``synthesis``: the gamma bisection, its time limit and the D-scale search."""

    gamma_start: Positive
    gamma_rel_tol: Positive
    back_off: float = Field(ge=1.0)
    time_limit_s: Positive
    d_scales: Annotated[tuple[Positive, Positive], FromList]
    d_scale_iterations: int = Field(ge=0)
    w_cs_backoff: float | None = Field(None, gt=0.0, lt=1.0)
    w_cs_backoff_steps: int = Field(6, ge=1)


class _Reduction(ConfigModel):
    """``reduction``: the controller order (null: the smallest that passes)."""

    order: Annotated[int, Field(ge=1)] | None
    min_order: int = Field(ge=1)
    marginal_rad_s: float = Field(ge=0.0)


class _Discretisation(ConfigModel):
    """``discretisation``: the Tustin prewarp frequency (``f0``: the plant's fundamental; null: none)."""

    prewarp_hz: Positive | Literal["f0"] | None


class _Verification(ConfigModel):
    """``verification``: the box grid and the acceptance figures."""

    grid_points: int = Field(ge=41)
    g_mag_tol: Positive
    g_deg_tol: Positive
    y_max: Positive
    edge_pade_order: int = Field(ge=1)
    l_th_limit_h: Positive
    si_max: float = Field(gt=1.0)
    si_points: int = Field(11, ge=2)


class WeightsFile(ConfigModel):
    """The content of a weights file (see ``config/hinf_weights.yaml`` for each meaning)."""

    plant: str | None = None
    written_for: str | None = Field(None, min_length=1)
    w_s: _Sensitivity
    w_cs: _Control
    w_d: _Disturbance
    delay: _Delay
    synthesis: _Synthesis
    reduction: _Reduction
    discretisation: _Discretisation
    verification: _Verification


def switching_over_fundamental(params: SystemParameters) -> float:
    """Return ``f_sw / f0``: W_CS's ``k2``, whose pole ``k2 w0`` is then the switching frequency (the paper's)."""
    return params.f_sw / params.f0


@dataclass(frozen=True)
class DesignConfig:
    """All constants of one design run (see ``config/hinf_weights.yaml`` for each meaning; SI units, Hz).

    ``plant`` is the system file it was loaded for (None: the shipped one); ``k2`` and ``prewarp_hz`` are its;
    ``l_th_range``, ``r_th_range`` the uncertainty box (H, Ohm; :func:`per_unit_design`).
    """

    plant: str | None
    w_s: SensitivityWeight
    f_r_hz: float | None
    w_cs: ControlWeight
    w_d: DisturbanceWeight
    delay_samples: float
    pade_order: int
    gamma_start: float
    gamma_rel_tol: float
    back_off: float
    time_limit_s: float
    d_scales: tuple[float, float]
    d_scale_iterations: int
    w_cs_backoff: float | None
    w_cs_backoff_steps: int
    order: int | None
    min_order: int
    marginal_rad_s: float
    prewarp_hz: float | None
    grid_points: int
    g_mag_tol: float
    g_deg_tol: float
    y_max: float
    edge_pade_order: int
    l_th_limit_h: float
    si_max: float
    si_points: int
    l_th_range: tuple[float, float] = (0.0, 0.0)
    r_th_range: tuple[float, float] = (0.0, 0.0)
    source: str = ""
    text: str = ""

    def box_plant(self, params: SystemParameters) -> SystemParameters:
        """Return ``params`` with the grid box this design is for (not part of the inverter's identity)."""
        return params.model_copy(update={"l_th_range": self.l_th_range, "r_th_range": self.r_th_range})


def per_unit_design(params: SystemParameters, written_for: SystemParameters | None, w_cs_gain: float
                    ) -> tuple[float, tuple[float, float], tuple[float, float]]:
    """Return W_CS's gain (V/A) and the box (H, Ohm) of weights written for ``written_for``, on ``params``.

    None: as written, on the plant's own box. Else the gain per unit of the base impedance and ``written_for``'s
    box at the same per-unit impedance (the module docstring says why).
    """
    if written_for is None:
        return w_cs_gain, tuple(params.l_th_range), tuple(params.r_th_range)  # type: ignore[return-value]
    z, lb = written_for.z_base / params.z_base, params.l_base / written_for.l_base
    r = params.z_base / written_for.z_base
    return (w_cs_gain * z, (written_for.l_th_range[0] * lb, written_for.l_th_range[1] * lb),
            (written_for.r_th_range[0] * r, written_for.r_th_range[1] * r))


def load_design_config(path: str | Path | None = None, system: str | Path | None = None) -> DesignConfig:
    """Read and validate a weights file (default: the shipped ``config/hinf_weights.yaml``) for its plant.

    The plant is ``system`` if given, else the file's ``plant`` (else the shipped system file); what the weights
    take from it (``k2``, the prewarp) is computed from it.

    Raises
    ------
    DesignConfigError
        Naming the file, and the line and key of every problem.
    ParameterError
        If the plant's system file is invalid.
    """
    file = Path(path) if path is not None else DEFAULT_CONFIG
    data, marks, text = read_document(file, "weights file", DesignConfigError)
    f = validate(data, WeightsFile, str(file), marks=marks, error=DesignConfigError)
    plant = str(system) if system is not None else f.plant
    params = load_parameters(plant)
    written_for = None if f.written_for is None else load_parameters(system_path(f.written_for, file.parent))
    w_cs_gain, l_th_range, r_th_range = per_unit_design(params, written_for, f.w_cs.gain)
    k2 = f.w_cs.k2 if f.w_cs.k2 is not None else switching_over_fundamental(params)
    if not f.w_cs.k1 < k2:
        raise DesignConfigError(f"{file}: w_cs: need k1 < k2 (a high-pass), got k1 = {f.w_cs.k1} and k2 = {k2:g}")
    prewarp = f.discretisation.prewarp_hz
    ws, syn, ver = f.w_s, f.synthesis, f.verification
    return DesignConfig(
        plant=plant,
        w_s=SensitivityWeight(ws.gain, 2.0 * math.pi * ws.rolloff_hz, ws.rolloff_zeta, ws.peak_w0, ws.zeta_w0,
                              ws.peak_wr, ws.zeta_wr),
        f_r_hz=ws.f_r_hz,
        w_cs=ControlWeight(w_cs_gain, f.w_cs.k1, k2),
        w_d=DisturbanceWeight(f.w_d.gain, 2.0 * math.pi * f.w_d.lowpass_hz, f.w_d.zeta, dict(f.w_d.peaks)),
        delay_samples=f.delay.samples,
        pade_order=f.delay.pade_order,
        gamma_start=syn.gamma_start,
        gamma_rel_tol=syn.gamma_rel_tol,
        back_off=syn.back_off,
        time_limit_s=syn.time_limit_s,
        d_scales=syn.d_scales,
        d_scale_iterations=syn.d_scale_iterations,
        w_cs_backoff=syn.w_cs_backoff,
        w_cs_backoff_steps=syn.w_cs_backoff_steps,
        order=f.reduction.order,
        min_order=f.reduction.min_order,
        marginal_rad_s=f.reduction.marginal_rad_s,
        prewarp_hz=params.f0 if prewarp == "f0" else prewarp,
        grid_points=ver.grid_points,
        g_mag_tol=ver.g_mag_tol,
        g_deg_tol=ver.g_deg_tol,
        y_max=ver.y_max,
        edge_pade_order=ver.edge_pade_order,
        l_th_limit_h=ver.l_th_limit_h,
        si_max=ver.si_max,
        si_points=ver.si_points,
        l_th_range=l_th_range,
        r_th_range=r_th_range,
        source=str(file),
        text=text,
    )
