"""Analysis settings: the shipped ``config/analysis.yaml`` validated by the common path, then a frozen dataclass."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Annotated

from pydantic import Field, field_validator, model_validator

from gfvsi_common.config import ConfigModel, FromList, ParameterError, load_model

DEFAULT_CONFIG_PATH = Path(__file__).resolve().parent / "config" / "analysis.yaml"

NonNegative = Annotated[float, Field(ge=0.0)]


class ConfigError(ParameterError):
    """An analysis configuration file is malformed; the message names the file, the line and the bad key."""


@dataclass(frozen=True)
class HarmonicLimit:
    """IEEE 519 individual odd-harmonic limit for orders ``h_from <= h < h_to``, in % of rated current."""

    h_from: int
    h_to: int
    limit_pct: float


@dataclass(frozen=True)
class AnalysisConfig:
    """Settings of the bag analysis (see ``config/analysis.yaml`` for the meaning of each field)."""

    window_cycles: int
    max_order: int
    min_window_cycles: int
    odd_limits: tuple[HarmonicLimit, ...]
    even_fraction: float
    tdd_limit_pct: float
    settling_bands_pct: tuple[float, ...]
    steady_cycles: int
    fit_max_order: int
    min_step_pct: float
    osc_min_cycles: int
    osc_growth_per_cycle: float
    osc_min_error_pct: float

    def harmonic_limit_pct(self, order: int) -> float:
        """IEEE 519 limit of harmonic ``order`` (>= 2) in % of rated current; even orders get ``even_fraction``."""
        for band in self.odd_limits:
            if band.h_from <= order < band.h_to:
                return band.limit_pct * (self.even_fraction if order % 2 == 0 else 1.0)
        raise ConfigError(f"ieee519.odd_limits_pct: no band covers harmonic order {order}; extend the table")


class _Harmonics(ConfigModel):
    """``harmonics``: the IEC 61000-4-7 window and the orders analysed."""

    window_cycles: int = Field(ge=1)
    max_order: int = Field(ge=2)
    min_window_cycles: int = Field(ge=1)

    @model_validator(mode="after")
    def _shorter_window(self) -> _Harmonics:
        if self.min_window_cycles > self.window_cycles:
            raise ValueError(f"min_window_cycles ({self.min_window_cycles}) must not exceed window_cycles "
                             f"({self.window_cycles})")
        return self


class _Ieee519(ConfigModel):
    """``ieee519``: the current-distortion limits."""

    #: [h_from, h_to_exclusive, limit_pct] rows
    odd_limits_pct: list[Annotated[tuple[int, int, Annotated[float, Field(gt=0.0)]], FromList]] = Field(min_length=1)
    even_fraction: NonNegative
    tdd_limit_pct: NonNegative

    @field_validator("odd_limits_pct")
    @classmethod
    def _ordered_bands(cls, rows: list[tuple[int, int, float]]) -> list[tuple[int, int, float]]:
        bad = [list(row) for row in rows if row[0] >= row[1]]
        if bad:
            raise ValueError(f"each row is [h_from, h_to > h_from, limit_pct > 0], got {bad}")
        return rows


class _Settling(ConfigModel):
    """``settling``: settling bands and the steady-state fit."""

    bands_pct: list[Annotated[float, Field(gt=0.0, lt=100.0)]] = Field(min_length=1)
    steady_cycles: int = Field(ge=1)
    fit_max_order: int = Field(ge=1)
    min_step_pct: NonNegative


class _Oscillation(ConfigModel):
    """``oscillation``: what counts as a growing oscillation."""

    min_cycles: int = Field(ge=3)
    growth_per_cycle: float = Field(ge=1.0)
    min_error_pct: NonNegative


class AnalysisFile(ConfigModel):
    """The content of an analysis configuration file."""

    harmonics: _Harmonics
    ieee519: _Ieee519
    settling: _Settling
    oscillation: _Oscillation

    @model_validator(mode="after")
    def _every_order_has_a_limit(self) -> AnalysisFile:
        covered = {h for h_from, h_to, _ in self.ieee519.odd_limits_pct for h in range(h_from, h_to)}
        missing = [h for h in range(2, self.harmonics.max_order + 1) if h not in covered]
        if missing:
            raise ValueError(f"ieee519.odd_limits_pct: no band covers harmonic order(s) {missing} "
                             f"(up to harmonics.max_order = {self.harmonics.max_order}); extend the table")
        return self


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
        Naming the file, and the line and key of every missing, unknown or out-of-range key.
    """
    f = load_model(path if path is not None else DEFAULT_CONFIG_PATH, AnalysisFile, "analysis config", ConfigError)
    return AnalysisConfig(
        window_cycles=f.harmonics.window_cycles,
        max_order=f.harmonics.max_order,
        min_window_cycles=f.harmonics.min_window_cycles,
        odd_limits=tuple(HarmonicLimit(*row) for row in f.ieee519.odd_limits_pct),
        even_fraction=f.ieee519.even_fraction,
        tdd_limit_pct=f.ieee519.tdd_limit_pct,
        settling_bands_pct=tuple(f.settling.bands_pct),
        steady_cycles=f.settling.steady_cycles,
        fit_max_order=f.settling.fit_max_order,
        min_step_pct=f.settling.min_step_pct,
        osc_min_cycles=f.oscillation.min_cycles,
        osc_growth_per_cycle=f.oscillation.growth_per_cycle,
        osc_min_error_pct=f.oscillation.min_error_pct,
    )
