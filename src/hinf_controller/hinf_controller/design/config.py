"""The design YAML (``config/design.yaml``): loaded into dataclasses and validated, errors name the key."""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml

from gfvsi_common.config import shipped_config

from .weights import ControlWeight, DisturbanceWeight, SensitivityWeight

DEFAULT_CONFIG = shipped_config("hinf_controller", "design.yaml")


class DesignConfigError(ValueError):
    """The design YAML is invalid; the message names the file and the key."""


@dataclass(frozen=True)
class DesignConfig:
    """All constants of one design run (see ``config/design.yaml`` for each meaning; SI units, Hz)."""

    plant: str | None
    w_s: SensitivityWeight
    f_r_hz: float | None
    w_cs: ControlWeight
    w_d: DisturbanceWeight
    delay_samples: float
    pade_order: int
    time_scale_hz: float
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


class _Reader:
    def __init__(self, where: str, data: Any) -> None:
        self.where = where
        self.data = data

    def section(self, key: str) -> _Reader:
        value = self.data.get(key) if isinstance(self.data, dict) else None
        if not isinstance(value, dict):
            raise DesignConfigError(f"{self.where}: '{key}' must be a mapping")
        return _Reader(f"{self.where}: {key}", value)

    def number(self, key: Any, low: float = 0.0, strict: bool = True, none: bool = False) -> Any:
        if key not in self.data:
            raise DesignConfigError(f"{self.where}: missing key '{key}'")
        value = self.data[key]
        if value is None and none:
            return None
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
            raise DesignConfigError(f"{self.where}: '{key}' must be a finite number, got {value!r}")
        if value < low or (strict and value == low):
            raise DesignConfigError(f"{self.where}: '{key}' must be {'>' if strict else '>='} {low}, got {value!r}")
        return float(value)

    def integer(self, key: str, low: int, none: bool = False) -> Any:
        value = self.number(key, low, strict=False, none=none)
        if value is None:
            return None
        if value != int(value):
            raise DesignConfigError(f"{self.where}: '{key}' must be an integer, got {value!r}")
        return int(value)


def load_design_config(path: str | Path | None = None) -> DesignConfig:
    """Read ``path`` (default: the shipped ``config/design.yaml``) and validate every key."""
    file = Path(path) if path is not None else DEFAULT_CONFIG
    where = str(file)
    try:
        text = file.read_text()
        data = yaml.safe_load(text)
    except OSError as error:
        raise DesignConfigError(f"{where}: cannot read the design YAML ({error.strerror})") from error
    except yaml.YAMLError as error:
        raise DesignConfigError(f"{where}: not valid YAML: {error}") from error
    if not isinstance(data, dict):
        raise DesignConfigError(f"{where}: expected a mapping")
    root = _Reader(where, data)
    plant = data.get("plant")
    if plant is not None and not isinstance(plant, str):
        raise DesignConfigError(f"{where}: 'plant' must be a path or null, got {plant!r}")
    ws, wcs, wd = root.section("w_s"), root.section("w_cs"), root.section("w_d")
    peaks = wd.data.get("peaks")
    if not isinstance(peaks, dict) or not peaks:
        raise DesignConfigError(f"{where}: w_d: 'peaks' must map harmonic orders to gains")
    peak_gains = {}
    for h in peaks:
        if isinstance(h, bool) or not isinstance(h, int) or h < 1:
            raise DesignConfigError(f"{where}: w_d: peaks: harmonic order {h!r} must be an integer >= 1")
        peak_gains[h] = _Reader(f"{where}: w_d: peaks", peaks).number(h)
    delay, syn, red = root.section("delay"), root.section("synthesis"), root.section("reduction")
    disc, ver = root.section("discretisation"), root.section("verification")
    d_scales = syn.data.get("d_scales")
    if (not isinstance(d_scales, list) or len(d_scales) != 2
            or not all(isinstance(d, (int, float)) and not isinstance(d, bool) and d > 0 for d in d_scales)):
        raise DesignConfigError(f"{where}: synthesis: 'd_scales' must be two numbers > 0, got {d_scales!r}")
    grid_points = ver.integer("grid_points", 2)
    if grid_points < 41:
        raise DesignConfigError(f"{where}: verification: 'grid_points' must be >= 41, got {grid_points}")
    w_cs = ControlWeight(wcs.number("gain"), wcs.number("k1"), wcs.number("k2"))
    if not w_cs.k1 < w_cs.k2:
        raise DesignConfigError(f"{where}: w_cs: need k1 < k2 (a high-pass), got {w_cs.k1} and {w_cs.k2}")
    return DesignConfig(
        plant=plant,
        w_s=SensitivityWeight(ws.number("gain"), 2.0 * math.pi * ws.number("rolloff_hz"), ws.number("rolloff_zeta"),
                              ws.number("peak_w0"), ws.number("zeta_w0"), ws.number("peak_wr"),
                              ws.number("zeta_wr")),
        f_r_hz=ws.number("f_r_hz", none=True),
        w_cs=w_cs,
        w_d=DisturbanceWeight(wd.number("gain"), 2.0 * math.pi * wd.number("lowpass_hz"), wd.number("zeta"),
                              peak_gains),
        delay_samples=delay.number("samples", strict=False),
        pade_order=delay.integer("pade_order", 0),
        time_scale_hz=syn.number("time_scale_hz"),
        gamma_start=syn.number("gamma_start"),
        gamma_rel_tol=syn.number("gamma_rel_tol"),
        back_off=syn.number("back_off", 1.0, strict=False),
        time_limit_s=syn.number("time_limit_s"),
        d_scales=(float(d_scales[0]), float(d_scales[1])),
        d_scale_iterations=syn.integer("d_scale_iterations", 0),
        order=red.integer("order", 1, none=True),
        min_order=red.integer("min_order", 1),
        marginal_rad_s=red.number("marginal_rad_s", strict=False),
        prewarp_hz=disc.number("prewarp_hz", none=True),
        grid_points=grid_points,
        g_mag_tol=ver.number("g_mag_tol"),
        g_deg_tol=ver.number("g_deg_tol"),
        y_max=ver.number("y_max"),
        edge_pade_order=ver.integer("edge_pade_order", 1),
        l_th_limit_h=ver.number("l_th_limit_h"),
        source=where,
        text=text,
    )
