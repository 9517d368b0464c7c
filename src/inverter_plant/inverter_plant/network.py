"""Several grid-feeding inverters on one radial feeder: the network's model and its exact sampled simulation.

Each unit k is the plant of :mod:`inverter_plant.model` (states ``i_l``, ``v_c``, ``i_inv``; its own system file),
connected through its grid-side inductor to a bus of a radial feeder: line segments (R + L) from the source's
terminals out to the buses, the Thevenin source (emf and ``L_Th``, ``R_Th``) at the head. Inductors only meet at the
buses, so the units' grid-side currents are the independent currents of the network: a line carries the sum of the
currents of the units downstream of it (the path matrix ``P``, lines x units, the Thevenin impedance a line on every
path), and the voltage of unit k's bus (its ``v_pcc``, as in the one-unit model) is the emf plus the drops along its
path. Eq. (2) of every unit together reads

    M di_inv/dt = v_c - R i_inv - 1 v_th,   M = diag(L_g) + P' diag(L_line) P,   R = diag(R_g) + P' diag(R_line) P,

with eqs. (1) and (3) of each unit unchanged. One unit behind the Thevenin impedance alone is today's plant
(``M = L_g + L_Th``); N identical units on one bus driven alike each see N times the impedance upstream of it (the
fleet's common mode), while their differences (the differential modes) see only their own filters.

:class:`NetworkPlant` advances the network one control period at a time as :class:`~inverter_plant.simulator.
InverterPlant` advances one unit: the averaged bridges' commands held over the period, the emf on its chord, the
unipolar PWM pulses of every bridge (centred at ``ts/4`` and ``3ts/4``) added in closed form per mode. All units share
the control period. An over-current trip stops the network: unlike the one-unit plant it has no model yet of a
blocked bridge's freewheeling diodes in the network, so it does not pretend to go on.

A unit may start disconnected and connect later (:meth:`NetworkPlant.connect`, its breaker at its bus): until then it
carries no current and its filter capacitor is taken as pre-charged to its bus voltage (what a unit synchronises to
before it closes its breaker), so it connects with ``i_l = i_inv = 0`` and ``v_c`` = the bus voltage, without inrush.
It measures its bus voltage all along, so its PLL can lock before it connects.

Each unit's measurements go through its system file's sensors (:mod:`inverter_plant.sensors`), as the one-unit
plant's do; unit k's noise is seeded with its file's seed + k, so identical units do not read identical noise.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from gfvsi_interfaces.schema import Measurement

from .bridge import BRIDGE_MODELS, saturate, unipolar_pulse
from .grid import GridSource
from .model import check_grid_impedance
from .parameters import ParameterError, SystemParameters
from .sensors import SensorChain
from .simulator import van_loan

__all__ = ["FeederLine", "NetworkModel", "NetworkPlant", "NetworkTripped", "Unit", "network_matrices", "network_model",
           "path_matrix"]

#: Outputs of each unit, in this order: grid current (A), its bus voltage (V), inverter-side current (A), v_c (V).
UNIT_OUTPUTS = ("i_inv", "v_pcc", "i_l", "v_c")


@dataclass(frozen=True)
class FeederLine:
    """A line segment from bus ``parent`` (-1: the source's terminals) to the next bus; ``l_h`` H, ``r_ohm`` Ohm.

    Bus b is the far end of line b, so the lines list the buses in order, each after its parent.
    """

    parent: int
    l_h: float
    r_ohm: float


@dataclass(frozen=True)
class Unit:
    """An inverter (its system file's values) and the bus it connects to (-1: the source's terminals)."""

    params: SystemParameters
    bus: int = -1


class NetworkTripped(RuntimeError):
    """A unit tripped on over-current; the network does not model a blocked bridge, so it stops."""


def _check_feeder(units: Sequence[Unit], lines: Sequence[FeederLine]) -> None:
    if not units:
        raise ParameterError("a network needs at least one unit")
    for b, line in enumerate(lines):
        if not -1 <= line.parent < b:
            raise ParameterError(f"line {b}: its parent bus {line.parent} must be -1 (the source) or a bus before it "
                                 f"(0..{b - 1})")
        for name, value in (("l_h", line.l_h), ("r_ohm", line.r_ohm)):
            if not math.isfinite(value) or value < 0.0:
                raise ParameterError(f"line {b}: '{name}' must be a finite value >= 0, got {value!r}")
    for k, unit in enumerate(units):
        if not -1 <= unit.bus < len(lines):
            raise ParameterError(f"unit {k}: bus {unit.bus} does not exist (buses -1..{len(lines) - 1})")
        if not math.isclose(unit.params.ts, units[0].params.ts, rel_tol=1e-12):
            raise ParameterError(f"unit {k}: Ts {unit.params.ts!r} s differs from unit 0's {units[0].params.ts!r} s; "
                                 "the network runs one control period")


def _bus_paths(lines: Sequence[FeederLine]) -> np.ndarray:
    """Return (1 + lines, 1 + lines): row 1 + b marks the impedances on bus b's path to the emf (row 0: bus -1).

    Column 0 is the Thevenin impedance (on every path), column 1 + j line j.
    """
    paths = np.zeros((1 + len(lines), 1 + len(lines)))
    paths[:, 0] = 1.0
    for bus in range(len(lines)):
        walk = bus
        while walk >= 0:
            paths[1 + bus, 1 + walk] = 1.0
            walk = lines[walk].parent
    return paths


def path_matrix(units: Sequence[Unit], lines: Sequence[FeederLine]) -> np.ndarray:
    """Return the path matrix ``P``, shape (1 + lines, units): which impedances each unit's current flows through.

    Row 0 is the Thevenin impedance (every unit), row 1 + b line b (the units at bus b and downstream of it).
    """
    _check_feeder(units, lines)
    return _bus_paths(lines)[[unit.bus + 1 for unit in units]].T


@dataclass(frozen=True)
class NetworkModel:
    """The network's matrices (:func:`network_matrices`) and every bus voltage, ``v_bus = bus_c x + bus_d v_th``.

    ``bus_c`` (1 + lines, 3N) and ``bus_d`` (1 + lines,): row 0 the source's terminals (bus -1), row 1 + b bus b.
    """

    a: np.ndarray
    b: np.ndarray
    c: np.ndarray
    d: np.ndarray
    bus_c: np.ndarray
    bus_d: np.ndarray


def network_model(units: Sequence[Unit], lines: Sequence[FeederLine] = (), l_th: float = 0.0,
                  r_th: float = 0.0) -> NetworkModel:
    """Return the network's state-space model and its bus voltages (see :func:`network_matrices`)."""
    check_grid_impedance(l_th, r_th)
    _check_feeder(units, lines)
    paths = _bus_paths(lines)
    p = paths[[unit.bus + 1 for unit in units]].T
    n = len(units)
    l_line = np.array([l_th, *(line.l_h for line in lines)])
    r_line = np.array([r_th, *(line.r_ohm for line in lines)])
    m = np.diag([u.params.l_g for u in units]) + p.T @ np.diag(l_line) @ p
    r = np.diag([u.params.r_g for u in units]) + p.T @ np.diag(r_line) @ p
    m_inv = np.linalg.inv(m)  # symmetric positive definite: every unit has its own L_g > 0
    a, b = np.zeros((3 * n, 3 * n)), np.zeros((3 * n, n + 1))
    i_l, v_c, i_g = (np.arange(n) * 3 + j for j in range(3))
    for k, unit in enumerate(units):
        q = unit.params
        a[i_l[k], i_l[k]], a[i_l[k], v_c[k]], b[i_l[k], k] = -q.r_f / q.l_f, -1.0 / q.l_f, 1.0 / q.l_f
        a[v_c[k], i_l[k]], a[v_c[k], i_g[k]] = 1.0 / q.c_f, -1.0 / q.c_f
    # M di/dt = v_c - R i - 1 v_th
    a[np.ix_(i_g, v_c)] = m_inv
    a[np.ix_(i_g, i_g)] = -m_inv @ r
    b[i_g, n] = -m_inv @ np.ones(n)
    # Each bus's voltage: the emf plus the drops along its path, L_j d(P_j i)/dt + R_j P_j i for the lines j on it.
    drop_l, drop_r = (paths * l_line) @ p, (paths * r_line) @ p
    bus_c = drop_l @ a[i_g, :]
    bus_c[:, i_g] += drop_r
    bus_d = 1.0 + drop_l @ b[i_g, n]
    # A unit's v_pcc is its bus's voltage; no bridge feeds through to it (the bridges drive the i_l rows only).
    c, d = np.zeros((4 * n, 3 * n)), np.zeros((4 * n, n + 1))
    rows = {name: np.arange(n) * 4 + j for j, name in enumerate(UNIT_OUTPUTS)}
    c[rows["i_inv"], i_g] = 1.0
    c[rows["i_l"], i_l] = 1.0
    c[rows["v_c"], v_c] = 1.0
    own_bus = [unit.bus + 1 for unit in units]
    c[rows["v_pcc"], :] = bus_c[own_bus]
    d[rows["v_pcc"], n] = bus_d[own_bus]
    return NetworkModel(a, b, c, d, bus_c, bus_d)


def network_matrices(units: Sequence[Unit], lines: Sequence[FeederLine] = (), l_th: float = 0.0,
                     r_th: float = 0.0) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Return ``(A, B, C, D)`` of the network, SI units.

    States ``[i_l, v_c, i_inv]`` of unit 0, then of unit 1, ... (3N); inputs ``[v_inv of each unit, v_th]`` (N + 1);
    outputs :data:`UNIT_OUTPUTS` of unit 0, then of unit 1, ... (4N). Shapes (3N, 3N), (3N, N+1), (4N, 3N), (4N, N+1).
    """
    model = network_model(units, lines, l_th, r_th)
    return model.a, model.b, model.c, model.d


class NetworkPlant:
    """The units and the feeder, advanced one control period at a time (see the module docstring).

    Parameters
    ----------
    units : sequence of Unit
    lines : sequence of FeederLine
    l_th, r_th : float
        Thevenin inductance (H) and resistance (Ohm) at the head.
    bridge_model : {'averaged', 'switched'}
        Of every unit.
    grid : GridSource, optional
        The Thevenin emf; by default unit 0's system file's grid (``v_rms``, ``f0``, harmonics).
    connected : sequence of bool, optional
        Which units are connected at the start (default: all).
    """

    def __init__(self, units: Sequence[Unit], lines: Sequence[FeederLine] = (), l_th: float = 0.0,
                 r_th: float = 0.0, bridge_model: str = "averaged", grid: GridSource | None = None,
                 connected: Sequence[bool] | None = None) -> None:
        if bridge_model not in BRIDGE_MODELS:
            raise ParameterError(f"'bridge_model' must be one of {BRIDGE_MODELS}, got {bridge_model!r}")
        self.units, self.lines = tuple(units), tuple(lines)
        first = self.units[0].params
        self.grid = grid if grid is not None else GridSource(first.v_rms, first.f0, harmonics=dict(first.harmonics))
        self.bridge_model, self.step_index, self.time_origin = bridge_model, 0, 0.0
        self.trip_reason = ""
        self._ts = first.ts
        self._v_dc = np.array([u.params.v_dc for u in self.units])
        self._trip = np.array([u.params.trip_current for u in self.units])
        self._x = np.zeros(3 * len(self.units))
        self.sensors = [SensorChain(u.params.sensors.model_copy(update={"seed": u.params.sensors.seed + k}), self._ts)
                        for k, u in enumerate(self.units)]
        self.connected = [True] * len(self.units) if connected is None else [bool(c) for c in connected]
        if len(self.connected) != len(self.units):
            raise ParameterError(f"'connected' names {len(self.connected)} units, the network has {len(self.units)}")
        _check_feeder(self.units, self.lines)
        self.set_grid_impedance(l_th, r_th)

    def set_grid_impedance(self, l_th: float, r_th: float) -> None:
        """Change the Thevenin L_Th (H) and R_Th (Ohm) at the head; the states carry over."""
        check_grid_impedance(l_th, r_th)
        self.l_th, self.r_th = l_th, r_th
        self._rebuild()

    def connect(self, k: int) -> None:
        """Close unit ``k``'s breaker now: it joins with no current and ``v_c`` at its bus voltage (pre-charged)."""
        if self.connected[k]:
            raise ParameterError(f"unit {k} is connected already")
        self._x[3 * k:3 * k + 3] = (0.0, self._bus_voltage(self.units[k].bus), 0.0)
        self.connected[k] = True
        self._rebuild()

    def _rebuild(self) -> None:
        """Compute the matrices of the connected units (the others hold no current) and every bus-voltage row."""
        self._on = np.flatnonzero(self.connected)
        self._rows = np.concatenate([np.arange(3 * k, 3 * k + 3) for k in self._on]) if self._on.size else \
            np.zeros(0, dtype=int)
        on_units = [self.units[k] for k in self._on]
        if not on_units:  # every bus at the emf
            self._bus_c, self._bus_d = np.zeros((1 + len(self.lines), 0)), np.ones(1 + len(self.lines))
            return
        model = network_model(on_units, self.lines, self.l_th, self.r_th)
        a, b, self._c, self._d, self._bus_c, self._bus_d = model.a, model.b, model.c, model.d, model.bus_c, model.bus_d
        n, ts = len(on_units), self._ts
        self._phi, gamma0, gamma1 = van_loan(a, b, ts)
        self._gamma_bridges, self._gamma_th0, self._gamma_th1 = gamma0[:, :n], gamma0[:, n], gamma1[:, n]
        eigenvalues, vectors = np.linalg.eig(a)
        weights = np.linalg.solve(vectors, b[:, :n])  # (modes, units): each bridge's share of each mode
        placement = np.exp(0.75 * eigenvalues * ts) + np.exp(0.25 * eigenvalues * ts)
        self._half_lambda = eigenvalues / 2.0
        # unit k's pulses move the state by  vectors @ (pulse_weight[:, k] * sinh(lambda w_k / 2))  (lossy: no lambda 0)
        self._vectors, self._pulse_weight = vectors, (2.0 * placement / eigenvalues)[:, None] * weights

    @property
    def state(self) -> np.ndarray:
        """``[i_l, v_c, i_inv]`` of every unit in turn (A, V, A), a copy."""
        return self._x.copy()

    @state.setter
    def state(self, value: Sequence[float]) -> None:
        self._x = np.array(value, dtype=float).reshape(3 * len(self.units))

    @property
    def time(self) -> float:
        """Simulation time of the current sample, s: ``step_index ts - time_origin``."""
        return self.step_index * self._ts - self.time_origin

    def _bus_voltage(self, bus: int) -> float:
        """Return the voltage of ``bus`` now (V; -1: the source's terminals)."""
        return float(self._bus_c[bus + 1] @ self._x[self._rows] + self._bus_d[bus + 1] * self.grid.value())

    def measure(self) -> list[Measurement]:
        """Return each unit's samples at the current time (its ``v_pcc`` is its bus voltage), once per step.

        A disconnected unit measures its bus voltage (as ``v_pcc`` and, pre-charged, ``v_c``) and no current. With
        sensors in a unit's system file, its ``i_inv``, ``v_pcc``, ``i_l``, ``v_c`` are their readings.
        """
        v_th = self.grid.value()
        tripped = bool(self.trip_reason)
        true: list[tuple[float, float, float, float]] = []
        for on, unit in zip(self.connected, self.units, strict=True):
            v_bus = 0.0 if on else self._bus_voltage(unit.bus)  # a connected unit's values come from the model below
            true.append((0.0, v_bus, 0.0, v_bus))
        if self._on.size:
            y = self._c @ self._x[self._rows] + self._d[:, -1] * v_th
            for j, k in enumerate(self._on):
                true[k] = (float(y[4 * j]), float(y[4 * j + 1]), float(y[4 * j + 2]), float(y[4 * j + 3]))
        out = []
        for values, chain in zip(true, self.sensors, strict=True):
            read = chain.sense(dict(zip(UNIT_OUTPUTS, values, strict=True))) if chain.active else None
            i_inv, v_pcc, i_l, v_c = values if read is None else (read[name] for name in UNIT_OUTPUTS)
            out.append(Measurement(self.step_index, self.time, i_inv, v_pcc, i_l, v_c, v_th, self.l_th, self.r_th,
                                   tripped))
        return out

    def true_i_inv(self) -> np.ndarray:
        """Return every unit's true grid current now (A; 0 for a disconnected unit), whatever its sensors read."""
        return self._x[2::3].copy()

    def advance(self, v_commands: Sequence[float]) -> None:
        """Apply each unit's command (V, saturated to its +-v_dc) over ``[t_k, t_k + ts)`` and move to k + 1.

        A disconnected unit's command is ignored (it carries no current).

        Raises
        ------
        NetworkTripped
            Once a unit's ``|i_l|`` or ``|i_inv|`` has exceeded its trip current (now or before).
        """
        if self.trip_reason:
            raise NetworkTripped(self.trip_reason)
        if len(v_commands) != len(self.units):
            raise ValueError(f"{len(v_commands)} commands for {len(self.units)} units")
        ts, grid = self._ts, self.grid
        if self._on.size:
            v_th0, v_th1 = grid.value(), grid.value(ts)
            x = self._x[self._rows]
            base = self._phi @ x + self._gamma_th0 * v_th0 + self._gamma_th1 * (v_th1 - v_th0)
            commands = [(float(v_commands[int(k)]), self._v_dc[k]) for k in self._on]
            if self.bridge_model == "averaged":
                self._x[self._rows] = base + self._gamma_bridges @ np.array([saturate(v, v_dc) for v, v_dc in commands])
            else:
                pulses = np.array([unipolar_pulse(v, v_dc, ts) for v, v_dc in commands])
                levels, widths = pulses[:, 0], pulses[:, 1]
                modal = (self._pulse_weight * np.sinh(np.outer(self._half_lambda, widths))) @ levels
                self._x[self._rows] = base + (self._vectors @ modal).real
        grid.advance(ts)
        self.step_index += 1
        currents = np.abs(self._x.reshape(-1, 3)[:, [0, 2]]).max(axis=1)
        over = np.flatnonzero(currents > self._trip)
        if over.size:
            k = int(over[0])
            self.trip_reason = (f"over-current: unit {k} |i| = {currents[k]:.1f} A > trip_current "
                                f"{self._trip[k]:.1f} A at step {self.step_index}")
