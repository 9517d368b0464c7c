"""The sweep SPEC file: which scenario, which controllers, which cases; validated like every other YAML file.

A SPEC names a scenario (a scenario YAML: a path relative to the SPEC file or to the repository root, or the name of
a shipped one such as ``case3``), the controller presets to run it with, and the cases: a full-factorial ``grid``
and/or ``monte_carlo`` draws on top of every grid point::

    scenario: src/gfvsi_bringup/scenarios/case3.yaml
    controllers: [hinf, pr]
    duration_s: 0.2                       # optional: replaces the scenario's duration
    bridge: averaged                      # optional: averaged (default) | switched
    grid:                                 # full factorial, in this order (the last axis varies fastest)
      l_th: {start: 0.0, stop: 1.0e-2, num: 21}
      r_th: [0.0, 0.05]
    monte_carlo:                          # optional, n draws on top of each grid point
      n: 100
      seed: 1
      draws: {l_f_scale: {uniform: [0.9, 1.1]}, c_f_scale: {normal: [1.0, 0.05]}}

Parameters (:data:`PARAMETERS`): the grid impedance ``l_th`` (H) and ``r_th`` (Ohm), the grid's ``grid_frequency``
(Hz) and ``grid_voltage_scale`` (the plant's own parameter names; a swept one holds the grid at that value for the
whole run: the scenario's initial value and its events on that parameter are replaced), scale factors on the filter
and grid-side components (``l_f_scale``, ``l_g_scale``, ``c_f_scale``, ``r_f_scale``, ``r_g_scale``: the plant
changes, the controllers stay as designed) and the PLL tuning (``pll_k``, ``pll_settling_time_s``, ``pll_damping``).

Distributions: ``uniform: [low, high]``, ``normal: [mean, standard deviation]``, ``loguniform: [low, high]``. The
draws are made once, in the SPEC's order of the draws, from ``numpy.random.default_rng(seed)``, and the same n
draws are used at every grid point (common random numbers: two grid points differ by the grid only). Every problem
of a SPEC is reported at once as ``file:line: key: message``.
"""

from __future__ import annotations

import dataclasses
import hashlib
import itertools
import json
import math
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any, Literal

import numpy as np
from pydantic import Field, field_validator, model_validator

from gfvsi_bringup.nodes import Preset
from gfvsi_bringup.scenario import Scenario, ScenarioError, resolve_scenario
from gfvsi_bringup.scenario_file import load_scenario_file
from gfvsi_common.config import ConfigModel, FromList, ParameterError, Problems, read_document, validate
from gfvsi_interfaces.schema import PLANT_NODE
from inverter_plant import SystemParameters, load_parameters
from inverter_plant.grid import FREQUENCY_RANGE_HZ, SCALE_RANGE
from pll_refgen.config import RefgenConfig, load_config
from pll_refgen.sogi_pll import SogiPll

from ..analysis.config import AnalysisConfig, load_analysis_config

__all__ = ["PARAMETERS", "Case", "Parameter", "SpecError", "Sweep", "load_sweep"]

#: Where a sweep finds a scenario path that is not relative to its SPEC file (``scripts/gfvsi_tools/sweep/..``).
REPO_ROOT = Path(__file__).resolve().parents[3]
MAX_CASES = 1_000_000


class SpecError(ParameterError):
    """A sweep SPEC is malformed; the message names the file, the line and the key of every problem."""


@dataclass(frozen=True)
class Parameter:
    """A parameter a SPEC can sweep or draw.

    Attributes
    ----------
    name : str
        The SPEC key and results column.
    unit : str
        SI unit, ``"1"`` for a ratio.
    kind : {'grid', 'component', 'pll'}
        ``grid``: a plant parameter of the scenario (held for the whole run); ``component``: a factor on the
        :class:`~inverter_plant.SystemParameters` field ``target``; ``pll``: the :class:`~pll_refgen.config.PllSettings`
        field ``target``.
    target : str
        The plant parameter, SystemParameters field or PllSettings field it sets.
    low, high : float
        Allowed values, ``low < value <= high`` when ``low_open`` else ``low <= value <= high``.
    low_open : bool
    """

    name: str
    unit: str
    kind: str
    target: str
    low: float
    high: float = math.inf
    low_open: bool = True

    def admits(self, value: float) -> bool:
        """Whether ``value`` is in the parameter's range (and finite)."""
        above = value > self.low if self.low_open else value >= self.low
        return math.isfinite(value) and above and value <= self.high

    def describe_range(self) -> str:
        """Return the range as text, e.g. ``(0, inf)``."""
        return f"{'(' if self.low_open else '['}{self.low:g}, {self.high:g}{']' if math.isfinite(self.high) else ')'}"


PARAMETERS: dict[str, Parameter] = {p.name: p for p in (
    Parameter("l_th", "H", "grid", "l_th", 0.0, low_open=False),
    Parameter("r_th", "Ohm", "grid", "r_th", 0.0, low_open=False),
    Parameter("grid_frequency", "Hz", "grid", "grid_frequency", FREQUENCY_RANGE_HZ[0], FREQUENCY_RANGE_HZ[1],
              low_open=False),
    Parameter("grid_voltage_scale", "1", "grid", "grid_voltage_scale", SCALE_RANGE[0], SCALE_RANGE[1],
              low_open=False),
    Parameter("l_f_scale", "1", "component", "l_f", 0.0),
    Parameter("l_g_scale", "1", "component", "l_g", 0.0),
    Parameter("c_f_scale", "1", "component", "c_f", 0.0),
    Parameter("r_f_scale", "1", "component", "r_f", 0.0),
    Parameter("r_g_scale", "1", "component", "r_g", 0.0),
    Parameter("pll_k", "1", "pll", "k", 0.0),
    Parameter("pll_settling_time_s", "s", "pll", "settling_time", 0.0),
    Parameter("pll_damping", "1", "pll", "damping", 0.0),
)}
# Checked against PARAMETERS by pydantic; computed from the table above, so a type checker sees str.
if TYPE_CHECKING:
    ParameterName = str
else:
    ParameterName = Literal[tuple(PARAMETERS)]
Pair = Annotated[tuple[float, float], FromList]


class _Axis(ConfigModel):
    """A grid axis: a list of values, or ``{start, stop, num}`` (``num`` evenly spaced values, both ends included)."""

    values: list[float] | None = Field(None, min_length=1)
    start: float | None = None
    stop: float | None = None
    num: int | None = Field(None, ge=1, le=10_000)

    @model_validator(mode="before")
    @classmethod
    def _list(cls, data: Any) -> Any:
        if isinstance(data, list):
            return {"values": data}
        if not isinstance(data, dict):
            raise ValueError(f"must be a list of values or {{start, stop, num}}, got {data!r}")
        if "values" in data:
            raise ValueError("give the values as a list, or {start, stop, num}")
        return data

    @model_validator(mode="after")
    def _one_form(self) -> _Axis:
        if self.values is None and None in (self.start, self.stop, self.num):
            missing = [key for key in ("start", "stop", "num") if getattr(self, key) is None]
            raise ValueError(f"{{start, stop, num}} lacks {', '.join(missing)}")
        if self.values is not None and len(set(self.values)) != len(self.values):
            raise ValueError(f"repeats a value: {self.values}")
        if self.values is None and len(set(self.points())) != len(self.points()):
            raise ValueError(f"{{start: {self.start:g}, stop: {self.stop:g}, num: {self.num}}} repeats a value "
                             "(start equals stop, or the values are too close to tell apart); give num: 1 or "
                             "another stop")
        return self

    def points(self) -> list[float]:
        """Return the axis values, in order."""
        if self.values is not None:
            return list(self.values)
        assert self.start is not None and self.stop is not None and self.num is not None
        return [float(v) for v in np.linspace(self.start, self.stop, self.num)]


class _Distribution(ConfigModel):
    """One named distribution: ``uniform: [low, high]``, ``normal: [mean, std]`` or ``loguniform: [low, high]``."""

    uniform: Pair | None = None
    normal: Pair | None = None
    loguniform: Pair | None = None

    @model_validator(mode="after")
    def _exactly_one(self) -> _Distribution:
        given = [name for name in ("uniform", "normal", "loguniform") if getattr(self, name) is not None]
        if len(given) != 1:
            raise ValueError(f"give exactly one of uniform, normal, loguniform (got {given or 'none'})")
        low, high = getattr(self, given[0])
        if given[0] == "normal" and high <= 0.0:
            raise ValueError(f"normal: [mean, standard deviation] needs a standard deviation > 0, got {high:g}")
        if given[0] != "normal" and not low < high:
            raise ValueError(f"{given[0]}: [low, high] needs low < high, got [{low:g}, {high:g}]")
        if given[0] == "loguniform" and low <= 0.0:
            raise ValueError(f"loguniform: [low, high] needs 0 < low, got {low:g}")
        return self

    @property
    def name(self) -> str:
        """The distribution's name."""
        return next(name for name in ("uniform", "normal", "loguniform") if getattr(self, name) is not None)

    def draw(self, rng: np.random.Generator, n: int) -> np.ndarray:
        """``n`` draws, shape (n,)."""
        low, high = getattr(self, self.name)
        if self.name == "uniform":
            return rng.uniform(low, high, n)
        if self.name == "normal":
            return rng.normal(low, high, n)
        return np.exp(rng.uniform(math.log(low), math.log(high), n))


class _MonteCarlo(ConfigModel):
    """``n`` draws from ``seed`` of each parameter in ``draws``, on top of every grid point."""

    n: int = Field(ge=1, le=100_000)
    seed: int = Field(ge=0)
    draws: dict[ParameterName, _Distribution] = Field(min_length=1)


class _SweepFile(ConfigModel):
    """The keys of a sweep SPEC (see the module docstring)."""

    scenario: str = Field(min_length=1)
    controllers: list[Preset] = Field(min_length=1)
    duration: float | None = Field(None, alias="duration_s", gt=0.0, le=3600.0)
    bridge: Literal["averaged", "switched"] = "averaged"
    grid: dict[ParameterName, _Axis] = Field(default_factory=dict)
    monte_carlo: _MonteCarlo | None = None

    @field_validator("controllers")
    @classmethod
    def _unique(cls, value: list[str]) -> list[str]:
        if len(set(value)) != len(value):
            raise ValueError(f"names a preset twice: {value}")
        return value

    @model_validator(mode="after")
    def _cases(self) -> _SweepFile:
        if not self.grid and self.monte_carlo is None:
            raise ValueError("give the cases: a 'grid', 'monte_carlo' draws, or both")
        both = sorted(set(self.grid) & set(self.monte_carlo.draws if self.monte_carlo else {}))
        if both:
            raise ValueError(f"{both} both swept on the grid and drawn; a parameter is one or the other")
        return self


@dataclass(frozen=True)
class Case:
    """One point of the sweep.

    Attributes
    ----------
    index : int
        The ``case`` column: grid point ``g`` and draw ``d`` give ``g * n + d`` (``n`` draws, 1 without Monte Carlo).
    values : dict of str to float
        Parameter -> value, the grid axes first, then the drawn parameters; SI units (:data:`PARAMETERS`).
    draw : int or None
        The Monte-Carlo draw, None without Monte Carlo.
    """

    index: int
    values: dict[str, float]
    draw: int | None = None


@dataclass(frozen=True)
class Sweep:
    """A validated SPEC with everything a worker needs to run its cases (picklable).

    Attributes
    ----------
    path : Path
        The SPEC file.
    scenario_path : Path
        The scenario file it names.
    scenarios : dict of str to Scenario
        Controller -> the scenario run with that controller alone, the swept grid parameters' initial values and
        events removed (each case sets its own).
    controllers : tuple of str
    duration : float or None
        Replaces the scenario's duration when given, s.
    bridge : str
    axes : dict of str to list of float
        The grid, in SPEC order.
    draws : dict of str to str
        Drawn parameter -> its distribution as written (``uniform [0.9, 1.1]``).
    n_draws : int
        Draws per grid point, 0 without Monte Carlo.
    cases : tuple of Case
    params, refgen, analysis : SystemParameters, RefgenConfig, AnalysisConfig
        The shipped plant, PLL and analysis settings the cases start from.
    notes : tuple of str
        What the sweep changed in the scenario (swept parameters replacing its values and events).
    """

    path: Path
    scenario_path: Path
    scenarios: dict[str, Scenario]
    controllers: tuple[str, ...]
    duration: float | None
    bridge: str
    axes: dict[str, list[float]]
    draws: dict[str, str]
    n_draws: int
    cases: tuple[Case, ...]
    params: SystemParameters
    refgen: RefgenConfig
    analysis: AnalysisConfig
    notes: tuple[str, ...] = ()

    @property
    def parameters(self) -> list[str]:
        """Swept and drawn parameters, in column order."""
        return [*self.axes, *self.draws]

    def fingerprint(self) -> str:
        """SHA-256 of what decides the results: the scenario as run, the controllers, the cases and the settings."""
        content = {
            "scenarios": {name: _scenario_content(s) for name, s in self.scenarios.items()},
            "controllers": self.controllers, "duration": self.duration, "bridge": self.bridge,
            "cases": [[c.index, c.draw, sorted(c.values.items())] for c in self.cases],
            "params": self.params.model_dump(mode="json"), "refgen": self.refgen.model_dump(mode="json"),
            "analysis": repr(self.analysis),
        }
        return hashlib.sha256(json.dumps(content, sort_keys=True, default=str).encode()).hexdigest()


def _scenario_content(scenario: Scenario) -> dict[str, Any]:
    return {"duration": scenario.duration, "warmup": scenario.warmup, "initial": scenario.initial,
            "events": [[e.t, e.node, e.parameter, e.value] for e in scenario.events]}


def find_scenario_file(name: str, spec_file: Path) -> Path | None:
    """Resolve a SPEC's ``scenario``: beside the SPEC, from the repository root, or a shipped scenario's name."""
    path = Path(name)
    candidates = [path] if path.is_absolute() else [spec_file.parent / path, REPO_ROOT / path]
    if not path.is_absolute() and len(path.parts) == 1:
        candidates.append(resolve_scenario(name))
    return next((candidate.resolve() for candidate in candidates if candidate.is_file()), None)


def _expand(spec: _SweepFile) -> tuple[dict[str, list[float]], dict[str, np.ndarray], list[Case]]:
    axes = {name: axis.points() for name, axis in spec.grid.items()}
    draws: dict[str, np.ndarray] = {}
    if spec.monte_carlo is not None:
        rng = np.random.default_rng(spec.monte_carlo.seed)
        draws = {name: dist.draw(rng, spec.monte_carlo.n) for name, dist in spec.monte_carlo.draws.items()}
    n = spec.monte_carlo.n if spec.monte_carlo else 1
    cases: list[Case] = []
    for g, point in enumerate(itertools.product(*axes.values())):
        values = dict(zip(axes, (float(v) for v in point), strict=True))
        for d in range(n):
            drawn = {name: float(column[d]) for name, column in draws.items()}
            cases.append(Case(g * n + d, values | drawn, d if spec.monte_carlo else None))
    return axes, draws, cases


def _check_values(problems: Problems, spec: _SweepFile, axes: dict[str, list[float]],
                  draws: dict[str, np.ndarray], cases: list[Case], refgen: RefgenConfig,
                  params: SystemParameters) -> None:
    """Record every swept or drawn value outside its parameter's range, and PLL tunings the PLL refuses."""
    for name, values in axes.items():
        parameter = PARAMETERS[name]
        outside = [v for v in values if not parameter.admits(v)]
        if outside:
            problems.add(f"values {outside} outside {parameter.describe_range()} {parameter.unit}", "grid", name)
    for name, column in draws.items():
        parameter = PARAMETERS[name]
        refused_draws = np.flatnonzero([not parameter.admits(float(v)) for v in column])
        if refused_draws.size:
            first = int(refused_draws[0])
            problems.add(f"{refused_draws.size} of {column.size} draws outside {parameter.describe_range()} "
                         f"{parameter.unit} (draw {first}: {float(column[first]):g}); narrow the distribution",
                         "monte_carlo", "draws", name)
    pll_names = [name for name in (*axes, *draws) if PARAMETERS[name].kind == "pll"]
    refused: dict[str, str] = {}
    for case in cases if pll_names else ():
        settings = refgen.pll.model_copy(update={PARAMETERS[n].target: case.values[n] for n in pll_names})
        try:
            SogiPll.from_settings(settings, params.ts, params.f0, params.v_rms)
        except ValueError as error:
            tuning = ", ".join(f"{n} = {case.values[n]:g}" for n in pll_names)
            refused.setdefault(str(error), f"case {case.index} ({tuning})")
    for message, where in refused.items():
        problems.add(f"{where}: {message}", "grid" if any(n in axes for n in pll_names) else "monte_carlo")


def _for_controller(scenario: Scenario, controller: str, held: list[str]) -> Scenario:
    """Return the scenario run by ``controller`` alone, less the ``held`` parameters' initial values and events."""
    initial = {node: {k: v for k, v in values.items() if not (node == PLANT_NODE and k in held)}
               for node, values in scenario.initial.items()}
    events = tuple(e for e in scenario.events if not (e.node == PLANT_NODE and e.parameter in held))
    return dataclasses.replace(scenario, controller=controller, controllers=(controller,), initial=initial,
                               events=events)


def load_sweep(path: str | Path) -> Sweep:
    """Read and validate a sweep SPEC and the scenario it names; expand its cases.

    Parameters
    ----------
    path : str or Path
        The SPEC YAML file.

    Returns
    -------
    Sweep

    Raises
    ------
    SpecError
        Naming the file, and the line and key of every problem (the schema's first, all at once; then the scenario
        and the values, all at once).
    """
    file = Path(path)
    data, marks, _ = read_document(file, "sweep SPEC", SpecError)
    spec = validate(data, _SweepFile, str(file), marks=marks, error=SpecError)
    problems = Problems(str(file), data, marks)
    params, refgen, analysis = load_parameters(), load_config(), load_analysis_config()
    count = math.prod(len(axis.points()) for axis in spec.grid.values()) * (spec.monte_carlo.n if spec.monte_carlo
                                                                            else 1)
    if count * len(spec.controllers) > MAX_CASES:
        raise SpecError(f"{file}: {count} cases x {len(spec.controllers)} controllers is more than {MAX_CASES} runs")
    axes, draws, cases = _expand(spec)
    _check_values(problems, spec, axes, draws, cases, refgen, params)
    scenario_path = find_scenario_file(spec.scenario, file)
    scenarios: dict[str, Scenario] = {}
    notes: list[str] = []
    if scenario_path is None:
        problems.add(f"no scenario file {spec.scenario!r} beside the SPEC ({file.parent}), under the repository root "
                     f"({REPO_ROOT}) or among the shipped scenarios", "scenario")
    else:
        held = [PARAMETERS[n].target for n in (*axes, *draws) if PARAMETERS[n].kind == "grid"]
        for controller in spec.controllers:
            try:
                scenario = load_scenario_file(scenario_path, controller, params)
            except ScenarioError as error:
                problems.add(f"the scenario does not run with {controller}: " + "; ".join(error.problems),
                             "scenario")
                continue
            scenarios[controller] = _for_controller(scenario, controller, held)
            notes = _override_notes(scenario, held)
        if spec.duration is not None and scenarios:
            cut = [e for e in next(iter(scenarios.values())).events if e.t >= spec.duration]
            if cut:
                times, names = ", ".join(f"{e.t:g}" for e in cut), ", ".join(sorted({e.parameter for e in cut}))
                problems.add(f"{spec.duration:g} s ends the run before the scenario's event(s) at t = {times} s "
                             f"({names}); give a longer duration_s, or leave it out to run the scenario's",
                             "duration_s")
    problems.check(SpecError)
    assert scenario_path is not None
    described = {name: f"{dist.name} {list(getattr(dist, dist.name))}"
                 for name, dist in (spec.monte_carlo.draws.items() if spec.monte_carlo else ())}
    return Sweep(file, scenario_path, scenarios, tuple(spec.controllers), spec.duration, spec.bridge, axes,
                 described, spec.monte_carlo.n if spec.monte_carlo else 0, tuple(cases), params, refgen, analysis,
                 tuple(notes))


def _override_notes(original: Scenario, held: list[str]) -> list[str]:
    notes = []
    for parameter in held:
        initial = original.initial.get(PLANT_NODE, {}).get(parameter)
        events = [e for e in original.events if e.node == PLANT_NODE and e.parameter == parameter]
        what = [f"initial value {initial:g}"] if initial is not None else []
        what += [f"{len(events)} event(s) at t = {', '.join(f'{e.t:g}' for e in events)} s"] if events else []
        notes.append(f"{parameter} is swept: each case holds it for the whole run"
                     + (f" (replacing the scenario's {' and '.join(what)})" if what else ""))
    return notes
