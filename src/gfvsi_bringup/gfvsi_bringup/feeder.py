"""Feeder files (``src/gfvsi_bringup/feeders/*.yaml``): several inverters on one radial feeder, strictly validated.

A feeder file says where the inverters are and what joins them; a scenario says what they are asked to do (its
set-points and events apply to every unit, its plant events to the feeder's head)::

    source: {l_th_h: 1.15e-3, r_th_ohm: 0.0}      # the Thevenin impedance at the head
    lines:                                         # optional: radial line segments, each from its parent bus
      - {parent: -1, l_h: 2.0e-4, r_ohm: 0.03}     #   bus 0, from the source's terminals (-1)
    units:
      - {preset: hinf}                             # at the source's terminals (bus -1), connected from the start
      - {preset: pr, bus: 0, connect_at_s: 0.1}    # closes its breaker at t = 0.1 s
      - {preset: hinf, system: other_inverter.yaml}   # its own system file, relative to the feeder file

Every problem is reported at once, naming the file, the line and the key (:mod:`gfvsi_common.config`). The network is
:mod:`inverter_plant.network`; ``fleet`` (:mod:`gfvsi_tools.fleet`) runs a feeder file with a scenario in process.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from pydantic import Field, model_validator

from gfvsi_common.config import ConfigModel, ParameterError, load_model, shipped_config
from inverter_plant import SystemParameters, load_parameters
from inverter_plant.network import FeederLine, Unit

from .nodes import Preset

__all__ = ["Feeder", "FeederError", "load_feeder", "shipped_feeder"]


class FeederError(ParameterError):
    """A feeder file is malformed; the message names the file, the line and the key."""


class _Source(ConfigModel):
    l_th: float = Field(alias="l_th_h", ge=0.0)
    r_th: float = Field(0.0, alias="r_th_ohm", ge=0.0)


class _Line(ConfigModel):
    parent: int = Field(ge=-1)
    l_h: float = Field(ge=0.0)
    r_ohm: float = Field(0.0, ge=0.0)


class _Unit(ConfigModel):
    preset: Preset
    bus: int = Field(-1, ge=-1)
    connect_at_s: float | None = Field(None, ge=0.0)
    system: str | None = Field(None, min_length=1)


class _FeederFile(ConfigModel):
    source: _Source
    lines: list[_Line] = Field(default_factory=list)
    units: list[_Unit] = Field(min_length=1)

    @model_validator(mode="after")
    def _topology(self) -> _FeederFile:
        problems = [f"lines[{b}].parent is {line.parent}: a line starts at the source (-1) or a bus before it "
                    f"(0..{b - 1})" for b, line in enumerate(self.lines) if line.parent >= b]
        problems += [f"units[{k}].bus is {unit.bus}: the buses are -1 (the source's terminals) to "
                     f"{len(self.lines) - 1}" for k, unit in enumerate(self.units) if unit.bus >= len(self.lines)]
        if all(unit.connect_at_s is not None for unit in self.units):
            problems.append("every unit connects later: at least one must be connected from the start")
        if problems:
            raise ValueError("; ".join(problems))
        return self


@dataclass(frozen=True)
class Feeder:
    """A validated feeder: the head's impedance (H, Ohm), the lines, the units and each unit's preset and start."""

    path: Path
    l_th: float
    r_th: float
    lines: tuple[FeederLine, ...]
    units: tuple[Unit, ...]
    presets: tuple[str, ...]
    connect_at_s: tuple[float | None, ...]


def shipped_feeder(name: str) -> Path:
    """Path of a feeder shipped in gfvsi_bringup's ``feeders/`` (e.g. ``"feeder_plugin.yaml"``)."""
    return shipped_config("gfvsi_bringup", name if name.endswith(".yaml") else f"{name}.yaml", folder="feeders")


def load_feeder(path: str | Path) -> Feeder:
    """Read and validate a feeder file; each unit's system file is loaded (relative paths: beside the feeder file).

    Raises
    ------
    FeederError
        Naming the file, line and key of every problem, a system file that cannot be read, or units whose control
        periods differ (the network runs one).
    """
    file = Path(path)
    spec = load_model(file, _FeederFile, "feeder file", FeederError)
    systems: dict[str | None, SystemParameters] = {}
    units = []
    for k, unit in enumerate(spec.units):
        if unit.system not in systems:
            try:
                systems[unit.system] = load_parameters(None if unit.system is None else file.parent / unit.system)
            except ParameterError as error:
                raise FeederError(f"{file}: units[{k}].system: {error}") from None
        units.append(Unit(systems[unit.system], unit.bus))
    if len({round(u.params.ts, 15) for u in units}) > 1:
        raise FeederError(f"{file}: the units' control periods differ ({sorted({u.params.ts for u in units})} s); "
                          "the network runs one")
    return Feeder(file, spec.source.l_th, spec.source.r_th,
                  tuple(FeederLine(line.parent, line.l_h, line.r_ohm) for line in spec.lines), tuple(units),
                  tuple(unit.preset for unit in spec.units), tuple(unit.connect_at_s for unit in spec.units))
