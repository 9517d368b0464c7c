"""The physical limit of tracking: the least RMS error any controller could reach over a segment.

Over a segment of samples ``k0 .. k1-1`` on a fixed grid impedance the plant is linear, so from what a run did
(``i_inv`` under the applied commands ``v``) any other command sequence ``v + dv`` gives

    i_inv' = i_inv + H dv

with ``H`` the lower-triangular Toeplitz matrix of the sampled pulse response (exact ZOH plant, the one-sample
computation delay: the command of period p reaches the sample p + 1 first). The command over the segment's first
period was computed before it and cannot change. The limit is the bounded least-squares problem

    min || i_ref - i_inv - H dv ||   subject to  -V_dc <= v + dv <= V_dc,

a convex box-constrained quadratic programme, solved by a log-barrier interior-point method with Newton steps on the
dense normal equations (one Cholesky factorisation of the segment's n x n matrix per Newton step); scipy's
``lsq_linear`` and L-BFGS-B solve the same problem but take longer on these ill-conditioned matrices (the sampled
LCL has a sampling zero outside the unit circle, so ``H`` is nearly singular and no deadbeat shortcut exists). The
solver may look ahead (it knows the whole reference and grid voltage), so the result is a lower bound for every
controller, causal or not, that starts the segment from the same state; it never exceeds the run's own error
(``dv = 0`` is feasible).
"""

from __future__ import annotations

import math

import numpy as np
import scipy.linalg

from inverter_plant import SystemParameters
from inverter_plant.sampled_loop import discrete_plant

__all__ = ["box_least_squares", "pulse_response", "segment_limit_pct", "tracking_limit"]

_INTERIOR = 1e-3  # the barrier starts from the run's commands pulled this fraction toward zero
_GAP = 1e-7  # stop when the barrier's duality gap is this fraction of the run's squared error
_NEWTON_STEPS = 50  # Newton steps at most per barrier weight


def pulse_response(params: SystemParameters, l_th: float, r_th: float, n: int) -> np.ndarray:
    """``h[j]``, j = 0..n-1: the grid-current sample j + 1 periods after a 1 V command held over one period, A.

    From the plant without the computation delay: ``H`` counts from the period a command is applied in.
    """
    plant = discrete_plant(params, l_th, r_th, outputs=("i_inv",))
    a, b, c = plant.A, plant.B[:, 0], plant.C[0]
    h = np.empty(n)
    x = b.copy()
    for j in range(n):
        h[j] = c @ x
        x = a @ x
    return h


def box_least_squares(matrix: np.ndarray, target: np.ndarray, lower: np.ndarray, upper: np.ndarray,
                      start: np.ndarray) -> tuple[np.ndarray, float]:
    """``argmin ||target - matrix x||^2`` over ``lower <= x <= upper`` from a strictly interior ``start``.

    Log barrier ``-mu sum(log(x - lower) + log(upper - x))``, ``mu`` divided by 10 until the duality gap
    ``mu * len(x)`` is below ``_GAP`` times ``||target||^2``; Newton steps with a fraction-to-boundary rule and
    Armijo backtracking. Returns ``(x, squared residual)``.
    """
    gram = matrix.T @ matrix
    rhs = matrix.T @ target
    base = float(target @ target)
    scale = max(base, 1e-300)

    def objective(y: np.ndarray) -> float:
        return base - 2.0 * float(rhs @ y) + float(y @ gram @ y)

    x = np.asarray(start, dtype=float).copy()
    if not np.all((x > lower) & (x < upper)):
        raise ValueError("the start of the barrier method must lie strictly inside the bounds")
    mu = scale / x.size
    while mu * x.size > _GAP * scale:
        def barrier(y: np.ndarray, mu: float = mu) -> float:
            return objective(y) - mu * float(np.sum(np.log(y - lower)) + np.sum(np.log(upper - y)))

        for _ in range(_NEWTON_STEPS):
            below, above = x - lower, upper - x
            gradient = 2.0 * (gram @ x - rhs) - mu * (1.0 / below - 1.0 / above)
            hessian = 2.0 * gram
            hessian[np.diag_indices_from(hessian)] += mu * (1.0 / below**2 + 1.0 / above**2)
            try:
                step = -scipy.linalg.cho_solve(scipy.linalg.cho_factor(hessian), gradient)
            except np.linalg.LinAlgError:
                step = -np.linalg.lstsq(hessian, gradient, rcond=None)[0]
            decrease = float(gradient @ step)
            if -decrease < 1e-14 * scale:  # the Newton decrement is at round-off relative to the run's error
                break
            down, up = step < 0, step > 0
            ratio = np.concatenate([-below[down] / step[down], above[up] / step[up]])
            # Fraction to the boundary: go at most 99 % of the way to the nearest bound, staying strictly inside.
            t = min(1.0, 0.99 * float(ratio.min())) if ratio.size else 1.0
            current = barrier(x)
            # Backtracking line search: halve the step until it gives at least 1/4 of the predicted decrease (Armijo).
            while t > 1e-12 and barrier(x + t * step) > current + 0.25 * t * decrease:
                t *= 0.5
            x = x + t * step
        mu *= 0.1  # next barrier weight: ten times smaller, so the duality gap shrinks tenfold per outer round
    return x, max(objective(x), 0.0)


def tracking_limit(params: SystemParameters, i_ref: np.ndarray, i_inv: np.ndarray, v_applied: np.ndarray,
                   l_th: float, r_th: float) -> float:
    """Least RMS tracking error (A) reachable over one segment.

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

    Returns
    -------
    float
        The least RMS of ``i_ref - i_inv'`` over the segment, A.
    """
    i_ref, i_inv, v_applied = (np.asarray(x, dtype=float) for x in (i_ref, i_inv, v_applied))
    n = i_ref.size
    if not (i_inv.size == n and v_applied.size == n) or n < 3:
        raise ValueError("i_ref, i_inv and v_applied must have the same length (>= 3 samples)")
    if not np.all(np.isfinite(np.concatenate([i_ref, i_inv, v_applied]))):
        raise ValueError("the segment has non-finite samples (a missing reference or command)")
    if np.any(np.abs(v_applied) > params.v_dc * (1.0 + 1e-9)):
        raise ValueError(f"v_applied exceeds the bridge limit +-{params.v_dc} V")
    h = pulse_response(params, l_th, r_th, n - 1)
    # columns: commands of periods 1..n-1 (period 0's was fixed before the segment); rows: samples 0..n-1
    toeplitz = np.zeros((n, n - 1))
    toeplitz[1:, :] = scipy.linalg.toeplitz(h, np.zeros(n - 1))
    v = np.clip(v_applied[1:], -params.v_dc, params.v_dc)
    target = i_ref - i_inv
    _, squared = box_least_squares(toeplitz, target, -params.v_dc - v, params.v_dc - v, -_INTERIOR * v)
    return math.sqrt(squared / n)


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
