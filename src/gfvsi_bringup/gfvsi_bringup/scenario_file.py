"""Scenario files (``src/gfvsi_bringup/scenarios/*.yaml``): strict validation before anything starts.

A scenario has ``duration`` (s), ``controller`` (a preset: ``hinf`` | ``hinf_paper`` | ``pr`` | ``pr_paper``) or
``controllers`` (several presets on different nodes, the first active; events swap them with ``active``), ``warmup``
(s simulated before t = 0 with the initial parameters, so that t = 0 finds the loop in steady state; default 0),
``initial`` (node -> {parameter: value}) and ``events`` (a list of ``{t, node, parameter, value}`` in time order).
Every error names the file, the line and the key. Values are checked by the same code the nodes use (the plant
model's setters, the reference generator's limit), so a file that validates here is not rejected by a node later.

When an event at time t lands (step ``k = (t + warmup) / ts``): the plant's parameters are in force from sample k (its
measurement k shows them), a controller's from its command of step k, and pll_refgen's from the reference of step
k + 1 (the reference of step k was made from the samples of step k - 1, before the event).
"""

from __future__ import annotations

import copy
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml

from gfvsi_common.config import ParameterError
from gfvsi_interfaces.schema import PLANT_NODE as PLANT
from gfvsi_interfaces.schema import REFGEN_NODE as REFGEN
from inverter_plant import SystemParameters, load_parameters
from inverter_plant.plant_node import apply_plant_parameter
from inverter_plant.simulator import InverterPlant
from pll_refgen.reference import ReferenceGenerator, SetpointError

from .nodes import CONTROLLER_NODES
from .scenario import Scenario, ScenarioError, parse_scenario

# Parameters the runner owns (the gate) or that only make sense at start-up.
_RESERVED = {"run_until_step", "system_file", "watchdog_timeout", "clock_period_steps"}
_TOP_KEYS = ("duration", "controller", "controllers", "warmup", "initial", "events")
_EVENT_KEYS = ("t", "node", "parameter", "value")


@dataclass(frozen=True)
class _Marks:
    """Line numbers (1-based) of the keys and list items of a YAML document."""

    node: yaml.Node | None

    def line(self, *path: str | int) -> int | None:
        node = self.node
        line = None if node is None else node.start_mark.line + 1
        for key in path:
            if isinstance(node, yaml.MappingNode):
                found = next(((k, v) for k, v in node.value if k.value == key), None)
                if found is None:
                    return line
                line, node = found[0].start_mark.line + 1, found[1]
            elif isinstance(node, yaml.SequenceNode) and isinstance(key, int) and key < len(node.value):
                node = node.value[key]
                line = node.start_mark.line + 1
            else:
                return line
        return line


class _Checker:
    def __init__(self, path: Path, marks: _Marks, params: SystemParameters) -> None:
        self.path, self.marks, self.params = path, marks, params
        self.plant = InverterPlant(params)
        self.reference = ReferenceGenerator(params)
        self.p_ref, self.q_ref = 0.0, 0.0
        self.setpoint_path: tuple[str | int, ...] = ()
        self.active: dict[str, bool] = {}

    def check_active(self, *path: str | int) -> None:
        """Exactly one controller publishes commands once a group of changes is applied."""
        on = [node for node, value in self.active.items() if value]
        if len(on) != 1:
            raise self.fail(f"after this change {len(on)} controllers are active ({on}); exactly one must be "
                            "(swap by setting 'active' on both at the same t)", *path)

    def check_setpoint(self) -> None:
        """The P/Q pair in force after a group of changes (the runner sets them together) must be allowed."""
        try:
            self.reference.check_power(self.p_ref, self.q_ref)
        except SetpointError as error:
            raise self.fail(f"pll_refgen set-point: {error}", *self.setpoint_path) from error

    def fail(self, message: str, *path: str | int) -> ScenarioError:
        line = self.marks.line(*path)
        where = f"{self.path}:{line}" if line else str(self.path)
        return ScenarioError(f"{where}: {message}")

    def apply(self, node: str, parameter: str, value: Any, controller_nodes: list[str], *path: str | int) -> None:
        """Check one parameter change against the node's own validation, keeping the state it leads to."""
        key = f"{node}.{parameter}"
        if parameter in _RESERVED:
            raise self.fail(f"'{key}' is set by the runner, not by a scenario", *path)
        if node == PLANT:
            if parameter == "bridge_model":
                raise self.fail("'bridge_model' is chosen on the command line (--bridge)", *path)
            trial = copy.deepcopy(self.plant)
            try:
                known = apply_plant_parameter(trial, parameter, _as_number(value))
            except (ParameterError, TypeError) as error:
                raise self.fail(f"'{key}' = {value!r}: {error}", *path) from error
            if not known:
                raise self.fail(f"unknown parameter '{key}'", *path)
            self.plant = trial
        elif node == REFGEN:
            if parameter not in ("p_ref", "q_ref"):
                raise self.fail(f"unknown parameter '{key}' (pll_refgen takes p_ref, q_ref)", *path)
            try:
                number = _as_number(value)
            except TypeError as error:
                raise self.fail(f"'{key}': {error}", *path) from error
            if parameter == "p_ref":
                self.p_ref = number
            else:
                self.q_ref = number
            self.setpoint_path = path
        elif node in controller_nodes:
            if parameter != "active" or not isinstance(value, bool):
                raise self.fail(f"'{key}': a controller takes only 'active' (true/false)", *path)
            self.active[node] = value
            self.setpoint_path = path
        elif node in CONTROLLER_NODES.values():
            raise self.fail(f"node '{node}' does not run in this scenario (controller nodes: {controller_nodes})",
                            *path)
        else:
            known = sorted([PLANT, REFGEN, *controller_nodes])
            raise self.fail(f"unknown node '{node}'; nodes are {known}", *path)


def _as_number(value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise TypeError(f"expected a number, got {value!r}")
    return float(value)


def load_scenario_file(
    path: str | Path, controller: str | None = None, params: SystemParameters | None = None
) -> Scenario:
    """Read and validate a scenario file.

    Parameters
    ----------
    path : str or Path
    controller : str, optional
        A preset that replaces the file's ``controller``/``controllers`` (the runner's ``--controller``).
    params : SystemParameters, optional
        The plant's parameters (the shipped Table I if omitted): Ts, limits.

    Raises
    ------
    ScenarioError
        Naming the file, the line and the problem.
    """
    file = Path(path)
    params = params or load_parameters()
    try:
        text = file.read_text()
        data = yaml.safe_load(text)
        marks = _Marks(yaml.compose(text))
    except OSError as error:
        raise ScenarioError(f"{file}: cannot read the scenario ({error.strerror})") from error
    except yaml.YAMLError as error:
        raise ScenarioError(f"{file}: not valid YAML: {error}") from error
    check = _Checker(file, marks, params)
    if not isinstance(data, dict):
        raise check.fail("a scenario is a mapping with keys " + ", ".join(_TOP_KEYS))
    unknown = [key for key in data if key not in _TOP_KEYS]
    if unknown:
        raise check.fail(f"unknown key '{unknown[0]}'; keys are {list(_TOP_KEYS)}", unknown[0])
    if "duration" not in data:
        raise check.fail("missing key 'duration'")
    if ("controller" in data) == ("controllers" in data):
        raise check.fail("give exactly one of 'controller' (a preset) or 'controllers' (a list, the first active)")
    duration = data["duration"]
    if isinstance(duration, bool) or not isinstance(duration, (int, float)) or not 0 < duration <= 3600:
        raise check.fail(f"'duration' must be a number of seconds in (0, 3600], got {duration!r}", "duration")
    warmup = data.get("warmup", 0.0)
    if isinstance(warmup, bool) or not isinstance(warmup, (int, float)) or not 0 <= warmup <= 60:
        raise check.fail(f"'warmup' must be a number of seconds in [0, 60], got {warmup!r}", "warmup")
    if abs(warmup / params.ts - round(warmup / params.ts)) > 1e-6:
        raise check.fail(f"'warmup' = {warmup} s is not a whole number of control steps", "warmup")
    listed = [controller] if controller else data.get("controllers", [data.get("controller")])
    key = "controllers" if "controllers" in data and not controller else "controller"
    if not isinstance(listed, list) or not listed:
        raise check.fail(f"'controllers' must be a non-empty list of presets from {list(CONTROLLER_NODES)}", key)
    bad = [c for c in listed if not isinstance(c, str) or c not in CONTROLLER_NODES]
    if bad:
        raise check.fail(f"'{key}' must be one of {list(CONTROLLER_NODES)}, got {bad[0]!r}", key)
    controller_nodes = [CONTROLLER_NODES[c] for c in listed]
    if len(set(controller_nodes)) != len(controller_nodes):
        raise check.fail(f"'{key}': {listed} need the same node twice; run at most one preset per node "
                         f"({CONTROLLER_NODES})", key)
    check.active = {node: i == 0 for i, node in enumerate(controller_nodes)}

    initial = data.get("initial") or {}
    if not isinstance(initial, dict):
        raise check.fail("'initial' must map node names to {parameter: value}", "initial")
    for node, values in initial.items():
        if not isinstance(values, dict):
            raise check.fail(f"'initial.{node}' must be a mapping of parameter: value", "initial", node)
        for parameter, value in values.items():
            check.apply(node, parameter, value, controller_nodes, "initial", node, parameter)
    check.check_setpoint()
    check.check_active("initial")

    events = data.get("events") or []
    if not isinstance(events, list):
        raise check.fail("'events' must be a list of {t, node, parameter, value}", "events")
    previous = 0.0
    for i, event in enumerate(events):
        if not isinstance(event, dict):
            raise check.fail(f"events[{i}] must be a mapping with keys {list(_EVENT_KEYS)}", "events", i)
        extra = [key for key in event if key not in _EVENT_KEYS]
        missing = [key for key in _EVENT_KEYS if key not in event]
        if extra or missing:
            raise check.fail(f"events[{i}]: unknown key(s) {extra}, missing key(s) {missing}", "events", i)
        t = event["t"]
        if isinstance(t, bool) or not isinstance(t, (int, float)) or not math.isfinite(t):
            raise check.fail(f"events[{i}].t must be a number of seconds, got {t!r}", "events", i, "t")
        if t < previous:
            raise check.fail(f"events[{i}].t = {t} s is before the previous event ({previous} s): keep events in "
                             "time order", "events", i, "t")
        if t > duration:
            raise check.fail(f"events[{i}].t = {t} s is beyond the duration ({duration} s)", "events", i, "t")
        if abs(t / params.ts - round(t / params.ts)) > 1e-6:
            raise check.fail(f"events[{i}].t = {t} s is not on a control step (Ts = {params.ts} s)", "events", i, "t")
        previous = t
        check.apply(str(event["node"]), str(event["parameter"]), event["value"], controller_nodes, "events", i)
        if i + 1 == len(events) or not isinstance(events[i + 1], dict) or events[i + 1].get("t") != t:
            check.check_setpoint()
            check.check_active("events", i)
    data = {key: value for key, value in data.items() if key != "controllers"} | {
        "controller": listed[0], "controllers": listed}
    return parse_scenario(data, file)


def event_step(t: float, ts: float) -> int:
    """The control step an event time lands on."""
    return round(t / ts)


def total_steps(scenario: Scenario, ts: float, duration: float | None = None) -> int:
    """Steps of a run: the warm-up and the duration (the scenario's unless given), s."""
    length = scenario.duration if duration is None else duration
    assert length is not None
    return round((scenario.warmup + length) / ts)
