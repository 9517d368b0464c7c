"""The H-infinity design file: a discrete controller written by ``hinf_design`` or ``hinf_tune``, read by the node.

Format (YAML)::

    ts: 5.0e-05              # s, sampling period of the discrete controller
    inputs: [e]              # names of the input columns, in order, from INPUT_SIGNALS (default [e])
    a: [[...], ...]          # n x n
    b: [[...], ...]          # n x m, one column per input (A or V)
    c: [[...]]               # 1 x n, output v_inv (V)
    d: [[...]]               # 1 x m
    antiwindup: [[...], ...] # optional n x 1: x[k+1] += antiwindup (v_applied - v) (see runtime.py)
    provenance: {...}        # free-form mapping: design-YAML hash, gamma, order, library versions, date

so that ``x[k+1] = a x[k] + b u[k]`` and ``v_inv[k] = c x[k] + d u[k]`` with ``u`` the named inputs of step k:
``e = i_ref - i_inv`` (A), ``i_ref`` (A), ``i_inv`` (A), ``v_pcc`` (V). A 1-DOF design has ``inputs: [e]``; a
two-degree-of-freedom one reads reference and measurements separately (e.g. ``[i_ref, i_inv, v_pcc]``), so any
reader can rebuild the loop from the file alone.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import control
import numpy as np
import yaml

from gfvsi_common.config import read_yaml, shipped_config

#: Signals a design may read, SI units: tracking error, reference and grid current (A), PCC voltage (V).
INPUT_SIGNALS = ("e", "i_ref", "i_inv", "v_pcc")


#: preset -> shipped design file (config/): ``hinf`` the robust default, ``hinf_paper`` the paper's 1-DOF design
PRESETS = {"hinf": "hinf_design.yaml", "hinf_paper": "hinf_paper_design.yaml"}


def default_design_path(preset: str = "hinf") -> str:
    """The shipped design file of ``preset`` (a key of :data:`PRESETS`)."""
    return str(shipped_config("hinf_controller", PRESETS[preset]))


class DesignFileError(ValueError):
    """The design file is missing or malformed; the message names the file and the problem."""


@dataclass(frozen=True)
class Design:
    """A discrete controller with one output, arrays of shapes (n, n), (n, m), (1, n), (1, m); ``ts`` in s.

    ``inputs`` names the m input columns (from :data:`INPUT_SIGNALS`); ``antiwindup`` (n, 1) or None (the runtime
    then derives one).
    """

    ts: float
    a: np.ndarray
    b: np.ndarray
    c: np.ndarray
    d: np.ndarray
    provenance: dict[str, Any] = field(default_factory=dict)
    inputs: tuple[str, ...] = ("e",)
    antiwindup: np.ndarray | None = None

    @property
    def order(self) -> int:
        return int(self.a.shape[0])

    def to_statespace(self) -> control.StateSpace:
        """The controller as a discrete python-control system (inputs named as in the file, output ``v_inv``)."""
        return control.ss(self.a, self.b, self.c, self.d, self.ts, inputs=list(self.inputs), outputs="v_inv")

    @classmethod
    def from_statespace(cls, system: control.StateSpace, provenance: dict[str, Any] | None = None,
                        inputs: tuple[str, ...] = ("e",), antiwindup: np.ndarray | None = None) -> Design:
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
        )
        _check_shapes("<system>", design)
        return design


def _matrix(where: str, key: str, value: Any) -> np.ndarray:
    if not isinstance(value, list) or not all(isinstance(row, list) for row in value):
        raise DesignFileError(f"{where}: '{key}' must be a list of rows (lists of numbers)")
    if value and len({len(row) for row in value}) != 1:
        raise DesignFileError(f"{where}: '{key}' has rows of different lengths")
    for row in value:
        for entry in row:
            if isinstance(entry, bool) or not isinstance(entry, (int, float)):
                raise DesignFileError(f"{where}: '{key}' holds a non-number {entry!r}")
    array = np.array(value, dtype=float).reshape(len(value), len(value[0]) if value else 0)
    if not np.all(np.isfinite(array)):
        raise DesignFileError(f"{where}: '{key}' has non-finite entries (NaN or inf)")
    return array


def _check_inputs(where: str, inputs: Any) -> tuple[str, ...]:
    if not isinstance(inputs, list) or not inputs or not all(isinstance(name, str) for name in inputs):
        raise DesignFileError(f"{where}: 'inputs' must be a non-empty list of names from {list(INPUT_SIGNALS)}")
    unknown = [name for name in inputs if name not in INPUT_SIGNALS]
    if unknown or len(set(inputs)) != len(inputs):
        raise DesignFileError(f"{where}: 'inputs' {inputs} must name distinct signals from {list(INPUT_SIGNALS)}")
    return tuple(inputs)


def _check_shapes(where: str, design: Design) -> None:
    n, m = design.a.shape[0], len(design.inputs)
    expected = {"a": (n, n), "b": (n, m), "c": (1, n), "d": (1, m)}
    if design.antiwindup is not None:
        expected["antiwindup"] = (n, 1)
    for key, shape in expected.items():
        actual = getattr(design, key).shape
        if actual != shape:
            raise DesignFileError(
                f"{where}: '{key}' is {actual[0]}x{actual[1]}, expected {shape[0]}x{shape[1]} "
                f"({m} input(s) {list(design.inputs)}, one output v_inv)"
            )


def load_design(path: str | Path, expected_ts: float | None = None) -> Design:
    """Read and validate a design file.

    Parameters
    ----------
    path : str or Path
    expected_ts : float, optional
        The plant's control period in s; the file's ``ts`` must match it to 1e-9 relative.

    Raises
    ------
    DesignFileError
        If the file is missing, not YAML, lacks a key, has non-finite entries, the wrong sizes, or another ``ts``.
    """
    file = Path(path)
    where = str(file)
    data = read_yaml(file, "design file", DesignFileError)
    if not isinstance(data, dict):
        raise DesignFileError(f"{where}: expected a mapping with keys ts, a, b, c, d, provenance")
    missing = [key for key in ("ts", "a", "b", "c", "d") if key not in data]
    if missing:
        raise DesignFileError(f"{where}: missing key(s) {missing}")
    ts = data["ts"]
    if isinstance(ts, bool) or not isinstance(ts, (int, float)) or not math.isfinite(ts) or ts <= 0:
        raise DesignFileError(f"{where}: 'ts' must be a positive number of seconds, got {ts!r}")
    provenance = data.get("provenance", {})
    if not isinstance(provenance, dict):
        raise DesignFileError(f"{where}: 'provenance' must be a mapping")
    antiwindup = data.get("antiwindup")
    design = Design(
        float(ts),
        _matrix(where, "a", data["a"]),
        _matrix(where, "b", data["b"]),
        _matrix(where, "c", data["c"]),
        _matrix(where, "d", data["d"]),
        provenance,
        _check_inputs(where, data.get("inputs", ["e"])),
        None if antiwindup is None else _matrix(where, "antiwindup", antiwindup),
    )
    _check_shapes(where, design)
    if expected_ts is not None and not math.isclose(design.ts, expected_ts, rel_tol=1e-9):
        raise DesignFileError(
            f"{where}: 'ts' is {design.ts!r} s but the plant's control period is {expected_ts!r} s; "
            "rerun hinf_design for this plant"
        )
    return design


def save_design(path: str | Path, design: Design) -> Path:
    """Write ``design`` as YAML; floats are written with ``repr`` precision so a round trip is bit-exact."""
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
    data["provenance"] = design.provenance
    file.parent.mkdir(parents=True, exist_ok=True)
    file.write_text(yaml.safe_dump(data, sort_keys=False))
    return file
