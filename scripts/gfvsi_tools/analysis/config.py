"""Analysis settings: the shipped ``config/analysis.yaml`` loaded into a validated, frozen dataclass."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml

DEFAULT_CONFIG_PATH = Path(__file__).resolve().parent / "config" / "analysis.yaml"


class ConfigError(ValueError):
    """An analysis configuration file is malformed; the message names the bad key."""


@dataclass(frozen=True)
class HarmonicLimit:
    """IEEE 519 individual odd-harmonic limit for orders ``h_from <= h < h_to``, in % of rated current."""

    h_from: int
    h_to: int
    limit_pct: float


@dataclass(frozen=True)
class AnalysisConfig:
    """Settings of the bag analysis (see ``config/analysis.yaml`` for the meaning of each field)."""

    window_cycles: int = 12
    max_order: int = 50
    min_window_cycles: int = 2
    odd_limits: tuple[HarmonicLimit, ...] = (
        HarmonicLimit(2, 11, 4.0),
        HarmonicLimit(11, 17, 2.0),
        HarmonicLimit(17, 23, 1.5),
        HarmonicLimit(23, 35, 0.6),
        HarmonicLimit(35, 51, 0.3),
    )
    even_fraction: float = 0.25
    tdd_limit_pct: float = 5.0
    settling_bands_pct: tuple[float, ...] = (5.0, 2.0)
    steady_cycles: int = 2
    fit_max_order: int = 15
    min_step_pct: float = 1.0
    osc_min_cycles: int = 4
    osc_growth_per_cycle: float = 1.05
    osc_min_error_pct: float = 2.0

    def harmonic_limit_pct(self, order: int) -> float:
        """IEEE 519 limit of harmonic ``order`` (>= 2) in % of rated current; even orders get ``even_fraction``."""
        for band in self.odd_limits:
            if band.h_from <= order < band.h_to:
                return band.limit_pct * (self.even_fraction if order % 2 == 0 else 1.0)
        raise ConfigError(f"ieee519.odd_limits_pct: no band covers harmonic order {order}; extend the table")


def _section(data: dict[str, Any], name: str) -> dict[str, Any]:
    section = data.get(name)
    if not isinstance(section, dict):
        raise ConfigError(f"'{name}' must be a mapping, got {section!r}")
    return section


def _number(section: dict[str, Any], path: str, key: str, *, integer: bool = False, minimum: float = 0.0) -> Any:
    if key not in section:
        raise ConfigError(f"missing key '{path}.{key}'")
    value = section[key]
    ok = isinstance(value, int) if integer else isinstance(value, (int, float))
    if isinstance(value, bool) or not ok or value != value or value < minimum:
        kind = "an integer" if integer else "a number"
        raise ConfigError(f"'{path}.{key}' must be {kind} >= {minimum}, got {value!r}")
    return int(value) if integer else float(value)


def _check_unknown(section: dict[str, Any], path: str, known: set[str]) -> None:
    unknown = sorted(set(section) - known)
    if unknown:
        raise ConfigError(f"unknown key(s) in '{path}': {', '.join(unknown)} (known: {', '.join(sorted(known))})")


def load_analysis_config(path: str | Path | None = None) -> AnalysisConfig:
    """Load and validate an analysis configuration file.

    Parameters
    ----------
    path : str or Path, optional
        YAML file; defaults to the shipped ``config/analysis.yaml``.

    Returns
    -------
    AnalysisConfig

    Raises
    ------
    ConfigError
        If a key is missing, unknown or out of range; the message names it.
    """
    file = Path(path) if path is not None else DEFAULT_CONFIG_PATH
    try:
        data = yaml.safe_load(file.read_text(encoding="utf-8"))
    except (OSError, yaml.YAMLError) as err:
        raise ConfigError(f"cannot read analysis config {file}: {err}") from err
    if not isinstance(data, dict):
        raise ConfigError(f"{file}: top level must be a mapping")
    _check_unknown(data, "<top>", {"harmonics", "ieee519", "settling", "oscillation"})

    harm = _section(data, "harmonics")
    _check_unknown(harm, "harmonics", {"window_cycles", "max_order", "min_window_cycles"})
    window_cycles = _number(harm, "harmonics", "window_cycles", integer=True, minimum=1)
    max_order = _number(harm, "harmonics", "max_order", integer=True, minimum=2)
    min_window_cycles = _number(harm, "harmonics", "min_window_cycles", integer=True, minimum=1)
    if min_window_cycles > window_cycles:
        raise ConfigError("'harmonics.min_window_cycles' must not exceed 'harmonics.window_cycles'")

    ieee = _section(data, "ieee519")
    _check_unknown(ieee, "ieee519", {"odd_limits_pct", "even_fraction", "tdd_limit_pct"})
    rows = ieee.get("odd_limits_pct")
    if not isinstance(rows, list) or not rows:
        raise ConfigError("'ieee519.odd_limits_pct' must be a non-empty list of [h_from, h_to_exclusive, limit_pct]")
    limits = []
    for i, row in enumerate(rows):
        if (
            not isinstance(row, list)
            or len(row) != 3
            or not all(isinstance(x, int) and not isinstance(x, bool) for x in row[:2])
            or not isinstance(row[2], (int, float))
            or row[0] >= row[1]
            or row[2] <= 0
        ):
            raise ConfigError(
                f"'ieee519.odd_limits_pct[{i}]' must be [h_from, h_to > h_from, limit_pct > 0], got {row!r}"
            )
        limits.append(HarmonicLimit(row[0], row[1], float(row[2])))

    settle = _section(data, "settling")
    _check_unknown(settle, "settling", {"bands_pct", "steady_cycles", "fit_max_order", "min_step_pct"})
    bands = settle.get("bands_pct")
    if not isinstance(bands, list) or not bands or not all(isinstance(b, (int, float)) and 0 < b < 100 for b in bands):
        raise ConfigError(f"'settling.bands_pct' must be a list of percentages in (0, 100), got {bands!r}")

    osc = _section(data, "oscillation")
    _check_unknown(osc, "oscillation", {"min_cycles", "growth_per_cycle", "min_error_pct"})

    config = AnalysisConfig(
        window_cycles=window_cycles,
        max_order=max_order,
        min_window_cycles=min_window_cycles,
        odd_limits=tuple(limits),
        even_fraction=_number(ieee, "ieee519", "even_fraction"),
        tdd_limit_pct=_number(ieee, "ieee519", "tdd_limit_pct"),
        settling_bands_pct=tuple(float(b) for b in bands),
        steady_cycles=_number(settle, "settling", "steady_cycles", integer=True, minimum=1),
        fit_max_order=_number(settle, "settling", "fit_max_order", integer=True, minimum=1),
        min_step_pct=_number(settle, "settling", "min_step_pct"),
        osc_min_cycles=_number(osc, "oscillation", "min_cycles", integer=True, minimum=3),
        osc_growth_per_cycle=_number(osc, "oscillation", "growth_per_cycle", minimum=1.0),
        osc_min_error_pct=_number(osc, "oscillation", "min_error_pct"),
    )
    for order in range(2, max_order + 1):
        config.harmonic_limit_pct(order)
    return config
