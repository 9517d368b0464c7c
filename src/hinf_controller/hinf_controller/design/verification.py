"""Verification of the discrete controller on the sampled-data loop and of the continuous one on the box.

The sampled loop is :func:`inverter_plant.sampled_loop.closed_loop`: per sample k, ``e[k] = i_ref[k] - i_inv[k]``,
the controller computes ``v_inv`` from ``e[k]`` and the bridge applies it during sample k+1 (``z^-1``) through a
zero-order hold, on the plant :func:`inverter_plant.state_space` discretised exactly (ZOH) at the control period.
The box-wide checks (edge theorem, mixed mu) take the continuous controller with a Pade model of the delay.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import control
import numpy as np
import scipy.linalg

from inverter_plant import SystemParameters, state_space
from inverter_plant.sampled_loop import closed_loop, pole_radius

from .generalized_plant import filter_side, pade_delay
from .uncertainty import GridBox, lft_m


@dataclass(frozen=True)
class Tracking:
    """Closed-loop responses at one grid impedance: ``I_inv = G I_ref - Y V_th``."""

    l_th: float
    r_th: float
    g_mag: float
    g_deg: float
    y_mag: dict[int, float]
    pole_radius: float


def tracking(params: SystemParameters, controller: control.StateSpace, l_th: float, r_th: float,
             harmonics: tuple[int, ...] = (1, 3, 5, 7)) -> Tracking:
    """G(j w0) magnitude and angle (deg) and |Y(j h w0)| at the given Thevenin impedance (H, Ohm)."""
    loop = closed_loop(params, controller, l_th, r_th)
    ts = params.ts
    w0 = params.omega0
    g = complex(loop(np.exp(1j * w0 * ts))[0, 0])
    y_mag = {h: float(abs(loop(np.exp(1j * h * w0 * ts))[0, 1])) for h in harmonics}
    radius = float(np.max(np.abs(loop.poles())))
    return Tracking(l_th, r_th, abs(g), math.degrees(np.angle(g)), y_mag, radius)


def radius_map(params: SystemParameters, controller: control.StateSpace, box: GridBox,
               points: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Map the pole radius of the sampled loop on a ``points x points`` grid of the Delta box.

    Returns ``(d_l, d_r, radius)`` with ``radius[i, j]`` at ``d_l[i]``, ``d_r[j]``.
    """
    d = np.linspace(-1.0, 1.0, points)
    radius = np.array([[pole_radius(params, controller, box.l_th(dl), box.r_th(dr)) for dr in d] for dl in d])
    return d, d, radius


@dataclass(frozen=True)
class EdgeResult:
    """Guardian-map test of one edge of the box (continuous loop with a Pade model of the delay)."""

    name: str
    stable: bool
    crossings: list[float]


def _continuous_loop(params: SystemParameters, controller: control.StateSpace, delay: control.StateSpace,
                     l_th: float, r_th: float) -> np.ndarray:
    """State matrix of the continuous loop ``C(s)`` -> Pade delay -> LCL at ``l_th`` (H), ``r_th`` (Ohm)."""
    plant = state_space(params, l_th, r_th)
    forward = control.series(controller, delay, plant[0, 0])
    closed = control.feedback(forward, 1.0, sign=-1)
    return np.asarray(closed.A)


def edge_theorem(params: SystemParameters, controller: control.StateSpace, box: GridBox, delay_s: float,
                 pade_order: int) -> list[EdgeResult]:
    """Robust Hurwitz stability of the whole box from its four edges.

    The closed-loop characteristic polynomial is affine in (L_T, R_T), so the family over the box is a polytope
    of polynomials; by the Edge Theorem it is stable iff its exposed edges are (Bartlett, Hollot, Huang 1988).
    Along an edge the state matrix is affine in one parameter (``1/L_T`` at fixed ``R_T``, or ``R_T`` at fixed
    ``L_T``), ``A(lam) = A_a + lam (A_b - A_a)``, and an eigenvalue can only reach the imaginary axis where
    ``det(A(lam) (+) A(lam)) = 0`` (Kronecker sum, a guardian map): the real generalised eigenvalues ``lam`` of
    the pencil ``(A_a (+) A_a, -(F (+) F))`` in [0, 1] are the only candidates. No candidate and a Hurwitz
    ``A_a`` prove the edge.
    """
    delay = pade_delay(delay_s, pade_order)
    corners = {(i, j): (box.l_th(i), box.r_th(j)) for i in (-1, 1) for j in (-1, 1)}
    edges = {"L_T at R_T min": ((-1, -1), (1, -1)), "L_T at R_T max": ((-1, 1), (1, 1)),
             "R_T at L_T min": ((-1, -1), (-1, 1)), "R_T at L_T max": ((1, -1), (1, 1))}
    results = []
    for name, (start, end) in edges.items():
        a_a = _continuous_loop(params, controller, delay, *corners[start])
        a_b = _continuous_loop(params, controller, delay, *corners[end])
        f = a_b - a_a
        eye = np.eye(a_a.shape[0])
        kron_a = np.kron(a_a, eye) + np.kron(eye, a_a)
        kron_f = np.kron(f, eye) + np.kron(eye, f)
        lam = scipy.linalg.eigvals(kron_a, -kron_f)
        lam = lam[np.isfinite(lam)]
        candidates = sorted(float(x.real) for x in lam
                            if abs(x.imag) <= 1e-8 * max(1.0, abs(x)) and -1e-9 <= x.real <= 1.0 + 1e-9)
        crossings = [x for x in candidates
                     if np.max(np.linalg.eigvals(a_a + x * f).real) > -1e-6 * np.max(np.abs(np.linalg.eigvals(a_a)))]
        start_stable = bool(np.max(np.linalg.eigvals(a_a).real) < 0.0)
        results.append(EdgeResult(name, start_stable and not crossings, crossings))
    return results


def _delta_loop(params: SystemParameters, controller: control.StateSpace, delay: control.StateSpace,
                box: GridBox) -> control.StateSpace:
    """Continuous closed loop seen by Delta: ``w_l, w_r -> z_l, z_r`` (i_ref = v_th = 0)."""
    m = control.ss(lft_m(box), inputs=["w_l", "w_r", "u_t"], outputs=["z_l", "z_r", "i_inv"])
    blocks = [m, filter_side(params), control.ss(controller, inputs="e", outputs="v_inv"), delay,
              control.summing_junction(inputs=["v_c"], output="u_t"),
              control.summing_junction(inputs=["-i_inv"], output="e")]
    return control.interconnect(blocks, inplist=["w_l", "w_r"], outlist=["z_l", "z_r"])


def _mu_peak(loop: control.StateSpace, omegas: np.ndarray) -> float:
    from slycot import ab13md

    response = loop.frequency_response(omegas).complex
    # Called without the warm-start input x: fed back in, ab13md has been seen to hang for > 10 min.
    return float(max(ab13md(response[:, :, k], np.array([1, 1]), np.array([1, 1]))[0] for k in range(len(omegas))))


def mu_upper_bound(params: SystemParameters, controller: control.StateSpace, box: GridBox, delay_s: float,
                   pade_order: int, omegas: np.ndarray, time_limit_s: float) -> float:
    """Peak over ``omegas`` (rad/s) of slycot ``ab13md``'s mixed-mu upper bound, two real scalar blocks.

    For the continuous loop (controller, Pade delay, LCL) seen by ``Delta = diag(d_L, d_R)``; < 1 at every
    frequency means no real ``|d| <= 1`` destabilises it (between frequency points the edge test covers it).
    """
    from .timelimit import run_with_time_limit

    loop = _delta_loop(params, controller, pade_delay(delay_s, pade_order), box)
    return float(run_with_time_limit(_mu_peak, (loop, omegas), time_limit_s, "mixed-mu bound (slycot ab13md)"))
