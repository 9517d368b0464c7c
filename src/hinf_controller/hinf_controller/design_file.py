"""The H-infinity design file: a discrete controller written by ``hinf_design`` or ``hinf_tune``, read by the node.

Format (YAML)::

    ts: 5.0e-05              # s, sampling period of the discrete controller
    inputs: [e]              # names of the input columns, in order, from INPUT_SIGNALS (default [e])
    a: [[...], ...]          # n x n
    b: [[...], ...]          # n x m, one column per input (A or V)
    c: [[...]]               # 1 x n, output v_inv (V)
    d: [[...]]               # 1 x m
    antiwindup: [[...], ...] # optional n x 1: x[k+1] += antiwindup (v_applied - v) (see runtime.py)
    design_box: {l_th_h: [lo, hi], r_th_ohm: [lo, hi]}   # optional: the grid it was designed for (H, Ohm)
    schedule:                # optional: a second realisation for weak grids, run when the grid reads weak
      weak_from_h: 1.5e-3    #   estimated L_Th above which the grid is weak (H)
      stiff_below_h: 1.0e-3  #   ... and below which it is stiff again (hysteresis)
      reference_change_a: 0.05   # the realisation changes only at a reference change of at least this (A)
      probe: {amplitude_a: 0.01, frequency_hz: 500.0, f0_hz: 60.0, window_cycles: 3, consistency: 0.2,
              min_current: 0.25, evaluate_every: 20}   # the L_Th estimator (grid_estimate.py); f0_hz must be
                             #   the plant's, and with frequency_hz may be left out (derived from the plant)
      weak_grid: {a: ..., b: ..., c: ..., d: ...}      # same shapes and states as the design's own
    plant: {digest: ..., f_sw_hz: ..., f0_hz: ..., ...}  # the inverter it was made for (inverter_plant.identity);
                             #   a node refuses the file on another; a file without one runs with a warning
    provenance: {...}        # free-form mapping: weights-YAML hash, gamma, order, library versions, date

so that ``x[k+1] = a x[k] + b u[k]`` and ``v_inv[k] = c x[k] + d u[k]`` with ``u`` the named inputs of step k:
``e = i_ref - i_inv`` (A), ``i_ref`` (A), ``i_inv`` (A), ``v_pcc`` (V). A 1-DOF design has ``inputs: [e]``; a
two-degree-of-freedom one reads reference and measurements separately (e.g. ``[i_ref, i_inv, v_pcc]``), so any
reader can rebuild the loop from the file alone. A ``schedule`` names a second realisation on the same states (the
default design's reference feed-forward for weak grids: the two differ only in how the reference reaches the command,
so the loop, its |S_i| and its poles are the same); :mod:`.runtime` runs the first and switches on the estimate of
:mod:`.grid_estimate`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any, ClassVar, Literal, get_args

import numpy as np
import yaml
from pydantic import Field, field_validator, model_validator

from gfvsi_common.config import ConfigModel, ParameterError, load_model, shipped_config
from gfvsi_common.design_box import DesignBox
from inverter_plant import SystemParameters
from inverter_plant.identity import check_made_for, file_for_system

from .grid_estimate import ProbeSettings, ProbeSpec

if TYPE_CHECKING:
    import control

#: Signals a design may read, SI units: tracking error, reference and grid current (A), PCC voltage (V).
InputSignal = Literal["e", "i_ref", "i_inv", "v_pcc"]
INPUT_SIGNALS: tuple[InputSignal, ...] = get_args(InputSignal)


#: preset -> its design file's name (Table I's in config/, another system's in its folder): ``hinf`` the robust
#: default, ``hinf_paper`` the paper's 1-DOF design
PRESETS = {"hinf": "hinf_design.yaml", "hinf_paper": "hinf_paper_design.yaml"}
#: preset -> the tool that writes its design file (``DIR/hinf_design.yaml``)
_MAKERS = {"hinf": "hinf_tune", "hinf_paper": "hinf_design"}


def default_design_path(preset: str = "hinf", system: str | Path | SystemParameters | None = None) -> str:
    """Return the design file of ``preset`` (a key of :data:`PRESETS`) for the inverter ``system``.

    ``system`` is its system file (or its parameters; None: the shipped Table I); the file is found as
    :func:`inverter_plant.identity.file_for_system` says (for another inverter: ``<system>/<file>`` beside its
    system file).

    Raises
    ------
    inverter_plant.identity.NoFileForSystem
        No design of ``preset`` for that inverter: one line naming the command that makes one.
    """
    def make(system_file: str, target: Path) -> str:
        return (f"{_MAKERS[preset]} --system {system_file} --out DIR, then copy DIR/hinf_design.yaml to {target} "
                "(or give it to the node as design_file)")

    return str(file_for_system(shipped_config("hinf_controller", PRESETS[preset]), PRESETS[preset], system, make))


class DesignFileError(ParameterError):
    """The design file is missing or malformed; the message names the file and the problem."""


@dataclass(frozen=True)
class Design:
    """A discrete controller with one output, arrays of shapes (n, n), (n, m), (1, n), (1, m); ``ts`` in s.

    ``inputs`` names the m input columns (from :data:`INPUT_SIGNALS`); ``antiwindup`` (n, 1) or None (the runtime
    then derives one); ``design_box`` the grid the design is for, None if the file does not say; ``schedule`` the
    weak-grid realisation and when to run it, or None; ``plant`` the stamp of the inverter it was made for
    (:func:`inverter_plant.identity.plant_stamp`), None if the file records none.
    """

    ts: float
    a: np.ndarray
    b: np.ndarray
    c: np.ndarray
    d: np.ndarray
    provenance: dict[str, Any] = field(default_factory=dict)
    inputs: tuple[str, ...] = ("e",)
    antiwindup: np.ndarray | None = None
    design_box: DesignBox | None = None
    schedule: Schedule | None = None
    plant: dict[str, Any] | None = None

    @property
    def order(self) -> int:
        """Number of controller states n."""
        return int(self.a.shape[0])

    def to_statespace(self) -> control.StateSpace:
        """Return the controller as a discrete python-control system (inputs named as in the file, output ``v_inv``)."""
        import control  # here, not at the top: the node runs the arrays, and control takes ~1 s to load

        return control.ss(self.a, self.b, self.c, self.d, self.ts, inputs=list(self.inputs), outputs="v_inv")

    def weak_grid_variant(self) -> Design:
        """Return the schedule's weak-grid realisation as a design of its own (no schedule); raises without one."""
        if self.schedule is None:
            raise DesignFileError("this design has no schedule, hence no weak-grid realisation")
        s = self.schedule
        return Design(self.ts, s.a, s.b, s.c, s.d, self.provenance, self.inputs, self.antiwindup, self.design_box,
                      plant=self.plant)

    @classmethod
    def from_statespace(cls, system: control.StateSpace, provenance: dict[str, Any] | None = None,
                        inputs: tuple[str, ...] = ("e",), antiwindup: np.ndarray | None = None,
                        design_box: DesignBox | None = None) -> Design:
        """Wrap a discrete python-control system with one output; raises :class:`DesignFileError` if it is not one."""
        if not system.isdtime(strict=True):
            raise DesignFileError("the controller must be discrete-time (give it a sampling period)")
        design = cls(
            float(system.dt),
            np.asarray(system.A, dtype=float),
            np.asarray(system.B, dtype=float),
            np.asarray(system.C, dtype=float),
            np.asarray(system.D, dtype=float),
            dict(provenance or {}),
            tuple(inputs),
            None if antiwindup is None else np.asarray(antiwindup, dtype=float).reshape(-1, 1),
            design_box,
        )
        _check_shapes("<system>", design)
        return design


class ScheduleSpec(ConfigModel):
    """When to run the weak-grid realisation as a file gives it (SI; YAML keys with their unit suffix).

    The probe's grid frequency and frequency may be left out; :meth:`resolve` derives them for a plant.
    """

    weak_from: float = Field(1.5e-3, gt=0.0, alias="weak_from_h")
    stiff_below: float = Field(1.0e-3, gt=0.0, alias="stiff_below_h")
    reference_change: float = Field(0.05, gt=0.0, alias="reference_change_a")
    probe: ProbeSpec = ProbeSpec()

    @model_validator(mode="after")
    def _hysteresis(self) -> ScheduleSpec:
        if self.stiff_below > self.weak_from:
            raise ValueError(f"stiff_below_h ({self.stiff_below}) must not exceed weak_from_h ({self.weak_from})")
        return self

    def resolve(self, f0_hz: float, ts: float) -> ScheduleSettings:
        """Return the settings with the probe resolved for grid frequency ``f0_hz`` (Hz) and period ``ts`` (s).

        Raises
        ------
        ValueError
            As :meth:`.grid_estimate.ProbeSpec.resolve`.
        """
        return ScheduleSettings(weak_from=self.weak_from, stiff_below=self.stiff_below,
                                reference_change=self.reference_change, probe=self.probe.resolve(f0_hz, ts))


class ScheduleSettings(ScheduleSpec):
    """When to run the weak-grid realisation, resolved for one plant; see :class:`Schedule`."""

    probe: ProbeSettings


@dataclass(frozen=True)
class Schedule:
    """A second realisation ``a, b, c, d`` (shapes as the design's) and when to run it in place of the design's own.

    The grid is weak once the estimated L_Th (:class:`.grid_estimate.GridInductanceEstimator` with
    ``settings.probe``) exceeds ``settings.weak_from`` (H), stiff again below ``settings.stiff_below``; the running
    realisation follows at the next reference change of at least ``settings.reference_change`` (A).
    """

    settings: ScheduleSettings
    a: np.ndarray
    b: np.ndarray
    c: np.ndarray
    d: np.ndarray

    def as_dict(self) -> dict[str, Any]:
        """Return the ``schedule`` mapping of the file."""
        return self.settings.model_dump(by_alias=True) | {
            "weak_grid": {key: getattr(self, key).tolist() for key in ("a", "b", "c", "d")}}


Matrix = list[list[float]]


class VariantFile(ConfigModel):
    """The matrices of a second realisation (``schedule.weak_grid``)."""

    a: Matrix
    b: Matrix
    c: Matrix
    d: Matrix


class ScheduleFile(ScheduleSpec):
    """``schedule`` of a design file (see :class:`Schedule`): the settings and the matrices.

    Its own keys must all be given; a probe key left out takes the default of :class:`.grid_estimate.ProbeSpec`
    (``f0_hz`` and ``frequency_hz``: derived from the plant).
    """

    complete_in_file: ClassVar[bool] = True
    weak_grid: VariantFile


class DesignFile(ConfigModel):
    """The content of a design file (see the module docstring); numbers finite, shapes consistent."""

    ts: float = Field(gt=0.0)
    inputs: list[InputSignal] = Field(["e"], min_length=1)
    a: Matrix
    b: Matrix
    c: Matrix
    d: Matrix
    antiwindup: Matrix | None = None
    design_box: DesignBox | None = None
    schedule: ScheduleFile | None = None
    plant: dict[str, Any] | None = None
    provenance: dict[str, Any] = Field(default_factory=dict)

    @field_validator("inputs")
    @classmethod
    def _distinct(cls, inputs: list[str]) -> list[str]:
        if len(set(inputs)) != len(inputs):
            raise ValueError(f"must name distinct signals, got {inputs}")
        return inputs

    @field_validator("a", "b", "c", "d", "antiwindup")
    @classmethod
    def _rectangular(cls, rows: Matrix | None) -> Matrix | None:
        if rows and len({len(row) for row in rows}) != 1:
            raise ValueError("has rows of different lengths")
        return rows

    @model_validator(mode="after")
    def _shapes(self) -> DesignFile:
        shapes = {key: _shape(getattr(self, key)) for key in ("a", "b", "c", "d", "antiwindup")}
        problems = _shape_problems(shapes, tuple(self.inputs))
        if self.schedule is not None:
            weak = self.schedule.weak_grid
            for key in ("a", "b", "c", "d"):
                actual, expected = _shape(getattr(weak, key)), shapes[key]  # both set: a, b, c, d are required
                if actual is not None and expected is not None and actual != expected:
                    problems.append(f"'schedule.weak_grid.{key}' is {actual[0]}x{actual[1]}, expected "
                                    f"{expected[0]}x{expected[1]} (as '{key}')")
        if problems:
            raise ValueError("; ".join(problems))
        return self


def _shape(rows: Matrix | None) -> tuple[int, int] | None:
    return None if rows is None else (len(rows), len(rows[0]) if rows else 0)


def _shape_problems(shapes: dict[str, tuple[int, int] | None], inputs: tuple[str, ...]) -> list[str]:
    """List what is wrong with the matrix shapes (``None``: no antiwindup) of a design with ``inputs``."""
    n, m = shapes["a"][0], len(inputs)  # type: ignore[index]
    expected = {"a": (n, n), "b": (n, m), "c": (1, n), "d": (1, m), "antiwindup": (n, 1)}
    return [
        f"'{key}' is {actual[0]}x{actual[1]}, expected {shape[0]}x{shape[1]} "
        f"({m} input(s) {list(inputs)}, one output v_inv)"
        for key, shape in expected.items()
        if (actual := shapes[key]) is not None and actual != shape
    ]


def _check_shapes(where: str, design: Design) -> None:
    shapes = {key: getattr(design, key).shape for key in ("a", "b", "c", "d")}
    shapes["antiwindup"] = None if design.antiwindup is None else design.antiwindup.shape
    problems = _shape_problems(shapes, design.inputs)
    if design.schedule is not None:
        problems += [f"schedule '{key}' is {getattr(design.schedule, key).shape}, expected {shapes[key]}"
                     for key in ("a", "b", "c", "d") if getattr(design.schedule, key).shape != shapes[key]]
    if problems:
        raise DesignFileError(f"{where}: " + "; ".join(problems))


def load_design(path: str | Path, expected_ts: float | None = None, plant: SystemParameters | None = None) -> Design:
    """Read and validate a design file.

    Parameters
    ----------
    path : str or Path
    expected_ts : float, optional
        The plant's control period in s; the file's ``ts`` must match it to 1e-9 relative.
    plant : SystemParameters, optional
        The system the design is to run on: its ``ts`` is expected, and a ``plant`` stamp of another inverter is
        refused (a file without one is accepted: :func:`inverter_plant.identity.check_made_for` says so).

    A schedule's probe is resolved for the plant's grid frequency: ``plant``'s, else the file's stamp's, else the
    probe's own ``f0_hz`` (a file with none of the three is refused); a probe ``f0_hz`` that is not it is refused.

    Raises
    ------
    DesignFileError
        If the file is missing or not YAML, or naming the line and key of every missing key, non-finite entry or
        wrong size; if its ``ts`` is not the plant's; or if its probe does not fit the plant (another f0, a
        frequency the window cannot isolate).
    PlantMismatch
        If ``plant`` is given and the file was made for another inverter.
    """
    where = str(path)
    f = load_model(path, DesignFile, "design file", DesignFileError)
    antiwindup = None if f.antiwindup is None else np.array(f.antiwindup, dtype=float).reshape(_shape(f.antiwindup))
    schedule = None
    if plant is not None:  # another inverter's file: say that first, not what follows from it
        check_made_for(f.plant, plant, where)
        expected_ts = plant.ts
    if expected_ts is not None and not math.isclose(f.ts, expected_ts, rel_tol=1e-9):
        raise DesignFileError(
            f"{where}: 'ts' is {f.ts!r} s but the plant's control period is {expected_ts!r} s; "
            "rerun hinf_design for this plant"
        )
    if f.schedule is not None:
        weak = f.schedule.weak_grid
        f0_hz = _grid_frequency(where, f.schedule.probe.f0, f.plant, plant)
        try:  # the probe must fit the plant and the window at this file's ts; say so now, not when a node starts
            settings = f.schedule.resolve(f0_hz, f.ts)
        except ValueError as error:
            raise DesignFileError(f"{where}: schedule.probe: {error}") from None
        schedule = Schedule(settings, *(np.array(rows, dtype=float).reshape(_shape(rows))
                                        for rows in (weak.a, weak.b, weak.c, weak.d)))
    a, b, c, d = (np.array(rows, dtype=float).reshape(_shape(rows)) for rows in (f.a, f.b, f.c, f.d))
    design = Design(f.ts, a, b, c, d, dict(f.provenance), tuple(f.inputs), antiwindup, f.design_box, schedule,
                    f.plant)
    return design


def _grid_frequency(where: str, probe_f0: float | None, stamp: dict[str, Any] | None,
                    plant: SystemParameters | None) -> float:
    """Return the grid frequency (Hz) a design file's probe is for: the plant's, the stamp's, or the probe's own."""
    if plant is not None:
        return plant.f0
    if stamp is not None and isinstance(stamp.get("f0_hz"), int | float):
        return float(stamp["f0_hz"])
    if probe_f0 is not None:
        return probe_f0
    raise DesignFileError(f"{where}: schedule.probe has no f0_hz and the file records no plant; load it with its "
                          "system file, or give the probe's f0_hz")


def save_design(path: str | Path, design: Design, header: str = "") -> Path:
    """Write ``design`` as YAML; floats are written with ``repr`` precision so a round trip is bit-exact.

    ``header``: lines written first as YAML comments (what the file is, how to rebuild it).
    """
    _check_shapes(str(path), design)
    file = Path(path)
    data: dict[str, Any] = {
        "ts": float(design.ts),
        "inputs": list(design.inputs),
        "a": design.a.tolist(),
        "b": design.b.tolist(),
        "c": design.c.tolist(),
        "d": design.d.tolist(),
    }
    if design.antiwindup is not None:
        data["antiwindup"] = design.antiwindup.tolist()
    if design.design_box is not None:
        data["design_box"] = design.design_box.as_dict()
    if design.schedule is not None:
        data["schedule"] = design.schedule.as_dict()
    if design.plant is not None:
        data["plant"] = design.plant
    data["provenance"] = design.provenance
    file.parent.mkdir(parents=True, exist_ok=True)
    comment = "".join(f"# {line}".rstrip() + "\n" for line in header.splitlines())
    file.write_text(comment + yaml.safe_dump(data, sort_keys=False))
    return file
