"""Settings of the PLL and of the reference generator, loaded from ``config/pll.yaml`` and validated.

The dataclass defaults equal the shipped YAML file; the rated values of the inverter (power, voltage, frequency,
sample period) are not settings of this package, they come from :func:`inverter_plant.load_parameters`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import Any

from gfvsi_common.config import ParameterError, read_yaml, shipped_config


@dataclass(frozen=True)
class PllSettings:
    """Tuning of :class:`pll_refgen.SogiPll` (keyword arguments of its constructor).

    Attributes
    ----------
    k : float
        SOGI gain (dimensionless).
    settling_time : float
        2 % settling time of the linearised PLL in s.
    damping : float
        Damping ratio of the linearised PLL.
    v_floor_pu : float
        Phase-detector amplitude-normalisation floor, fraction of the nominal voltage.
    f_min_pu, f_max_pu : float
        Frequency clamp, fractions of the nominal frequency.
    """

    k: float = math.sqrt(2.0)
    settling_time: float = 0.05
    damping: float = 1.0
    v_floor_pu: float = 0.1
    f_min_pu: float = 0.8
    f_max_pu: float = 1.2


@dataclass(frozen=True)
class ReferenceSettings:
    """Limits of :class:`pll_refgen.ReferenceGenerator`.

    Attributes
    ----------
    current_limit_pu : float
        Largest current amplitude a set-point may need at nominal voltage, multiple of the rated peak current.
    v_floor_pu : float
        Floor of the voltage in the ``i_ref`` division, fraction of the nominal RMS voltage.
    """

    current_limit_pu: float = 1.5
    v_floor_pu: float = 0.5


@dataclass(frozen=True)
class RefgenConfig:
    """Everything in ``config/pll.yaml``."""

    pll: PllSettings = field(default_factory=PllSettings)
    reference: ReferenceSettings = field(default_factory=ReferenceSettings)


# key -> (low, high, low inclusive, high inclusive); math.inf means unbounded.
_RANGES: dict[str, tuple[float, float, bool, bool]] = {
    "pll.k": (0.0, math.inf, False, False),
    "pll.settling_time": (0.0, math.inf, False, False),
    "pll.damping": (0.0, math.inf, False, False),
    "pll.v_floor_pu": (0.0, 1.0, False, False),
    "pll.f_min_pu": (0.0, 1.0, False, False),
    "pll.f_max_pu": (1.0, math.inf, False, False),
    "reference.current_limit_pu": (0.0, math.inf, False, False),
    "reference.v_floor_pu": (0.0, 1.0, False, True),
}


def _interval(low: float, high: float, low_in: bool, high_in: bool) -> str:
    return f"{'[' if low_in else '('}{low:g}, {high:g}{']' if high_in else ')'}"


def _value(where: str, key: str, raw: Any) -> float:
    if isinstance(raw, bool) or not isinstance(raw, (int, float)):
        raise ParameterError(f"{where}: '{key}' must be a number, got {raw!r}")
    value = float(raw)
    low, high, low_in, high_in = _RANGES[key]
    inside = (value >= low if low_in else value > low) and (value <= high if high_in else value < high)
    if not (math.isfinite(value) and inside):
        raise ParameterError(f"{where}: '{key}' must be in {_interval(low, high, low_in, high_in)}, got {raw!r}")
    return value


def _section(where: str, data: dict[str, Any], name: str, cls: type[Any]) -> Any:
    table = data.get(name)
    if not isinstance(table, dict):
        raise ParameterError(f"{where}: '{name}' must be a mapping of settings, got {table!r}")
    known = [f.name for f in fields(cls)]
    unknown = sorted(set(table) - set(known))
    if unknown:
        raise ParameterError(f"{where}: unknown setting(s) {[f'{name}.{u}' for u in unknown]}; known: {known}")
    missing = [key for key in known if key not in table]
    if missing:
        raise ParameterError(f"{where}: missing setting(s) {[f'{name}.{m}' for m in missing]}")
    return cls(**{key: _value(where, f"{name}.{key}", table[key]) for key in known})


def config_from_dict(data: Any, where: str = "<dict>") -> RefgenConfig:
    """Validate the content of a ``pll.yaml`` file.

    Parameters
    ----------
    data : mapping
        ``{"pll": {...}, "reference": {...}}`` with every key of :class:`PllSettings` and :class:`ReferenceSettings`.
    where : str
        Name of the source, used in error messages.

    Raises
    ------
    gfvsi_common.config.ParameterError
        Naming the first missing, unknown or out-of-range key, e.g. ``'pll.damping' must be in (0, inf)``.
    """
    if not isinstance(data, dict):
        raise ParameterError(f"{where}: expected a mapping with 'pll' and 'reference', got {type(data).__name__}")
    unknown = sorted(set(data) - {"pll", "reference"})
    if unknown:
        raise ParameterError(f"{where}: unknown section(s) {unknown}; known: ['pll', 'reference']")
    return RefgenConfig(
        pll=_section(where, data, "pll", PllSettings),
        reference=_section(where, data, "reference", ReferenceSettings),
    )


def default_config_path() -> Path:
    """Path of the shipped ``pll.yaml``."""
    return shipped_config("pll_refgen", "pll.yaml")


def load_config(path: str | Path | None = None) -> RefgenConfig:
    """Load and validate the PLL and reference settings.

    Parameters
    ----------
    path : str or Path, optional
        A YAML file with the keys of ``config/pll.yaml``; the shipped file if omitted.

    Returns
    -------
    RefgenConfig
    """
    file = Path(path) if path is not None else default_config_path()
    return config_from_dict(read_yaml(file, "settings file"), where=str(file))
