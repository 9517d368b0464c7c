"""Sub-optimal H-infinity synthesis with an independently verified gamma and constant D-scales.

``control.hinfsyn`` runs slycot's ``sb10ad`` in its bisect-then-scan mode; measured on this problem it returns a
controller whose true closed-loop norm is 2.5 for a claimed 1.8 (and one that does not even stabilise P). Here
``sb10ad`` is called at fixed gamma (``job=4``, the sub-optimal central controller, which is what ``hinfsyn``
ends with), the closed loop ``F_L(P, K)`` is formed by python-control and its H-infinity norm recomputed with
``control.linfnorm`` (slycot ``ab13dd``); a gamma is accepted only when that norm confirms it. Gamma is bisected
on those confirmed values. The plant is balanced first (``conditioning.balance``) and kept in physical time (s):
time-scaling it (``A/omega_n``, ``B/omega_n``) makes ``sb10ad`` amplify rounding about as ``omega_n^1.7``.
Measured with relative 1e-15 perturbations of A at fixed gamma = 1 (shipped weights and D-scales), K(j 2 pi 60 Hz)
moved by 2.5e-3 on the plant scaled by omega_n = 1e4 rad/s, 5e-6 at 377 rad/s, 1e-8 at 10 rad/s and 8e-10
unscaled. Scaled by 1e4 rad/s, the pipeline under four OpenBLAS kernels gave gammas 0.96934-0.96998 and K 2 %
apart at 1 Hz; unscaled they agree to 1e-13 in gamma and 3e-10 in K.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import control
import numpy as np
import scipy.optimize
from slycot import sb10ad

from .conditioning import balance
from .timelimit import run_with_time_limit

HANG_HINT = ("Check that every weight has damping zeta > 0 and the plant resistances are > 0 (a pole on the "
             "imaginary axis makes slycot hang), or raise synthesis.time_limit_s.")


class SynthesisError(RuntimeError):
    """No controller reaches the requested bound; the message says which and what to relax."""


@dataclass(frozen=True)
class SynthesisResult:
    """A verified H-infinity controller for the (continuous) plant.

    Attributes
    ----------
    controller : control.StateSpace
        Continuous controller, input ``e`` (A), output ``v_inv`` (V), in physical time.
    gamma : float
        Closed-loop H-infinity norm of ``F_L(P, K)``, recomputed with ``linfnorm``.
    gamma_requested : float
        The fixed gamma handed to ``sb10ad``.
    """

    controller: control.StateSpace
    gamma: float
    gamma_requested: float


def closed_loop_norm(plant: control.StateSpace, controller: control.StateSpace) -> float:
    """H-infinity norm of ``F_L(plant, controller)`` (one measurement, one control); ``inf`` if unstable."""
    closed = plant.lft(controller, nu=1, ny=1)
    if closed.nstates and np.max(closed.poles().real) >= 0.0:
        return math.inf
    return float(control.linfnorm(closed)[0])


def _solve(plant: control.StateSpace, gamma: float) -> control.StateSpace | None:
    n, m, p = plant.nstates, plant.ninputs, plant.noutputs
    try:
        out = sb10ad(n, m, p, 1, 1, gamma, plant.A, plant.B, plant.C, plant.D, job=4)
    except (ValueError, ArithmeticError):
        return None  # slycot raises when no admissible controller exists at this gamma
    return control.ss(out[1], out[2], out[3], out[4])


#: (closed-loop norm, requested gamma, the controller's (A, B, C, D))
_Bisected = tuple[float, float, tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]]


def _bisect(plant: control.StateSpace, gamma_max: float, rel_tol: float, back_off: float) -> _Bisected | None:
    """Smallest confirmed gamma on the balanced plant; returns matrices so the result pickles cheaply."""
    best: tuple[float, float, control.StateSpace] | None = None
    controller = _solve(plant, gamma_max)
    if controller is not None and (norm := closed_loop_norm(plant, controller)) <= gamma_max * (1.0 + 1e-6):
        best = (norm, gamma_max, controller)
    if best is None:
        return None
    lo, hi = 0.0, best[0]
    while hi - lo > rel_tol * hi:
        mid = 0.5 * (lo + hi) if lo > 0.0 else 0.5 * hi
        controller = _solve(plant, mid)
        norm = closed_loop_norm(plant, controller) if controller is not None else math.inf
        if norm <= mid * (1.0 + 1e-6):
            best, hi = (norm, mid, controller), mid
        else:
            lo = mid
    # The central controller at the optimum is ill-conditioned; a slightly larger gamma gives a tame one.
    relaxed = best[1] * back_off
    controller = _solve(plant, relaxed)
    if controller is not None and (norm := closed_loop_norm(plant, controller)) <= relaxed * (1.0 + 1e-6):
        best = (norm, relaxed, controller)
    norm, requested, k = best
    return norm, requested, (k.A, k.B, k.C, k.D)


def synthesize(plant: control.StateSpace, gamma_max: float = 1e3, rel_tol: float = 1e-3, back_off: float = 1.02,
               time_limit_s: float = 30.0) -> SynthesisResult:
    """Synthesise a verified sub-optimal H-infinity controller of the physical-time plant P (last input/output = u/y).

    Parameters
    ----------
    plant : control.StateSpace
        Generalised plant, continuous, in s.
    gamma_max : float
        Start of the bisection; no controller below it means the problem is infeasible.
    rel_tol : float
        Relative width of the final gamma bracket.
    back_off : float
        Factor above the smallest confirmed gamma at which the delivered controller is computed.
    time_limit_s : float
        Wall-clock limit for the whole bisection.

    Raises
    ------
    SynthesisError
        If no stabilising controller with ``||F_L(P, K)|| <= gamma_max`` is found.
    TimeLimitExceeded
        If slycot does not return in ``time_limit_s``.
    """
    result = run_with_time_limit(_bisect, (balance(plant), gamma_max, rel_tol, back_off), time_limit_s,
                                 "H-infinity synthesis (slycot sb10ad)", HANG_HINT)
    if result is None:
        raise SynthesisError(
            f"no stabilising controller reaches ||T_wz|| <= {gamma_max:g}: the weights ask the impossible "
            "(e.g. W_S too large where the plant cannot follow, or W_CS forbidding the needed control effort)"
        )
    norm, requested, (a, b, c, d) = result
    controller = control.ss(a, b, c, d, inputs="e", outputs="v_inv")
    return SynthesisResult(controller, norm, requested)


def optimize_d_scales(build: Callable[[tuple[float, float]], control.StateSpace],
                      initial: tuple[float, float], iterations: int,
                      time_limit_s: float) -> tuple[tuple[float, float], SynthesisResult]:
    """Constant D-scales ``(d_l, d_r)`` that minimise the confirmed gamma (first step of D-K iteration).

    Parameters
    ----------
    build : callable
        ``build((d_l, d_r)) -> control.StateSpace``, the generalised plant with those scales.
    initial : (float, float)
        Starting scales.
    iterations : int
        Nelder-Mead iterations on ``log(d)``.
    """
    cache: dict[tuple[float, float], SynthesisResult] = {}

    def cost(log_d: np.ndarray) -> float:
        key = (float(math.exp(log_d[0])), float(math.exp(log_d[1])))
        try:
            cache[key] = synthesize(build(key), rel_tol=1e-2, back_off=1.0, time_limit_s=time_limit_s)
        except SynthesisError:
            return 1e6
        return cache[key].gamma

    x0 = np.log(np.asarray(initial, dtype=float))
    scipy.optimize.minimize(cost, x0, method="Nelder-Mead",
                            options={"maxiter": iterations, "xatol": 0.02, "fatol": 1e-3, "initial_simplex":
                                     x0 + np.array([[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]])})
    if not cache:
        raise SynthesisError("the D-scale search evaluated no feasible point")
    best = min(cache, key=lambda key: cache[key].gamma)
    return best, cache[best]
