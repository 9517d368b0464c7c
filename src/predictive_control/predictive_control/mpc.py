"""Constrained finite-horizon model-predictive current control on the sampled LCL model.

Per step, on the error system of :mod:`.model` (``e_z[j+1] = A e_z[j] + b e_v[j]`` from the sensed ``e_z[0]``)::

    minimise    sum_{j=1}^{N-1} q (i_inv - i_ref)[j]^2  +  e_z[N]' P e_z[N]  +  r sum_{j=0}^{N-1} e_v[j]^2
    subject to  |v[j]| <= V_dc                    v[j] = e_v[j] + gamma S^j w   (the bridge: hard bounds)
                |i_l[j]| <= i_max, j = 2..N       i_l[j] = (e_z[j] + Pi S^j w)[0]  (soft: never infeasible)

and the first command ``v[0]`` goes to the bridge. ``P`` is the Riccati solution of the same cost over an infinite
horizon, so without active constraints the optimum's first move is the LQ state feedback (:func:`.model.lq_gain`)
whatever ``N``: :func:`mpc_law` is that feedback as an LTI system for the loop analysis, and the horizon matters
only while a constraint binds. The weights are per unit of the inverter (``q_pu`` on the error in rated peak
currents, ``r_pu`` on the command in rated peak voltages), the current limit a fraction of the plant's trip
current, so one tuning file serves any inverter.

The quadratic program is dense (``N`` unknowns, ``2 N`` bounds and ``N - 1`` current rows) and solved by DAQP, a
dual active-set solver for small dense problems, warm-started from the previous step's solution shifted by one
period. Its Hessian is the same at every step. Most steps have no active constraint: the unconstrained optimum,
one matrix-vector product, is checked against every constraint first and is then the solution exactly.

Tuning file (``config/mpc.yaml``)::

    horizon_steps: 8               # N
    q_pu: 1.0                      # weight on (i_inv - i_ref) / I_peak
    r_pu: 0.3                      # weight on the error command / V_peak
    current_limit_of_trip: 0.97    # i_max as a fraction of the plant's trip current (|i_l|)
    pcc_bandwidth_hz: 50.0         # the PCC estimator (see predictive_control.model)
    design_box: {...}              # the grid it was checked for (optional)
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import TYPE_CHECKING, NamedTuple

import daqp  # type: ignore[import-not-found]  # ships no type information
import numpy as np
from pydantic import Field

from gfvsi_common.config import ConfigModel, ParameterError, load_model, shipped_config
from gfvsi_common.design_box import DesignBox
from inverter_plant import SystemParameters

from .model import I_INV, I_L, N_STATES, PredictionModel, lq_gain, prediction_model
from .regulator import RegulatorController, linear_law

if TYPE_CHECKING:
    import control

__all__ = ["MpcController", "MpcTuning", "StepProblem", "default_tuning_path", "load_tuning", "mpc_law"]

_SOFT = 8  # DAQP's sense flag of a soft constraint
_OPTIMAL = (1, 2)  # DAQP exit flags: optimal, optimal with soft constraints violated


class TuningError(ParameterError):
    """The MPC tuning file is missing or malformed; the message names the key and the problem."""


class MpcTuning(ConfigModel):
    """The MPC's tuning (the module docstring's keys)."""

    horizon_steps: int = Field(ge=2, le=200)
    q_pu: float = Field(gt=0.0)
    r_pu: float = Field(gt=0.0)
    current_limit_of_trip: float = Field(gt=0.0, le=1.0)
    pcc_bandwidth: float = Field(alias="pcc_bandwidth_hz", gt=0.0)
    design_box: DesignBox | None = None


def default_tuning_path() -> Path:
    """Return the shipped ``config/mpc.yaml``."""
    return shipped_config("predictive_control", "mpc.yaml")


def load_tuning(path: str | Path | None = None) -> MpcTuning:
    """Load and validate an MPC tuning file (the shipped one if omitted); errors name file, line and key."""
    return load_model(path if path is not None else default_tuning_path(), MpcTuning, "MPC tuning file",
                      TuningError)


def _weights(params: SystemParameters, tuning: MpcTuning) -> tuple[float, float]:
    """``(q, r)`` in 1/A^2 and 1/V^2 from the per-unit weights."""
    return tuning.q_pu / params.i_rated_peak**2, tuning.r_pu / (math.sqrt(2.0) * params.v_rms) ** 2


class StepProblem(NamedTuple):
    """One step's QP, the error commands ``U`` (V) over the horizon as unknowns.

    Minimise ``0.5 U' hessian U + linear' U`` subject to ``lower <= U <= upper`` (the bridge, hard) and
    ``rows_lower <= rows U <= rows_upper`` (the current, A, soft); ``unconstrained`` is the optimum without them.
    """

    hessian: np.ndarray
    linear: np.ndarray
    unconstrained: np.ndarray
    lower: np.ndarray
    upper: np.ndarray
    rows: np.ndarray
    rows_lower: np.ndarray
    rows_upper: np.ndarray


class _Problem:
    """The dense QP's matrices over horizon ``n``: everything that does not change from step to step."""

    def __init__(self, model: PredictionModel, q: float, r: float, n: int) -> None:
        a, b = model.a, model.b
        gain, riccati = lq_gain(model, q, r)
        self.lq_gain = gain
        powers = [np.linalg.matrix_power(a, j) for j in range(n + 1)]
        # e_z[j] = free[j] e_z[0] + forced[j] U, j = 1..n
        free = np.array(powers[1:])  # (n, 4, 4)
        forced = np.zeros((n, N_STATES, n))
        for j in range(1, n + 1):
            for i in range(j):
                forced[j - 1, :, i] = powers[j - 1 - i] @ b
        weight = np.zeros((n, N_STATES, N_STATES))
        weight[:, I_INV, I_INV] = q
        weight[-1] = riccati
        self.hessian = 2.0 * (np.einsum("jsi,jst,jtk->ik", forced, weight, forced) + r * np.eye(n))
        self.linear = 2.0 * np.einsum("jsi,jst,jtk->ik", forced, weight, free)  # f = linear @ e_z[0]
        self.unconstrained = -np.linalg.solve(self.hessian, self.linear)  # U* = unconstrained @ e_z[0]
        s_powers = [np.linalg.matrix_power(model.s, j) for j in range(n + 1)]
        self.command_shift = np.array([model.gamma @ s_powers[j] for j in range(n)])  # v[j] - e_v[j] = shift @ w
        # i_l[j], j = 2..n (j = 1 does not depend on U): rows of free, forced and the steady state
        self.current_free = free[1:, I_L, :]
        self.current_forced = forced[1:, I_L, :]
        self.current_shift = np.array([(model.pi @ s_powers[j])[I_L] for j in range(2, n + 1)])


class MpcController(RegulatorController):
    """The constrained MPC of the module docstring.

    Parameters
    ----------
    params : SystemParameters
        The inverter: the model, the limits and the per-unit bases come from it.
    tuning : MpcTuning

    Attributes
    ----------
    constrained_steps : int
        Steps whose unconstrained optimum broke a constraint (and that DAQP solved).
    """

    def __init__(self, params: SystemParameters, tuning: MpcTuning) -> None:
        model = prediction_model(params)
        super().__init__(model, tuning.pcc_bandwidth, tuning.design_box)
        self.tuning = tuning
        q, r = _weights(params, tuning)
        self.problem = _Problem(model, q, r, tuning.horizon_steps)
        self.v_limit = params.v_dc
        self.i_max = tuning.current_limit_of_trip * params.trip_current
        n = tuning.horizon_steps
        self._sense = np.array([0] * n + [_SOFT] * (n - 1), dtype=np.int32)
        self._previous: np.ndarray | None = None  # the last solution, for the warm start
        self._solution: np.ndarray | None = None
        self.constrained_steps = 0

    def step_problem(self, error: np.ndarray, w: np.ndarray) -> StepProblem:
        """Return the QP of the step with error state ``error`` (shape (4,)) and exosystem ``w`` (shape (4,))."""
        problem = self.problem
        shift = problem.command_shift @ w
        current = problem.current_free @ error + problem.current_shift @ w
        return StepProblem(problem.hessian, problem.linear @ error, problem.unconstrained @ error,
                           -self.v_limit - shift, self.v_limit - shift, problem.current_forced,
                           -self.i_max - current, self.i_max - current)

    def feedback(self, error: np.ndarray, w: np.ndarray) -> float:
        """Solve the step's QP; return its first error command ``e_v[0]`` (V)."""
        qp = self.step_problem(error, w)
        solution = qp.unconstrained
        rows = qp.rows @ solution
        if (np.any(solution < qp.lower) or np.any(solution > qp.upper) or np.any(rows < qp.rows_lower)
                or np.any(rows > qp.rows_upper)):
            start = None if self._previous is None else np.append(self._previous[1:], self._previous[-1])
            solution, _, flag, _ = daqp.solve(qp.hessian, qp.linear, qp.rows, np.concatenate([qp.upper, qp.rows_upper]),
                                              np.concatenate([qp.lower, qp.rows_lower]), self._sense,
                                              primal_start=start)
            if flag not in _OPTIMAL:
                raise RuntimeError(f"DAQP found no solution of the MPC step (exit flag {flag})")
            self.constrained_steps += 1
        self._solution = solution
        return float(solution[0])

    def update(self, v_applied: float) -> None:
        """Commit the step (see :meth:`.regulator.RegulatorController.update`); keep its solution to warm-start."""
        super().update(v_applied)
        self._previous = self._solution

    def reset(self) -> None:
        """Forget every state and the warm start."""
        super().reset()
        self._previous = self._solution = None


def mpc_law(params: SystemParameters, tuning: MpcTuning) -> control.StateSpace:
    """Return the MPC without active constraints (its LQ feedback) as a discrete LTI system, for the loop analysis."""
    model = prediction_model(params)
    gain, _ = lq_gain(model, *_weights(params, tuning))
    return linear_law(model, gain, tuning.pcc_bandwidth)
