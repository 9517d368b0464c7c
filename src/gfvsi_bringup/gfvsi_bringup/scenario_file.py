"""Scenario files (``src/gfvsi_bringup/scenarios/*.yaml``): strict validation before anything starts.

A scenario has ``duration_s``, ``controller`` (a registered preset, :mod:`gfvsi_common.registry`: ``hinf`` |
``hinf_paper`` | ``pr`` | ``pr_paper`` | ``pr_paper_il`` | a third party's) or ``controllers`` (several presets on
different nodes, the first active; events swap them with ``active``),
``warmup_s`` (simulated before t = 0 with the initial parameters, so that t = 0 finds the loop in steady state;
default 0), ``initial`` (node -> {parameter: value}) and ``events`` (a list of ``{t_s, node, parameter, value}`` in
time order); times in s. Parameters are the nodes' ROS parameters, by their names (``l_th``, ``p_ref``, ...). Every
problem is reported at once, naming the file, the line and the key. Values are checked by the same code the nodes
use (the plant model's setters, the reference generator's limit), so a file that validates here is not rejected by a
node later.

pll_refgen's set-points may be given per unit of the run's system, ``p_ref_pu`` / ``q_ref_pu`` (fractions of its
rating ``s_rated``, in ``initial`` and in events), so one scenario runs the same case on any inverter: the loaded
scenario holds them converted to ``p_ref`` (W) / ``q_ref`` (var) with the system the run uses (the scenario's
``system``, or the runner's ``--system``), and that is what the runner sets and writes beside the bag. A scenario
``written_for`` one inverter (the paper's cases: Table I) runs on another per unit of it: its set-points (W, var)
scale with the rating, its grid impedance with the base impedance ``V^2 / S`` (``l_th`` at ``f0``: the same SCR),
its times with the grid period, so the case keeps its operating point, its grid strength and its cycles
(:func:`in_si`, :func:`in_cycles`); on the inverter it was written for the values are exactly as written.

When an event at time t lands (step ``k = (t + warmup) / ts``): the plant's parameters are in force from sample k (its
measurement k shows them), a controller's from its command of step k, and pll_refgen's from the reference of step
k + 1 (the reference of step k was made from the samples of step k - 1, before the event).
"""

from __future__ import annotations

import copy
import dataclasses
from pathlib import Path
from typing import Any

from pydantic import Field, model_validator

from gfvsi_common import registry
from gfvsi_common.config import ParameterError, Problems, number, read_document, validate
from gfvsi_interfaces.schema import PLANT_NODE as PLANT
from gfvsi_interfaces.schema import REFGEN_NODE as REFGEN
from inverter_plant import SystemParameters, load_parameters
from inverter_plant.identity import NoFileForSystem
from inverter_plant.parameters import system_path
from inverter_plant.plant_node import apply_plant_parameter
from inverter_plant.simulator import InverterPlant
from pll_refgen.reference import ReferenceGenerator, SetpointError

from .design_range import controller_file, load_controller_file
from .nodes import CONTROLLER_NODES
from .scenario import Scenario, ScenarioError, ScenarioSpec, scenario_from, scenario_system

# Parameters the runner owns (the gate) or that only make sense at start-up.
_RESERVED = {"run_until_step", "system_file", "watchdog_timeout", "startup_timeout", "clock_period_steps"}
#: pll_refgen's set-points per unit of the system's rating s_rated -> the parameter (W, var) they are converted to
PER_UNIT = {"p_ref_pu": "p_ref", "q_ref_pu": "q_ref"}


def per_unit_scale(params: SystemParameters, written_for: SystemParameters) -> dict[tuple[str, str], float]:
    """Return (node, parameter) -> the factor that takes a value written for ``written_for`` to ``params``.

    Set-points scale with the rating ``s_rated``, ``r_th`` with the base impedance ``z_base``, ``l_th`` with the
    base inductance ``l_base`` (the same SCR); each factor is exactly 1 where the two inverters' values agree
    (``x / x``).
    """
    power = params.s_rated / written_for.s_rated
    return {(REFGEN, "p_ref"): power, (REFGEN, "q_ref"): power, (PLANT, "r_th"): params.z_base / written_for.z_base,
            (PLANT, "l_th"): params.l_base / written_for.l_base}


def in_cycles(spec: ScenarioFile, scale: float) -> ScenarioFile:
    """Return ``spec`` with its times (duration, warm-up, events) times ``scale``, the ratio of the grid periods.

    A scenario written for one inverter keeps its times in cycles of the fundamental on another (``scale`` =
    ``f0`` written for / ``f0`` run on): every segment spans as many cycles, so windows and tails counted in cycles
    fall alike; exactly as written where the two are one frequency (``x / x``).
    """
    return spec.model_copy(update={"duration": spec.duration * scale, "warmup": spec.warmup * scale,
                                   "events": [event.model_copy(update={"t": event.t * scale})
                                              for event in spec.events]})


def in_si(node: str, parameter: str, value: Any, params: SystemParameters,
          written_for: SystemParameters | None = None) -> tuple[str, Any]:
    """Return ``(parameter, value)`` in SI on ``params``: a per-unit set-point (:data:`PER_UNIT`) as its parameter.

    With ``written_for`` (the inverter the value was written for), a set-point in W / var and the grid impedance
    are taken per unit of it (:func:`per_unit_scale`). Anything else is returned as given (a value that is not a
    number too: the check reports it).
    """
    if not isinstance(value, int | float) or isinstance(value, bool):
        return parameter, value
    if node == REFGEN and parameter in PER_UNIT:
        return PER_UNIT[parameter], float(value) * params.s_rated
    if written_for is not None and (factor := per_unit_scale(params, written_for).get((node, parameter))):
        return parameter, value * factor
    return parameter, value


class ScenarioFile(ScenarioSpec):
    """A scenario file to run.

    A duration of at most an hour, a warm-up of at most a minute, exactly one of ``controller`` and ``controllers``.
    """

    duration: float = Field(alias="duration_s", gt=0.0, le=3600.0)
    warmup: float = Field(0.0, alias="warmup_s", ge=0.0, le=60.0)

    @model_validator(mode="after")
    def _one_controller_key(self) -> ScenarioFile:
        if (self.controller is None) == (self.controllers is None):
            raise ValueError("give exactly one of 'controller' (a preset) or 'controllers' (a list, the first active)")
        return self


class _Checker:
    """Plays the file's changes on the nodes' own validation (the plant model, the reference generator).

    The state each valid change leads to is kept; a refused change is recorded and skipped.
    """

    def __init__(self, problems: Problems, params: SystemParameters, controller_nodes: dict[str, str],
                 written_for: SystemParameters | None = None) -> None:
        # controller_nodes: node -> its file parameter, for the nodes that run in the scenario
        self.problems, self.controller_nodes, self.params = problems, controller_nodes, params
        self.written_for = written_for
        self.plant = InverterPlant(params)
        self.reference = ReferenceGenerator(params)
        self.p_ref, self.q_ref = 0.0, 0.0
        self.setpoint_path: tuple[str | int, ...] = ()
        self.active = {node: i == 0 for i, node in enumerate(controller_nodes)}

    def check_active(self, *path: str | int) -> None:
        """Check that exactly one controller publishes commands once a group of changes is applied."""
        on = [node for node, value in self.active.items() if value]
        if len(on) != 1:
            self.problems.add(f"after this change {len(on)} controllers are active ({on}); exactly one must be "
                              "(swap by setting 'active' on both at the same t_s)", *path)

    def check_setpoint(self) -> None:
        """Check that the P/Q pair in force after a group of changes (the runner sets them together) is allowed."""
        try:
            self.reference.check_power(self.p_ref, self.q_ref)
        except SetpointError as error:
            self.problems.add(f"pll_refgen set-point: {error}", *self.setpoint_path)

    def apply(self, node: str, parameter: str, value: Any, *path: str | int) -> None:
        """Check one parameter change against the node's own validation, keeping the state it leads to."""
        key = f"{node}.{parameter}"
        if parameter in _RESERVED:
            self.problems.add(f"'{key}' is set by the runner, not by a scenario"
                              + (" (name the inverter with the scenario's 'system' key or run_scenario --system)"
                                 if parameter == "system_file" else ""), *path)
        elif node == PLANT:
            if parameter == "bridge_model":
                self.problems.add("'bridge_model' is chosen on the command line (--bridge)", *path)
                return
            trial = copy.deepcopy(self.plant)
            try:
                _, value = in_si(node, parameter, number(value, f"'{key}'", ScenarioError), self.params,
                                 self.written_for)
                known = apply_plant_parameter(trial, parameter, value)
            except ScenarioError as error:
                self.problems.add(str(error), *path)
                return
            except ParameterError as error:
                self.problems.add(str(error), *path)
                return
            if not known:
                self.problems.add(f"unknown parameter '{key}'", *path)
                return
            self.plant = trial
        elif node == REFGEN:
            if parameter not in ("p_ref", "q_ref", *PER_UNIT):
                self.problems.add(f"unknown parameter '{key}' (pll_refgen takes p_ref, q_ref, p_ref_pu, q_ref_pu)",
                                  *path)
                return
            try:
                parameter, value = in_si(node, parameter, number(value, f"'{key}'", ScenarioError), self.params,
                                         self.written_for)
                setattr(self, parameter, value)
            except ScenarioError as error:
                self.problems.add(str(error), *path)
                return
            self.setpoint_path = path
        elif node in self.controller_nodes and parameter == self.controller_nodes[node] and path[0] == "initial":
            if not isinstance(value, str) or not value:
                self.problems.add(f"'{key}' must be a file's path (relative to the scenario's folder)", *path)
        elif node in self.controller_nodes:
            if parameter != "active" or not isinstance(value, bool):
                self.problems.add(f"'{key}': a controller takes 'active' (true/false), and at start-up (initial) "
                                  f"'{self.controller_nodes[node]}'", *path)
                return
            self.active[node] = value
            self.setpoint_path = path
        elif node in CONTROLLER_NODES.values():
            self.problems.add(f"node '{node}' does not run in this scenario (controller nodes: "
                              f"{self.controller_nodes})", *path)
        else:
            known_nodes = sorted([PLANT, REFGEN, *self.controller_nodes])
            self.problems.add(f"unknown node '{node}'; nodes are {known_nodes}", *path)


def _on_step(t: float, ts: float) -> bool:
    return abs(t / ts - round(t / ts)) <= 1e-6


def load_scenario_file(
    path: str | Path, controller: str | None = None, params: SystemParameters | None = None,
    system: str | Path | None = None,
) -> Scenario:
    """Read and validate a scenario file.

    The schema (:class:`ScenarioFile`) is checked first, every problem at once; a file that passes it is then
    played on the nodes' own validation, again reporting every problem at once.

    Parameters
    ----------
    path : str or Path
    controller : str, optional
        A preset that replaces the file's ``controller``/``controllers`` (the runner's ``--controller``).
    params : SystemParameters, optional
        The plant's parameters (Ts, limits) when the caller chose the inverter; by default those of ``system``,
        else of the file's ``system`` key, else of the shipped system file. The controllers' files are then found
        by its identity (:func:`.design_range.preset_file`).
    system : path, optional
        The inverter's system file in place of the file's ``system`` key (the runner's ``--system``); the returned
        scenario's ``system`` is it, and the controllers' files are found beside it first.

    Raises
    ------
    ScenarioError
        Naming the file, and the line and key of every problem.
    """
    file = Path(path)
    data, marks, _ = read_document(file, "scenario", ScenarioError)
    spec = validate(data, ScenarioFile, str(file), marks=marks, error=ScenarioError)
    problems = Problems(str(file), data, marks)
    own_system = Path(system) if system is not None else scenario_system(spec.system, file)
    for_system: Path | SystemParameters | None = own_system if params is None else params  # the files' inverter
    if params is None:
        try:
            params = load_parameters(own_system)
        except ParameterError as error:
            at = "" if system is not None else f"{file}:{marks.line('system')}: system: "
            raise ScenarioError(f"{at}the system file cannot be used: {error}") from None
    written_for = None
    if spec.written_for is not None:
        try:
            written_for = load_parameters(system_path(spec.written_for, file.parent))
        except ParameterError as error:
            raise ScenarioError(f"{file}:{marks.line('written_for')}: written_for: {error}") from None
        spec = in_cycles(spec, written_for.f0 / params.f0)
    if not _on_step(spec.warmup, params.ts):
        problems.add(f"{spec.warmup} s is not a whole number of control steps (Ts = {params.ts} s)", "warmup_s")
    listed = [controller] if controller else spec.controllers or [spec.controller or ""]  # one is set (schema)
    key = "controllers" if spec.controllers and not controller else "controller"
    if any(c not in CONTROLLER_NODES for c in listed):
        problems.add(f"must be one of {list(CONTROLLER_NODES)}, got {listed[0]!r}", key)
        problems.check(ScenarioError)
    rows = [registry.preset(c) for c in listed]
    controller_nodes = [row.node for row in rows]
    if len(set(controller_nodes)) != len(controller_nodes):
        problems.add(f"{listed} need the same node twice; run at most one preset per node ({CONTROLLER_NODES})", key)
    check = _Checker(problems, params, {row.node: row.file_parameter for row in rows}, written_for)
    for node, values in spec.initial.items():
        for parameter, value in values.items():
            if parameter in PER_UNIT and PER_UNIT[parameter] in values:
                problems.add(f"give '{parameter}' or '{PER_UNIT[parameter]}', not both", "initial", node, parameter)
            check.apply(node, parameter, value, "initial", node, parameter)
    check.check_setpoint()
    check.check_active("initial")
    scenario = dataclasses.replace(scenario_from(spec, file, listed), system=own_system)
    initial = {node: dict(values) for node, values in scenario.initial.items()}
    for row in rows:
        node, parameter = row.node, row.file_parameter
        given = initial.get(node, {}).get(parameter)
        if given is not None and not (isinstance(given, str) and given):
            continue  # reported as not a path
        if given is not None:
            initial[node][parameter] = str((file.parent / Path(given).expanduser()).resolve())
        where = ("initial", node, parameter) if given is not None else ("system",) if spec.system else (key,)
        _check_controller_file(problems, row.name, dataclasses.replace(scenario, initial=initial), for_system, params,
                               where)
    previous = 0.0
    for i, event in enumerate(spec.events):
        if event.t < previous:
            problems.add(f"{event.t} s is before the previous event ({previous} s): keep events in time order",
                         "events", i, "t_s")
        if event.t >= spec.duration:
            # An event at the end would be logged as applied but never show in the data.
            problems.add(f"{event.t} s is beyond the duration ({spec.duration} s): the run ends before it acts",
                         "events", i, "t_s")
        if not _on_step(event.t, params.ts):
            problems.add(f"{event.t} s is not on a control step (Ts = {params.ts} s)", "events", i, "t_s")
        previous = event.t
        check.apply(event.node, event.parameter, event.value, "events", i)
        if i + 1 == len(spec.events) or spec.events[i + 1].t != event.t:
            check.check_setpoint()
            check.check_active("events", i)
    problems.check(ScenarioError)
    initial = {node: dict(in_si(node, parameter, value, params, written_for) for parameter, value in values.items())
               for node, values in initial.items()}
    events = tuple(event.model_copy(update=dict(zip(("parameter", "value"), in_si(
        event.node, event.parameter, event.value, params, written_for), strict=True))) for event in scenario.events)
    return dataclasses.replace(scenario, initial=initial, events=events)


def _check_controller_file(problems: Problems, preset: str, scenario: Scenario,
                           system: Path | SystemParameters | None, params: SystemParameters,
                           where: tuple[str, ...]) -> None:
    """Check that controller ``preset`` has a file for this inverter and can run it; add the problem at ``where``.

    The file is the scenario's ``initial`` one, else the preset's for ``system``
    (:func:`.design_range.controller_file`). ``where`` is the file's own key when the scenario names it, else the
    key that chose the inverter or the preset.
    """
    row = registry.preset(preset)
    try:
        load_controller_file(preset, controller_file(scenario, preset, system), plant=params)
    except NoFileForSystem as error:
        problems.add(f"{preset}: {error}", *where)
    except ParameterError as error:
        if where[0] == "initial":
            problems.add(str(error), *where)
        else:
            problems.add(f"{preset}'s file cannot run on this system: {error}; name one made for it as "
                         f"initial.{row.node}.{row.file_parameter}", *where)


def event_step(t: float, ts: float) -> int:
    """Return the control step an event time ``t`` (s) lands on."""
    return round(t / ts)


def total_steps(scenario: Scenario, ts: float, duration: float | None = None) -> int:
    """Return the steps of a run: the warm-up and the duration (s; the scenario's unless given)."""
    length = scenario.duration if duration is None else duration
    assert length is not None
    return round((scenario.warmup + length) / ts)
