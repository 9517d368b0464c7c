"""The scenario file saved beside a bag, and the run's segmentation at its event times.

The runner writes ``<run>/scenario.yaml`` next to ``<run>/bag/`` with keys ``duration_s``, ``controller`` (the
preset active at the start), ``controllers`` (every preset running, the first active), ``warmup_s``, ``initial``
(node -> {parameter: value}), ``events`` (list of {t_s, node, parameter, value}) and ``system`` (``system.yaml``,
the run's copy of the inverter's system file beside it): the keys of a scenario file, validated by the same schema
(:class:`ScenarioSpec`). A scenario's ``system`` is a system file's path relative to the scenario's folder (or
absolute); without one, the shipped ``inverter_plant`` system (:func:`scenario_system`). ``written_for``
(``shipped``, the shipped system file, or a path as ``system``) names the inverter its values are for: on another
one they are taken per unit (:func:`gfvsi_bringup.scenario_file.in_si`); the runner's copy holds them converted,
without the key.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from pydantic import Field, field_validator, model_validator

from gfvsi_common.config import ConfigModel, ParameterError, load_model, number, shipped_config, validate
from gfvsi_interfaces.schema import PLANT_NODE, REFGEN_NODE

from .nodes import Preset


def shipped_scenario(name: str) -> Path:
    """Path of a scenario shipped in gfvsi_bringup's ``scenarios/`` (e.g. ``"case3.yaml"``)."""
    return shipped_config("gfvsi_bringup", name, folder="scenarios")


def resolve_scenario(scenario: str | Path) -> Path:
    """Return a scenario path as given, or the shipped ``scenarios/<name>[.yaml]`` when no such file exists.

    ``case3``, ``case3.yaml`` and ``src/gfvsi_bringup/scenarios/case3.yaml`` name the same file; a path that exists
    nowhere is returned as given, so that reading it reports it.
    """
    path = Path(scenario)
    if path.exists() or len(path.parts) != 1:
        return path
    try:
        shipped = shipped_scenario(path.name if path.suffix == ".yaml" else f"{path.name}.yaml")
    except (OSError, LookupError):  # not in the source tree, and no colcon install to look in
        return path
    return shipped if shipped.is_file() else path


class ScenarioError(ParameterError):
    """A scenario file is malformed; the message names the file, the line and the bad key."""


def _as_double(value: Any) -> Any:
    """Return an integer as a float, anything else as it is.

    Every numeric parameter a scenario may set is a ROS double, and rclpy refuses an integer for one ("expected
    Type.DOUBLE got Type.INTEGER").
    """
    return float(value) if isinstance(value, int) and not isinstance(value, bool) else value


class Event(ConfigModel):
    """A parameter change at simulation time ``t`` (s; YAML key ``t_s``) of a node's ROS parameter."""

    t: float = Field(alias="t_s", ge=0.0)
    node: str
    parameter: str
    value: Any

    @field_validator("value")
    @classmethod
    def _double(cls, value: Any) -> Any:
        return _as_double(value)

    def describe(self) -> str:
        """Short text such as ``inverter_plant.l_th = 0.00053``."""
        return f"{self.node}.{self.parameter} = {self.value}"


class ScenarioSpec(ConfigModel):
    """The keys of a scenario file, as written beside a bag (a file to run is held to more, see scenario_file)."""

    duration: float | None = Field(None, alias="duration_s", gt=0.0)
    controller: Preset | None = None
    controllers: list[Preset] | None = Field(None, min_length=1)
    warmup: float = Field(0.0, alias="warmup_s", ge=0.0)
    initial: dict[str, dict[str, Any]] = Field(default_factory=dict)
    events: list[Event] = Field(default_factory=list)
    system: str | None = Field(None, min_length=1)
    #: the system file the values are written for (``shipped``: Table I's, else relative to the scenario's folder);
    #: on another inverter they are taken per unit of it (:func:`gfvsi_bringup.scenario_file.in_si`)
    written_for: str | None = Field(None, min_length=1)

    @field_validator("initial")
    @classmethod
    def _doubles(cls, initial: dict[str, dict[str, Any]]) -> dict[str, dict[str, Any]]:
        return {node: {key: _as_double(value) for key, value in values.items()} for node, values in initial.items()}

    @model_validator(mode="after")
    def _first_is_active(self) -> ScenarioSpec:
        if self.controller and self.controllers and self.controller != self.controllers[0]:
            raise ValueError(f"'controller' ({self.controller}) must be the first of 'controllers' "
                             f"({self.controllers}): that one is active at the start")
        return self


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
        The preset active at the start (a registered preset, :mod:`gfvsi_common.registry`, e.g. ``hinf``).
    initial : dict
        node -> {parameter: value} at t = 0.
    events : tuple of Event
        Sorted by time.
    warmup : float
        s simulated before t = 0 with the initial parameters (samples at t < 0), so the run starts in steady state.
    system : Path or None
        The inverter's system file the scenario names, resolved (:func:`scenario_system`); None: the shipped one.
    """

    path: Path | None
    duration: float | None
    controller: str | None
    initial: dict[str, dict[str, Any]] = field(default_factory=dict)
    events: tuple[Event, ...] = ()
    warmup: float = 0.0
    controllers: tuple[str, ...] = ()
    system: Path | None = None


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


def scenario_from(spec: ScenarioSpec, path: Path | None = None, controllers: list[str] | None = None) -> Scenario:
    """Build the :class:`Scenario` of a validated file; ``controllers`` replaces the file's (the first active)."""
    listed = controllers or spec.controllers or ([spec.controller] if spec.controller else [])
    return Scenario(path, spec.duration, listed[0] if listed else None, {k: dict(v) for k, v in spec.initial.items()},
                    tuple(sorted(spec.events, key=lambda e: e.t)), spec.warmup, tuple(listed),
                    scenario_system(spec.system, path))


def scenario_system(system: str | None, scenario_path: Path | None) -> Path | None:
    """Resolve a scenario's ``system`` key: relative to the scenario file's folder; None when it names none.

    The file is not read here (the tools load it with :func:`inverter_plant.load_parameters`, which names the file
    in every problem).
    """
    if system is None:
        return None
    path = Path(system).expanduser()
    return path if path.is_absolute() or scenario_path is None else scenario_path.parent / path


def parse_scenario(data: Any, path: Path | None = None) -> Scenario:
    """Validate the mapping loaded from a scenario file; raises :class:`ScenarioError` naming every bad key."""
    return scenario_from(validate(data, ScenarioSpec, str(path or "<scenario>"), error=ScenarioError), path)


def load_scenario(path: str | Path) -> Scenario:
    """Read and validate a scenario YAML file (e.g. the ``scenario.yaml`` beside a bag)."""
    return scenario_from(load_model(path, ScenarioSpec, "scenario", ScenarioError), Path(path))


def find_scenario(bag: Path) -> Path | None:
    """Find the ``scenario.yaml`` saved beside ``bag`` (in its parent run directory); None if there is none."""
    for candidate in (bag.parent / "scenario.yaml", bag / "scenario.yaml"):
        if candidate.is_file():
            return candidate
    return None


def _setpoint(params: dict[str, Any], key: str) -> float | None:
    value = params.get(key)
    return None if value is None else number(value, f"initial.{key}", ScenarioError)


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
                p_ref = number(e.value, "events[].value (p_ref)", ScenarioError)
            elif e.node == REFGEN_NODE and e.parameter == "q_ref":
                q_ref = number(e.value, "events[].value (q_ref)", ScenarioError)
            elif e.node == PLANT_NODE and e.parameter in grid:
                grid[e.parameter] = number(e.value, f"events[].value ({e.parameter})", ScenarioError)
    plans.append(SegmentPlan(len(plans), seg_start, t_end, seg_events, p_ref, q_ref, l_th_h=grid["l_th"],
                             r_th_ohm=grid["r_th"]))
    return plans
