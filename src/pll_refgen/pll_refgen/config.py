"""Settings of the PLL and of the reference generator, loaded from ``config/pll.yaml`` and validated.

The model defaults equal the shipped YAML file; the rated values of the inverter (power, voltage, frequency,
sample period) are not settings of this package, they come from :func:`inverter_plant.load_parameters`.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

from pydantic import Field

from gfvsi_common.config import ConfigModel, ParameterError, load_model, shipped_config, validate

__all__ = ["ParameterError", "PllSettings", "ReferenceSettings", "RefgenConfig", "config_from_dict",
           "default_config_path", "load_config"]


class PllSettings(ConfigModel):
    """Tuning of :class:`pll_refgen.SogiPll` (keyword arguments of its constructor).

    Attributes
    ----------
    k : float
        SOGI gain (dimensionless), > 0.
    settling_time : float
        2 % settling time of the linearised PLL in s, > 0 (YAML key ``settling_time_s``).
    damping : float
        Damping ratio of the linearised PLL, > 0.
    v_floor_pu : float
        Phase-detector amplitude-normalisation floor, fraction of the nominal voltage, in (0, 1).
    f_min_pu, f_max_pu : float
        Frequency clamp, fractions of the nominal frequency, in (0, 1) and > 1.
    """

    complete_in_file = True

    k: float = Field(math.sqrt(2.0), gt=0.0)
    settling_time: float = Field(0.05, alias="settling_time_s", gt=0.0)
    damping: float = Field(1.0, gt=0.0)
    v_floor_pu: float = Field(0.1, gt=0.0, lt=1.0)
    f_min_pu: float = Field(0.8, gt=0.0, lt=1.0)
    f_max_pu: float = Field(1.2, gt=1.0)


class ReferenceSettings(ConfigModel):
    """Limits of :class:`pll_refgen.ReferenceGenerator`.

    Attributes
    ----------
    current_limit_pu : float
        Largest current amplitude a set-point may need at nominal voltage, multiple of the rated peak current, > 0.
    v_floor_pu : float
        Floor of the voltage in the ``i_ref`` division, fraction of the nominal RMS voltage, in (0, 1].
    """

    complete_in_file = True

    current_limit_pu: float = Field(1.5, gt=0.0)
    v_floor_pu: float = Field(0.5, gt=0.0, le=1.0)


class RefgenConfig(ConfigModel):
    """Everything in ``config/pll.yaml``; a file gives both sections and every key of each."""

    complete_in_file = True

    pll: PllSettings = Field(default_factory=PllSettings)
    reference: ReferenceSettings = Field(default_factory=ReferenceSettings)


def config_from_dict(data: Any, where: str = "<dict>", *, by_name: bool = False) -> RefgenConfig:
    """Validate the content of a ``pll.yaml`` file.

    Parameters
    ----------
    data : mapping
        ``{"pll": {...}, "reference": {...}}`` with every key of :class:`PllSettings` and :class:`ReferenceSettings`.
    where : str
        Name of the source, used in error messages.
    by_name : bool
        Keys are attribute names (``settling_time``, as the node's parameters) rather than the YAML keys.

    Raises
    ------
    gfvsi_common.config.ParameterError
        Naming every missing, unknown or out-of-range key, e.g. ``pll.damping: must be > 0.0, got -1.0``.
    """
    return validate(data, RefgenConfig, where, by_name=by_name)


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

    Raises
    ------
    gfvsi_common.config.ParameterError
        Naming the file, and the line and key of every problem.
    """
    return load_model(path if path is not None else default_config_path(), RefgenConfig, "settings file")
