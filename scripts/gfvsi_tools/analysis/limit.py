"""The physical limit of tracking: the least RMS error any controller could reach over a segment.

Over a segment of samples ``k = 0 .. n-1`` on a fixed grid impedance the plant is linear, so from what a run did
(``i_inv`` under the applied commands ``v``) any other command sequence ``v + dv`` gives ``i_inv + C dx`` with

    dx[k+1] = Phi dx[k] + Gamma dv[k],   dx[0] = 0

the plant sampled exactly with a zero-order hold (:func:`inverter_plant.discretize.zoh`). ``v[p]`` is the command
applied over period p, ``[t_p, t_{p+1})``, so it reaches the sample p + 1 first, exactly as in the plant node and
the in-process loop. The command over the segment's first period was computed before the segment and cannot change;
the one over its last period reaches no sample of it. The limit is the box-constrained least-squares problem

    min  sum_k (i_ref[k] - i_inv[k] - C dx[k])^2   subject to the recursion and  -V_dc <= v + dv <= V_dc,

written as a sparse QP in the commands and the states (the recursion as banded equality constraints, the bridge's
box on the commands) and solved by PIQP (proximal interior point); Clarabel (interior point) solves the same problem
as an independent check. Measured on the shipped cases' segments (600-2 200 samples): PIQP 0.01-0.08 s, Clarabel
0.05-0.24 s, optima within 1e-10 relative of each other; the dense barrier method they replace took ~30 s.
The reported error is that of the solver's command sequence propagated through the recursion, so it is attained by
a feasible sequence (:attr:`LimitSolution.v_applied`), which applied to the plant simulator from the run's state
gives the same error. The solver may look ahead (it knows the whole reference and grid voltage), so the result is a
lower bound for every controller, causal or not, that starts the segment from the same state; it never exceeds the
run's own error (``dv = 0`` is feasible).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from inverter_plant import SystemParameters
from inverter_plant.discretize import zoh
from inverter_plant.model import INPUTS, STATES, matrices

__all__ = ["SOLVERS", "LimitSolution", "optimal_commands", "segment_limit_pct", "tracking_limit"]

_I_INV = STATES.index("i_inv")
_V_INV = INPUTS.index("v_inv")
# Interior-point tolerances: a duality gap of 1e-10 relative puts the optimum's RMS within ~1e-9 of the true least
# error, far below the 1e-6 at which two solvers are compared (the QP is scaled to O(1), see _QP).
_TOLERANCE = 1e-10


@dataclass(frozen=True)
class LimitSolution:
    """The optimum of one segment.

    Attributes
    ----------
    rms_a : float
        RMS of ``i_ref - i_inv'`` over the segment's n samples, A.
    v_applied : ndarray, shape (n,)
        The optimal command applied over each sample's period, V (the first and last as in the run).
    i_inv : ndarray, shape (n,)
        The grid current it gives, A.
    solver : str
        The QP solver that found it.
    solve_s : float
        Wall-clock time of the solve, s.
    """

    rms_a: float
    v_applied: np.ndarray
    i_inv: np.ndarray
    solver: str
    solve_s: float


@dataclass(frozen=True)
class _QP:
    """``min 0.5 z' P z + q' z`` s.t. ``A_eq z = 0``, ``lower <= z[:m] <= upper``; ``z = [u, x]``, scaled.

    ``u`` (m = n - 2) are the command changes of periods 1 .. n-2 over V_dc; ``x`` the state changes at samples
    2 .. n-1, per unit of ``scale`` (A, V, A).
    """

    p: sp.csc_matrix
    q: np.ndarray
    a_eq: sp.csc_matrix
    lower: np.ndarray
    upper: np.ndarray


def _qp(phi: np.ndarray, gamma: np.ndarray, target: np.ndarray, v: np.ndarray, v_dc: float,
        scale: np.ndarray) -> _QP:
    n_x = phi.shape[0]
    m = target.size - 2
    phi_s = phi * scale[None, :] / scale[:, None]
    gamma_s = gamma * v_dc / scale
    # x_0 = gamma_s u_0 (dx[1] = 0: the first period's command is fixed); x_i = phi_s x_{i-1} + gamma_s u_i.
    shift = sp.eye(m, k=-1, format="csc")
    a_eq = sp.hstack([-sp.kron(sp.eye(m), gamma_s[:, None]),
                      sp.eye(m * n_x) - sp.kron(shift, phi_s)], format="csc")
    weight = np.zeros(n_x)
    weight[_I_INV] = 1.0
    p = sp.block_diag([sp.csc_matrix((m, m)), sp.kron(sp.eye(m), sp.diags(2.0 * weight))], format="csc")
    tracked = target[2:] / scale[_I_INV]
    q = np.concatenate([np.zeros(m), -2.0 * np.kron(tracked, weight)])
    lower = (-v_dc - v[1:-1]) / v_dc
    upper = (v_dc - v[1:-1]) / v_dc
    return _QP(p, q, a_eq, lower, upper)


def _clarabel(qp: _QP) -> np.ndarray:
    import clarabel

    m, size = qp.lower.size, qp.q.size
    box = sp.eye(m, size, format="csc")
    a = sp.vstack([qp.a_eq, box, -box], format="csc")
    b = np.concatenate([np.zeros(qp.a_eq.shape[0]), qp.upper, -qp.lower])
    settings = clarabel.DefaultSettings()
    settings.verbose = False
    settings.tol_gap_abs = settings.tol_gap_rel = settings.tol_feas = _TOLERANCE
    solver = clarabel.DefaultSolver(sp.triu(qp.p, format="csc"), qp.q, a, b,
                                    [clarabel.ZeroConeT(qp.a_eq.shape[0]), clarabel.NonnegativeConeT(2 * m)],
                                    settings)
    solution = solver.solve()
    if str(solution.status) not in ("Solved", "AlmostSolved"):
        raise RuntimeError(f"Clarabel did not solve the tracking-limit QP: {solution.status}")
    return np.asarray(solution.x)


def _piqp(qp: _QP) -> np.ndarray:
    import piqp

    size = qp.q.size
    solver = piqp.SparseSolver()
    solver.settings.verbose = False
    solver.settings.eps_abs = solver.settings.eps_rel = solver.settings.eps_duality_gap_abs = _TOLERANCE
    solver.settings.eps_duality_gap_rel = _TOLERANCE
    x_lower = np.full(size, -np.inf)
    x_upper = np.full(size, np.inf)
    x_lower[: qp.lower.size], x_upper[: qp.upper.size] = qp.lower, qp.upper
    solver.setup(qp.p, qp.q, qp.a_eq, np.zeros(qp.a_eq.shape[0]), None, None, None, x_lower, x_upper)
    status = solver.solve()
    if status != piqp.PIQP_SOLVED:
        raise RuntimeError(f"PIQP did not solve the tracking-limit QP: {status}")
    return np.asarray(solver.result.x)


#: The QP solvers by name: ``piqp`` (the default) and ``clarabel`` (the independent check).
SOLVERS: dict[str, Callable[[_QP], np.ndarray]] = {"piqp": _piqp, "clarabel": _clarabel}


def _propagate(phi: np.ndarray, gamma: np.ndarray, dv: np.ndarray) -> np.ndarray:
    """``C dx[k]``, k = 0 .. len(dv): the grid-current change of the command changes ``dv`` (period k's at k + 1)."""
    dx = np.zeros(phi.shape[0])
    out = np.zeros(dv.size + 1)
    for k, change in enumerate(dv):
        dx = phi @ dx + gamma * change
        out[k + 1] = dx[_I_INV]
    return out


def optimal_commands(params: SystemParameters, i_ref: np.ndarray, i_inv: np.ndarray, v_applied: np.ndarray,
                     l_th: float, r_th: float, solver: str = "piqp") -> LimitSolution:
    """Find the command sequence with the least RMS tracking error over one segment, and that error.

    Parameters
    ----------
    params : SystemParameters
        The plant (``v_dc`` bounds every command).
    i_ref, i_inv : ndarray, shape (n,)
        Reference and grid current at the segment's samples, A.
    v_applied : ndarray, shape (n,)
        The command applied over each sample's period (the one computed at the sample before), V.
    l_th, r_th : float
        The segment's grid impedance, H and Ohm.
    solver : {'piqp', 'clarabel'}
        The QP solver (:data:`SOLVERS`).

    Returns
    -------
    LimitSolution
    """
    i_ref, i_inv, v_applied = (np.asarray(x, dtype=float) for x in (i_ref, i_inv, v_applied))
    n = i_ref.size
    if not (i_inv.size == n and v_applied.size == n) or n < 3:
        raise ValueError("i_ref, i_inv and v_applied must have the same length (>= 3 samples)")
    if not np.all(np.isfinite(np.concatenate([i_ref, i_inv, v_applied]))):
        raise ValueError("the segment has non-finite samples (a missing reference or command)")
    if np.any(np.abs(v_applied) > params.v_dc * (1.0 + 1e-9)):
        raise ValueError(f"v_applied exceeds the bridge limit +-{params.v_dc} V")
    if solver not in SOLVERS:
        raise ValueError(f"unknown QP solver {solver!r}; choose one of {sorted(SOLVERS)}")
    a, b, _, _ = matrices(params, l_th, r_th)
    phi, gamma = zoh(a, b[:, [_V_INV]], params.ts)
    gamma = gamma[:, 0]
    v = np.clip(v_applied, -params.v_dc, params.v_dc)
    i_base = math.sqrt(2.0) * params.i_rated_rms
    scale = np.where(np.arange(phi.shape[0]) == STATES.index("v_c"), params.v_dc, i_base)
    target = i_ref - i_inv
    started = time.perf_counter()
    z = SOLVERS[solver](_qp(phi, gamma, target, v, params.v_dc, scale))
    solve_s = time.perf_counter() - started
    # The solver's commands, pulled onto the box (interior points can overshoot it by the tolerance), propagated
    # exactly: the error reported is that of a sequence the bridge can apply.
    optimal = v.copy()
    optimal[1:-1] = np.clip(v[1:-1] + params.v_dc * z[: n - 2], -params.v_dc, params.v_dc)
    current = i_inv + _propagate(phi, gamma, optimal[:-1] - v[:-1])
    rms = math.sqrt(float(np.mean((i_ref - current) ** 2)))
    return LimitSolution(rms, optimal, current, solver, solve_s)


def tracking_limit(params: SystemParameters, i_ref: np.ndarray, i_inv: np.ndarray, v_applied: np.ndarray,
                   l_th: float, r_th: float) -> float:
    """Least RMS tracking error (A) reachable over one segment: :func:`optimal_commands`' ``rms_a``."""
    return optimal_commands(params, i_ref, i_inv, v_applied, l_th, r_th).rms_a


def segment_limit_pct(params: SystemParameters, t: np.ndarray, i_ref: np.ndarray, i_inv: np.ndarray,
                      v_inv: np.ndarray, t_start: float, t_end: float, l_th: float | None,
                      r_th: float | None) -> float | None:
    """Compute :func:`tracking_limit` of the samples ``t_start <= t < t_end`` of a run, in % of rated RMS current.

    ``v_inv[k]`` is the command computed at sample k (applied over the next period). None when the grid impedance
    is unknown or the segment has missing samples (a run without commands or references there).
    """
    if l_th is None:
        return None
    index = np.flatnonzero((t >= t_start - 0.5 * params.ts) & (t < t_end - 0.5 * params.ts))
    if index.size < 3 or index[0] == 0:
        return None
    applied = v_inv[index - 1]
    if not (np.all(np.isfinite(applied)) and np.all(np.isfinite(i_ref[index]))):
        return None
    limit = tracking_limit(params, i_ref[index], i_inv[index], applied, l_th, r_th or 0.0)
    return 100.0 * limit / params.i_rated_rms
