"""System parameters of the grid-feeding VSI (paper Table I), loaded from YAML and validated."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from gfvsi_common.config import ParameterError, read_yaml, shipped_config

HARMONIC_ORDERS = (3, 5, 7)


@dataclass(frozen=True)
class Harmonic:
    """One grid-voltage harmonic: amplitude as a fraction of the fundamental, phase in rad."""

    amplitude: float = 0.0
    phase: float = 0.0


@dataclass(frozen=True)
class SystemParameters:
    """Validated plant parameters, SI units (see ``config/system.yaml`` for each meaning)."""

    v_rms: float
    f0: float
    s_rated: float
    pf: float
    v_dc: float
    f_sw: float
    l_f: float
    l_g: float
    c_f: float
    r_f: float
    r_g: float
    l_th_range: tuple[float, float]
    r_th_range: tuple[float, float]
    trip_current_pu: float = 2.0
    harmonics: dict[int, Harmonic] = field(default_factory=dict)

    @property
    def ts(self) -> float:
        """Control (and switching) period in s."""
        return 1.0 / self.f_sw

    @property
    def omega0(self) -> float:
        """Nominal grid angular frequency in rad/s."""
        return 2.0 * math.pi * self.f0

    @property
    def i_rated_rms(self) -> float:
        """Rated RMS current in A (s_rated / v_rms)."""
        return self.s_rated / self.v_rms

    @property
    def i_rated_peak(self) -> float:
        """Rated peak current in A."""
        return math.sqrt(2.0) * self.i_rated_rms

    @property
    def trip_current(self) -> float:
        """Default over-current trip level in A."""
        return self.trip_current_pu * self.i_rated_peak


_POSITIVE = ("v_rms", "f0", "s_rated", "v_dc", "f_sw", "l_f", "l_g", "c_f", "r_f", "r_g", "trip_current_pu")
_REQUIRED = (set(_POSITIVE) - {"trip_current_pu"}) | {"pf", "l_th_range", "r_th_range"}
_KNOWN = _REQUIRED | {"trip_current_pu", "grid"}


def _number(where: str, key: str, value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ParameterError(f"{where}: '{key}' must be a number, got {value!r}")
    number = float(value)
    if not math.isfinite(number):
        raise ParameterError(f"{where}: '{key}' must be finite, got {value!r}")
    return number


def _range(where: str, key: str, value: Any) -> tuple[float, float]:
    if not isinstance(value, (list, tuple)) or len(value) != 2:
        raise ParameterError(f"{where}: '{key}' must be a list [min, max], got {value!r}")
    low, high = (_number(where, f"{key}[{i}]", v) for i, v in enumerate(value))
    if low < 0.0 or high < low:
        raise ParameterError(f"{where}: '{key}' must satisfy 0 <= min <= max, got {value!r}")
    return low, high


def _harmonics(where: str, grid: Any) -> dict[int, Harmonic]:
    if grid is None:
        return {h: Harmonic() for h in HARMONIC_ORDERS}
    if not isinstance(grid, dict) or set(grid) - {"harmonics"}:
        raise ParameterError(f"{where}: 'grid' must be a mapping with the single key 'harmonics'")
    table = grid.get("harmonics") or {}
    if not isinstance(table, dict):
        raise ParameterError(f"{where}: 'grid.harmonics' must map harmonic order to {{amplitude, phase}}")
    result = {h: Harmonic() for h in HARMONIC_ORDERS}
    for order, entry in table.items():
        key = f"grid.harmonics.{order}"
        if order not in HARMONIC_ORDERS:
            raise ParameterError(f"{where}: '{key}': only orders {HARMONIC_ORDERS} are modelled")
        if not isinstance(entry, dict) or set(entry) - {"amplitude", "phase"}:
            raise ParameterError(f"{where}: '{key}' must be a mapping with keys amplitude, phase")
        amplitude = _number(where, f"{key}.amplitude", entry.get("amplitude", 0.0))
        if not 0.0 <= amplitude <= 1.0:
            raise ParameterError(f"{where}: '{key}.amplitude' must be in [0, 1] (fraction of fundamental)")
        result[order] = Harmonic(amplitude, _number(where, f"{key}.phase", entry.get("phase", 0.0)))
    return result


def parameters_from_dict(data: Any, where: str = "<dict>") -> SystemParameters:
    """Validate a mapping of parameters (the YAML content) and return :class:`SystemParameters`.

    Raises
    ------
    ParameterError
        Naming the first missing, unknown or out-of-range key.
    """
    if not isinstance(data, dict):
        raise ParameterError(f"{where}: expected a mapping of parameters, got {type(data).__name__}")
    unknown = sorted(set(data) - _KNOWN)
    if unknown:
        raise ParameterError(f"{where}: unknown parameter(s) {unknown}; known: {sorted(_KNOWN)}")
    missing = sorted(_REQUIRED - set(data))
    if missing:
        raise ParameterError(f"{where}: missing parameter(s) {missing}")
    values: dict[str, Any] = {}
    for key in _POSITIVE:
        if key not in data:
            continue
        number = _number(where, key, data[key])
        if number <= 0.0:
            raise ParameterError(f"{where}: '{key}' must be > 0, got {number!r}")
        values[key] = number
    pf = _number(where, "pf", data["pf"])
    if not 0.0 < pf <= 1.0:
        raise ParameterError(f"{where}: 'pf' must be in (0, 1], got {pf!r}")
    return SystemParameters(
        pf=pf,
        l_th_range=_range(where, "l_th_range", data["l_th_range"]),
        r_th_range=_range(where, "r_th_range", data["r_th_range"]),
        harmonics=_harmonics(where, data.get("grid")),
        **values,
    )


def default_parameters_path() -> Path:
    """Path of the shipped ``system.yaml``."""
    return shipped_config("inverter_plant", "system.yaml")


def load_parameters(path: str | Path | None = None) -> SystemParameters:
    """Load and validate the system parameters.

    Parameters
    ----------
    path : str or Path, optional
        A YAML file with the keys of ``config/system.yaml``; the shipped file (paper Table I) if omitted.

    Returns
    -------
    SystemParameters
    """
    file = Path(path) if path is not None else default_parameters_path()
    return parameters_from_dict(read_yaml(file, "parameter file"), where=str(file))
