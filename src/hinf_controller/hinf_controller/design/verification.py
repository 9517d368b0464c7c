"""Verification of the discrete controller on the sampled-data loop: bridge ZOH and one-sample computation delay.

Loop per sample k: ``e[k] = i_ref[k] - i_inv[k]``, the controller computes ``v_inv`` from ``e[k]`` and the bridge
applies it during sample k+1 (``z^-1``) through a zero-order hold. The plant is ``inverter_plant.state_space``
discretised exactly (ZOH) at the same period.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import control
import numpy as np
import scipy.linalg

from inverter_plant import SystemParameters, state_space

from .generalized_plant import pade_delay
from .uncertainty import GridBox


def discrete_plant(params: SystemParameters, l_th: float, r_th: float, ts: float) -> control.StateSpace:
    """ZOH discretisation at ``ts`` (s), inputs ``v_br, v_th`` (V), output ``i_inv`` (A)."""
    plant = state_space(params, l_th, r_th)[0, :]
    discrete = control.c2d(plant, ts, method="zoh")
    return control.ss(discrete.A, discrete.B, discrete.C, discrete.D, ts, inputs=["v_br", "v_th"],
                      outputs="i_inv")


def closed_loop(params: SystemParameters, controller: control.StateSpace, l_th: float,
                r_th: float) -> control.StateSpace:
    """Discrete closed loop, inputs ``i_ref, v_th``, outputs ``i_inv, v_inv``."""
    ts = controller.dt
    blocks = [
        discrete_plant(params, l_th, r_th, ts),
        control.ss(controller.A, controller.B, controller.C, controller.D, ts, inputs="e", outputs="v_inv"),
        control.ss([[0.0]], [[1.0]], [[1.0]], [[0.0]], ts, inputs="v_inv", outputs="v_br"),  # computation delay
        control.summing_junction(inputs=["i_ref", "-i_inv"], output="e", dt=ts),
    ]
    return control.interconnect(blocks, inplist=["i_ref", "v_th"], outlist=["i_inv", "v_inv"],
                                inputs=["i_ref", "v_th"], outputs=["i_inv", "v_inv"], dt=ts)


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
    ts = controller.dt
    w0 = params.omega0
    g = complex(loop(np.exp(1j * w0 * ts))[0, 0])
    y_mag = {h: float(abs(loop(np.exp(1j * h * w0 * ts))[0, 1])) for h in harmonics}
    radius = float(np.max(np.abs(loop.poles())))
    return Tracking(l_th, r_th, abs(g), math.degrees(np.angle(g)), y_mag, radius)


def _zoh_matrices(params: SystemParameters, l_t: float, r_t: float, ts: float) -> tuple[np.ndarray, np.ndarray]:
    """ZOH ``(Phi, Gamma)`` of the v_br -> state part of eqs. (1)-(3) for series ``L_T``, ``R_T``."""
    a = np.array([[-params.r_f / params.l_f, -1.0 / params.l_f, 0.0],
                  [1.0 / params.c_f, 0.0, -1.0 / params.c_f],
                  [0.0, 1.0 / l_t, -r_t / l_t]])
    block = np.zeros((4, 4))
    block[:3, :3] = a * ts
    block[0, 3] = ts / params.l_f
    e = scipy.linalg.expm(block)
    return e[:3, :3], e[:3, 3:]


def pole_radius(params: SystemParameters, controller: control.StateSpace, l_t: float, r_t: float) -> float:
    """Largest closed-loop pole modulus of the sampled-data loop for series ``L_T`` (H), ``R_T`` (Ohm).

    States ``[x_plant (i_l, v_c, i_inv), v_br, x_controller]``; ``v_br[k+1] = v_inv[k]``.
    """
    phi, gam = _zoh_matrices(params, l_t, r_t, controller.dt)
    ak, bk, ck, dk = controller.A, controller.B, controller.C, controller.D
    n = ak.shape[0]
    c_p = np.array([[0.0, 0.0, 1.0]])
    a_cl = np.zeros((4 + n, 4 + n))
    a_cl[:3, :3], a_cl[:3, 3:4] = phi, gam
    a_cl[3:4, :3], a_cl[3:4, 4:] = -dk @ c_p, ck
    a_cl[4:, :3], a_cl[4:, 4:] = -bk @ c_p, ak
    return float(np.max(np.abs(np.linalg.eigvals(a_cl))))


def radius_map(params: SystemParameters, controller: control.StateSpace, box: GridBox,
               points: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(d_l, d_r, radius)``: pole radius on a ``points x points`` grid of the Delta box; radius[i, j] at
    ``d_l[i]``, ``d_r[j]``."""
    d = np.linspace(-1.0, 1.0, points)
    radius = np.array([[pole_radius(params, controller, box.l_t(dl), box.r_t(dr)) for dr in d] for dl in d])
    return d, d, radius


@dataclass(frozen=True)
class EdgeResult:
    """Guardian-map test of one edge of the box (continuous loop with a Pade model of the delay)."""

    name: str
    stable: bool
    crossings: list[float]


def _continuous_loop(params: SystemParameters, controller: control.StateSpace, delay: control.StateSpace,
                     l_t: float, r_t: float) -> np.ndarray:
    """State matrix of the continuous loop ``C(s)`` -> Pade delay -> LCL with series ``L_T``, ``R_T``."""
    plant = state_space(params, l_t - params.l_g, r_t - params.r_g)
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
    corners = {(i, j): (box.l_t(i), box.r_t(j)) for i in (-1, 1) for j in (-1, 1)}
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
    from .generalized_plant import filter_side
    from .uncertainty import lft_m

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
