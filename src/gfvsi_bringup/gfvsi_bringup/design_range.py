"""Where a scenario takes the grid outside the box the active controller was designed for.

The plant accepts any grid impedance (an L_Th of 1 H, 1 900 times the paper's box, is a valid experiment), but the
results there say nothing about the design. Each controller preset names its box in its design or gains file
(``design_box``, :mod:`gfvsi_common.design_box`); :func:`range_warnings` plays the scenario's timeline (initial
values, events, controller swaps) and returns one warning each time the controller in charge starts to run with a
parameter outside its box (one that stays outside over several events is warned about once). The runner prints them
as the run reaches them; the report lists them.
"""

from __future__ import annotations

import functools
import inspect
from dataclasses import dataclass
from pathlib import Path

from gfvsi_common import registry
from gfvsi_common.design_box import BOUNDED, DesignBox
from gfvsi_interfaces.schema import PLANT_NODE
from inverter_plant import SystemParameters, load_parameters
from inverter_plant.simulator import InverterPlant

from .scenario import Scenario

__all__ = ["RangeWarning", "controller_file", "design_box", "load_controller_file", "preset_file", "range_warnings"]


def preset_file(preset: str, system: str | Path | SystemParameters | None = None) -> Path:
    """Return the file of ``preset`` for the inverter ``system`` (None: Table I's shipped one), as its node finds it.

    ``system`` is the inverter's system file (whose folder holds its own files) or its parameters; the preset's row
    finds the file (:attr:`gfvsi_common.registry.ControllerPreset.shipped_file`; hinf's and PR's search is
    :func:`inverter_plant.identity.file_for_system`, which raises :class:`inverter_plant.identity.NoFileForSystem` if
    there is none).
    """
    row = registry.preset(preset)
    return row.shipped_file(load_parameters() if system is None else
                            system if isinstance(system, SystemParameters) else Path(system))


def controller_file(scenario: Scenario, preset: str, system: str | Path | SystemParameters | None = None) -> Path:
    """Return the file controller ``preset`` runs in ``scenario``.

    Its ``initial`` file parameter (:attr:`gfvsi_common.registry.ControllerPreset.file_parameter`), else the
    preset's file for ``system`` (default: the scenario's system file).
    """
    row = registry.preset(preset)
    given = scenario.initial.get(row.node, {}).get(row.file_parameter)
    if given:
        return Path(given)
    return preset_file(preset, system if system is not None else scenario.system)


def load_controller_file(preset: str, file: Path, plant: SystemParameters | None = None) -> DesignBox | None:
    """Read the tuning ``file`` of ``preset``; return its design box (None if it does not say).

    Raises
    ------
    ParameterError
        If the file is not a valid file of the preset, or (with ``plant``) was made for another inverter
        (:class:`inverter_plant.identity.PlantMismatch`).
    """
    return registry.preset(preset).design_box(file, plant)


@functools.cache
def design_box(preset: str, file: Path | None = None) -> DesignBox | None:
    """Return the grid box controller ``preset``'s ``file`` was designed for.

    ``file`` defaults to the one the preset ships for the shipped system. Read once per process and file (the
    files do not change while it runs); None if the file does not say.
    """
    return load_controller_file(preset, preset_file(preset) if file is None else file)


@dataclass(frozen=True)
class RangeWarning:
    """Controller ``controller`` in charge while plant parameter ``parameter`` is ``value``, outside ``box``.

    ``t_s`` is the scenario time it starts (s; ``-warmup`` for the initial values).
    """

    t_s: float
    controller: str
    parameter: str
    value: float
    box: DesignBox

    @property
    def message(self) -> str:
        """One line for the run log and the report."""
        return (f"t = {self.t_s:g} s: {self.box.show(self.parameter, self.value)} is outside the range "
                f"{self.controller} was designed for ({self.box.range_text(self.parameter)}); its results from here "
                "on are off its design")


def range_warnings(scenario: Scenario) -> list[RangeWarning]:
    """List, in time order, each time the controller in charge starts to run with a grid parameter outside its box.

    The grid starts at the plant's defaults (:class:`inverter_plant.simulator.InverterPlant`).

    Parameters
    ----------
    scenario : Scenario
        A validated scenario (its ``controllers``, the first active, swapped by ``active`` events).
    """
    defaults = inspect.signature(InverterPlant).parameters  # the plant's grid before any parameter is set
    grid = {name: float(defaults[name].default) for name in BOUNDED}
    node_preset = {registry.preset(preset).node: preset for preset in scenario.controllers}
    active = {preset: preset == scenario.controller for preset in scenario.controllers}
    boxes = {preset: design_box(preset, controller_file(scenario, preset)) for preset in scenario.controllers}
    timeline = [(-scenario.warmup, [(node, name, value) for node, values in scenario.initial.items()
                                    for name, value in values.items()])]
    for event in scenario.events:
        if timeline[-1][0] != event.t:
            timeline.append((event.t, []))
        timeline[-1][1].append((event.node, event.parameter, event.value))
    warnings: list[RangeWarning] = []
    outside: set[tuple[str, str]] = set()  # (preset, parameter) in charge and outside, warned about already
    for t, changes in timeline:
        for node, name, value in changes:
            if node == PLANT_NODE and name in grid:
                grid[name] = float(value)
            elif node in node_preset and name == "active":
                active[node_preset[node]] = bool(value)
        for preset, box in boxes.items():
            for name, value in grid.items():
                if not active[preset] or box is None or box.contains(name, value):
                    outside.discard((preset, name))
                elif (preset, name) not in outside:
                    outside.add((preset, name))
                    warnings.append(RangeWarning(t, preset, name, value, box))
    return warnings
