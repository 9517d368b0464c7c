"""The weights file (``config/hinf_weights.yaml``, input of ``hinf_design``): validated, then the run's constants.

The schema below is the file's; :class:`DesignConfig` is what the pipeline uses (weights built, frequencies in
rad/s where the weight classes want them).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Annotated

from pydantic import Field, model_validator

from gfvsi_common.config import ConfigModel, FromList, ParameterError, read_document, shipped_config, validate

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
    """``w_cs``: W_CS = k_CS (s + k1 w0) / (s + k2 w0), a high-pass on the control effort."""

    gain: Positive
    k1: Positive
    k2: Positive

    @model_validator(mode="after")
    def _high_pass(self) -> _Control:
        if not self.k1 < self.k2:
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


class _Reduction(ConfigModel):
    """``reduction``: the controller order (null: the smallest that passes)."""

    order: Annotated[int, Field(ge=1)] | None
    min_order: int = Field(ge=1)
    marginal_rad_s: float = Field(ge=0.0)


class _Discretisation(ConfigModel):
    """``discretisation``: the Tustin prewarp frequency (null: none)."""

    prewarp_hz: Positive | None


class _Verification(ConfigModel):
    """``verification``: the box grid and the acceptance figures."""

    grid_points: int = Field(ge=41)
    g_mag_tol: Positive
    g_deg_tol: Positive
    y_max: Positive
    edge_pade_order: int = Field(ge=1)
    l_th_limit_h: Positive


class WeightsFile(ConfigModel):
    """The content of a weights file (see ``config/hinf_weights.yaml`` for each meaning)."""

    plant: str | None = None
    w_s: _Sensitivity
    w_cs: _Control
    w_d: _Disturbance
    delay: _Delay
    synthesis: _Synthesis
    reduction: _Reduction
    discretisation: _Discretisation
    verification: _Verification


@dataclass(frozen=True)
class DesignConfig:
    """All constants of one design run (see ``config/hinf_weights.yaml`` for each meaning; SI units, Hz)."""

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
    source: str = ""
    text: str = ""


def load_design_config(path: str | Path | None = None) -> DesignConfig:
    """Read and validate a weights file (default: the shipped ``config/hinf_weights.yaml``).

    Raises
    ------
    DesignConfigError
        Naming the file, and the line and key of every problem.
    """
    file = Path(path) if path is not None else DEFAULT_CONFIG
    data, marks, text = read_document(file, "weights file", DesignConfigError)
    f = validate(data, WeightsFile, str(file), marks=marks, error=DesignConfigError)
    ws, syn, ver = f.w_s, f.synthesis, f.verification
    return DesignConfig(
        plant=f.plant,
        w_s=SensitivityWeight(ws.gain, 2.0 * math.pi * ws.rolloff_hz, ws.rolloff_zeta, ws.peak_w0, ws.zeta_w0,
                              ws.peak_wr, ws.zeta_wr),
        f_r_hz=ws.f_r_hz,
        w_cs=ControlWeight(f.w_cs.gain, f.w_cs.k1, f.w_cs.k2),
        w_d=DisturbanceWeight(f.w_d.gain, 2.0 * math.pi * f.w_d.lowpass_hz, f.w_d.zeta, dict(f.w_d.peaks)),
        delay_samples=f.delay.samples,
        pade_order=f.delay.pade_order,
        gamma_start=syn.gamma_start,
        gamma_rel_tol=syn.gamma_rel_tol,
        back_off=syn.back_off,
        time_limit_s=syn.time_limit_s,
        d_scales=syn.d_scales,
        d_scale_iterations=syn.d_scale_iterations,
        order=f.reduction.order,
        min_order=f.reduction.min_order,
        marginal_rad_s=f.reduction.marginal_rad_s,
        prewarp_hz=f.discretisation.prewarp_hz,
        grid_points=ver.grid_points,
        g_mag_tol=ver.g_mag_tol,
        g_deg_tol=ver.g_deg_tol,
        y_max=ver.y_max,
        edge_pade_order=ver.edge_pade_order,
        l_th_limit_h=ver.l_th_limit_h,
        source=str(file),
        text=text,
    )
