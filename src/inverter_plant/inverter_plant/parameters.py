"""System parameters of the grid-feeding VSI (paper Table I), loaded from ``config/system.yaml`` and validated."""

from __future__ import annotations

import math
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any, Literal

from pydantic import Field, field_validator

from gfvsi_common.config import ConfigModel, ParameterError, load_model, shipped_config, validate
from gfvsi_common.design_box import Range

from .sensors import SensorsSpec

__all__ = ["HARMONIC_ORDERS", "SHIPPED", "Harmonic", "ParameterError", "SystemParameters", "default_parameters_path",
           "load_parameters", "parameters_from_dict", "system_path"]

HARMONIC_ORDERS = (3, 5, 7)
# pydantic checks a file's orders against HARMONIC_ORDERS; in code an order is an int (GridSource checks it).
if TYPE_CHECKING:
    HarmonicOrder = int
else:
    HarmonicOrder = Literal[HARMONIC_ORDERS]

Positive = Annotated[float, Field(gt=0.0)]


class Harmonic(ConfigModel):
    """One grid-voltage harmonic: amplitude as a fraction of the fundamental, phase in rad."""

    amplitude: float = Field(0.0, alias="amplitude_pu", ge=0.0, le=1.0)
    phase: float = Field(0.0, alias="phase_rad")


class GridSpec(ConfigModel):
    """The grid voltage source (Thevenin emf): its harmonics, every modelled order present (zero if not given)."""

    harmonics: dict[HarmonicOrder, Harmonic] = Field(default_factory=dict)

    @field_validator("harmonics")
    @classmethod
    def _every_order(cls, value: dict[int, Harmonic]) -> dict[int, Harmonic]:
        return {order: value.get(order, Harmonic()) for order in HARMONIC_ORDERS}


class SystemParameters(ConfigModel):
    """Validated plant parameters, SI units; attribute ``l_f`` is YAML key ``l_f_h`` (see ``config/system.yaml``)."""

    v_rms: Positive
    f0: Positive = Field(alias="f0_hz")
    s_rated: Positive
    pf: float = Field(gt=0.0, le=1.0)
    v_dc: Positive
    f_sw: Positive = Field(alias="f_sw_hz")
    l_f: Positive = Field(alias="l_f_h")
    l_g: Positive = Field(alias="l_g_h")
    c_f: Positive = Field(alias="c_f_f")
    r_f: Positive = Field(alias="r_f_ohm")
    r_g: Positive = Field(alias="r_g_ohm")
    l_th_range: Range = Field(alias="l_th_range_h")
    r_th_range: Range = Field(alias="r_th_range_ohm")
    trip_current_pu: Positive = 2.0
    grid: GridSpec = Field(default_factory=GridSpec)
    #: the measurement chain of each measured signal (:mod:`.sensors`); off by default. Not part of the inverter's
    #: identity (:data:`.identity.IDENTITY_KEYS`): a controller is designed for the power stage, not its sensors.
    sensors: SensorsSpec = Field(default_factory=SensorsSpec)

    @property
    def harmonics(self) -> dict[int, Harmonic]:
        """Harmonic order -> :class:`Harmonic` of the grid emf, every order of :data:`HARMONIC_ORDERS`."""
        return self.grid.harmonics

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
    def z_base(self) -> float:
        """Base impedance in Ohm, ``v_rms^2 / s_rated``: a grid of SCR k has ``|Z| = z_base / k``."""
        return self.v_rms**2 / self.s_rated

    @property
    def l_base(self) -> float:
        """Base inductance in H, ``z_base / omega0``: an inductive grid of SCR k has ``L_Th = l_base / k``."""
        return self.z_base / self.omega0

    @property
    def trip_current(self) -> float:
        """Default over-current trip level in A."""
        return self.trip_current_pu * self.i_rated_peak


def parameters_from_dict(data: Any, where: str = "<dict>") -> SystemParameters:
    """Validate a mapping of parameters (the YAML content, keys as in ``config/system.yaml``).

    Raises
    ------
    ParameterError
        Naming every missing, unknown or out-of-range key.
    """
    return validate(data, SystemParameters, where)


def default_parameters_path() -> Path:
    """Path of the shipped ``system.yaml``."""
    return shipped_config("inverter_plant", "system.yaml")


#: The name by which a file refers to the shipped system file (Table I) wherever it lies.
SHIPPED = "shipped"


def system_path(name: str, folder: Path) -> Path:
    """Return the system file a file in ``folder`` names: :data:`SHIPPED`, or a path relative to ``folder``."""
    return default_parameters_path() if name == SHIPPED else folder / Path(name).expanduser()


def load_parameters(path: str | Path | None = None) -> SystemParameters:
    """Load and validate the system parameters.

    Parameters
    ----------
    path : str or Path, optional
        A YAML file with the keys of ``config/system.yaml``; the shipped file (paper Table I) if omitted.

    Returns
    -------
    SystemParameters

    Raises
    ------
    ParameterError
        Naming the file, and the line and key of every problem.
    """
    return load_model(path if path is not None else default_parameters_path(), SystemParameters, "parameter file")
