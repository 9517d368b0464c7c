"""The scenario file saved beside a bag, and the run's segmentation at its event times.

The runner writes ``<run>/scenario.yaml`` next to ``<run>/bag/`` with keys ``duration`` (s), ``controller``
(the preset active at the start), ``controllers`` (every preset running, the first active), ``initial``
(node -> {parameter: value}) and ``events`` (list of {t, node, parameter, value}). Other keys are allowed and ignored.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from gfvsi_common.config import shipped_config
from gfvsi_interfaces.schema import PLANT_NODE, REFGEN_NODE

from .nodes import PRESETS


def shipped_scenario(name: str) -> Path:
    """Path of a scenario shipped in gfvsi_bringup's ``scenarios/`` (e.g. ``"case3.yaml"``)."""
    return shipped_config("gfvsi_bringup", name, folder="scenarios")


class ScenarioError(ValueError):
    """A scenario file is malformed; the message names the bad key."""


@dataclass(frozen=True)
class Event:
    """A parameter change at simulation time ``t`` (s)."""

    t: float
    node: str
    parameter: str
    value: Any

    def describe(self) -> str:
        """Short text such as ``inverter_plant.l_th = 0.00053``."""
        return f"{self.node}.{self.parameter} = {self.value}"


@dataclass(frozen=True)
class Scenario:
    """A parsed scenario file.

    Attributes
    ----------
    path : Path or None
        Where it was read from.
    duration : float or None
        Planned run length, s.
    controller : str or None
        The preset active at the start (``hinf``, ``hinf_paper``, ``pr``, ``pr_paper``).
    initial : dict
        node -> {parameter: value} at t = 0.
    events : tuple of Event
        Sorted by time.
    warmup : float
        s simulated before t = 0 with the initial parameters (samples at t < 0), so the run starts in steady state.
    """

    path: Path | None
    duration: float | None
    controller: str | None
    initial: dict[str, dict[str, Any]] = field(default_factory=dict)
    events: tuple[Event, ...] = ()
    warmup: float = 0.0
    controllers: tuple[str, ...] = ()


@dataclass(frozen=True)
class SegmentPlan:
    """A stretch of the run between events, with the P/Q set-points in force.

    Attributes
    ----------
    index : int
        0 for the start of the run.
    warmup : bool
        The samples before t = 0 (the scenario's warm-up), not part of the scenario proper.
    t_start, t_end : float
        Segment bounds, s; samples with ``t_start <= t < t_end`` belong to it (the last segment includes ``t_end``).
    events : tuple of Event
        Events applied at ``t_start`` (empty for the first segment).
    p_ref_w, q_ref_var : float or None
        Active (W) and reactive (var) power set-points, None when the scenario does not say.
    l_th_h, r_th_ohm : float or None
        Grid impedance in force (H, Ohm), None when the scenario does not say.
    """

    index: int
    t_start: float
    t_end: float
    events: tuple[Event, ...]
    p_ref_w: float | None
    q_ref_var: float | None
    warmup: bool = False
    l_th_h: float | None = None
    r_th_ohm: float | None = None

    @property
    def label(self) -> str:
        """Short description of what started the segment."""
        if self.warmup:
            return "warm-up"
        return "start" if not self.events else "; ".join(e.describe() for e in self.events)


def _number(value: Any, where: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise ScenarioError(f"'{where}' must be a finite number, got {value!r}")
    return float(value)


def parse_scenario(data: Any, path: Path | None = None) -> Scenario:
    """Validate the mapping loaded from a scenario file; raises :class:`ScenarioError` naming the bad key."""
    where = f"{path}: " if path else ""
    if not isinstance(data, dict):
        raise ScenarioError(f"{where}a scenario must be a mapping, got {type(data).__name__}")
    duration = None
    if data.get("duration") is not None:
        duration = _number(data["duration"], "duration")
        if duration <= 0:
            raise ScenarioError(f"{where}'duration' must be > 0 s, got {duration}")
    controllers = data.get("controllers")
    if controllers is not None and (not isinstance(controllers, list) or not controllers
                                    or any(c not in PRESETS for c in controllers)):
        raise ScenarioError(f"{where}'controllers' must be a list of presets from {list(PRESETS)}, got {controllers!r}")
    controller = data.get("controller", controllers[0] if controllers else None)
    if controller is not None and controller not in PRESETS:
        raise ScenarioError(f"{where}'controller' must be one of {list(PRESETS)}, got {controller!r}")
    controllers = tuple(controllers or ([controller] if controller else []))
    initial = data.get("initial") or {}
    if not isinstance(initial, dict) or not all(isinstance(v, dict) for v in initial.values()):
        raise ScenarioError(f"{where}'initial' must map node names to {{parameter: value}} mappings")
    events_raw = data.get("events") or []
    if not isinstance(events_raw, list):
        raise ScenarioError(f"{where}'events' must be a list of {{t, node, parameter, value}}")
    events = []
    for i, item in enumerate(events_raw):
        if not isinstance(item, dict):
            raise ScenarioError(f"{where}'events[{i}]' must be a mapping with keys t, node, parameter, value")
        missing = [k for k in ("t", "node", "parameter", "value") if k not in item]
        if missing:
            raise ScenarioError(f"{where}'events[{i}]' lacks key(s) {', '.join(missing)}")
        t = _number(item["t"], f"events[{i}].t")
        if t < 0:
            raise ScenarioError(f"{where}'events[{i}].t' must be >= 0 s, got {t}")
        events.append(Event(t, str(item["node"]), str(item["parameter"]), item["value"]))
    events.sort(key=lambda e: e.t)
    warmup = _number(data.get("warmup", 0.0), "warmup")
    if warmup < 0:
        raise ScenarioError(f"{where}'warmup' must be >= 0 s, got {warmup}")
    return Scenario(path, duration, controller, {str(k): dict(v) for k, v in initial.items()}, tuple(events), warmup,
                    controllers)


def load_scenario(path: str | Path) -> Scenario:
    """Read and validate a scenario YAML file."""
    path = Path(path)
    try:
        data = yaml.safe_load(path.read_text(encoding="utf-8"))
    except (OSError, yaml.YAMLError) as err:
        raise ScenarioError(f"cannot read scenario file {path}: {err}") from err
    return parse_scenario(data, path)


def find_scenario(bag: Path) -> Path | None:
    """The ``scenario.yaml`` saved beside ``bag`` (in its parent run directory), or None."""
    for candidate in (bag.parent / "scenario.yaml", bag / "scenario.yaml"):
        if candidate.is_file():
            return candidate
    return None


def _setpoint(params: dict[str, Any], key: str) -> float | None:
    value = params.get(key)
    return None if value is None else _number(value, f"initial.{key}")


def plan_segments(scenario: Scenario | None, t_start: float, t_end: float) -> list[SegmentPlan]:
    """Split ``[t_start, t_end]`` at the scenario's event times.

    Parameters
    ----------
    scenario : Scenario or None
        None gives a single segment without set-points.
    t_start, t_end : float
        Time span of the recorded data, s.

    Returns
    -------
    list of SegmentPlan
        Events at the same time share a segment; events outside ``(t_start, t_end)`` only update set-points.
    """
    if scenario is None:
        return [SegmentPlan(0, t_start, t_end, (), None, None)]
    refgen = dict(scenario.initial.get(REFGEN_NODE, {}))
    p_ref, q_ref = _setpoint(refgen, "p_ref"), _setpoint(refgen, "q_ref")
    plant = dict(scenario.initial.get(PLANT_NODE, {}))
    grid = {"l_th": _setpoint(plant, "l_th"), "r_th": _setpoint(plant, "r_th")}
    plans: list[SegmentPlan] = []
    if t_start < 0.0 < t_end:
        plans.append(SegmentPlan(0, t_start, 0.0, (), p_ref, q_ref, warmup=True, l_th_h=grid["l_th"],
                                 r_th_ohm=grid["r_th"]))
        t_start = 0.0
    seg_start: float = t_start
    seg_events: tuple[Event, ...] = ()
    times = sorted({e.t for e in scenario.events})
    for t_event in times:
        group = tuple(e for e in scenario.events if e.t == t_event)
        if t_event <= t_start:
            seg_events = seg_events + group
        elif t_event < t_end:
            plans.append(SegmentPlan(len(plans), seg_start, t_event, seg_events, p_ref, q_ref,
                                     l_th_h=grid["l_th"], r_th_ohm=grid["r_th"]))
            seg_start, seg_events = t_event, group
        else:
            break
        for e in group:
            if e.node == REFGEN_NODE and e.parameter == "p_ref":
                p_ref = _number(e.value, "events[].value (p_ref)")
            elif e.node == REFGEN_NODE and e.parameter == "q_ref":
                q_ref = _number(e.value, "events[].value (q_ref)")
            elif e.node == PLANT_NODE and e.parameter in grid:
                grid[e.parameter] = _number(e.value, f"events[].value ({e.parameter})")
    plans.append(SegmentPlan(len(plans), seg_start, t_end, seg_events, p_ref, q_ref, l_th_h=grid["l_th"],
                             r_th_ohm=grid["r_th"]))
    return plans
