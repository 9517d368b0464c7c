"""The sampled-data current loop of a digital controller on this plant.

The discrete plant, the closed loop, input sensitivity, margins.

:func:`discrete_plant` is the one discrete plant of the code base: :func:`inverter_plant.model.state_space`
discretised exactly with a zero-order hold on ``v_inv`` at the control period, optionally with the one-sample
computation delay of a digital controller (the command computed from the samples of step k is applied from step
k + 1, exactly as :mod:`inverter_plant.closed_loop` and the lockstep graph do). :func:`closed_loop` closes that
delayed plant with any discrete LTI controller (python-control ``StateSpace``, one output ``v_inv``) whose inputs are
named from :data:`LOOP_SIGNALS`; the H-infinity verification, the PR loop analysis, the margin sweep and the
observer design's tuning all take their loop from here. Its matrices come from :mod:`inverter_plant.discretize`
(no python-control), for code that needs only them.

Loop-at-the-input quantities are those of the loop broken at the bridge command: ``L_i(z) = -K_y(z) G_y(z)`` with
``K_y`` the controller from the measurements and ``G_y`` the delayed plant (``z^-1`` included) from ``v_inv`` to
them; the input sensitivity ``S_i = 1 / (1 + L_i)`` and its peak is the inverse of the modulus margin.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import control
import numpy as np

from .discretize import discrete_matrices
from .model import INPUTS, OUTPUTS
from .parameters import SystemParameters

__all__ = [
    "LOOP_INPUTS",
    "LOOP_OUTPUTS",
    "LOOP_SIGNALS",
    "LoopPoint",
    "analyse_loop",
    "closed_loop",
    "discrete_plant",
    "frequency_grid",
    "input_sensitivity",
    "pole_radius",
]

#: Controller inputs a loop can feed: the reference, the error and the measured plant outputs.
LOOP_SIGNALS = ("i_ref", "e", *OUTPUTS)
#: Inputs and outputs of :func:`closed_loop`.
LOOP_INPUTS = ("i_ref", "v_th")
LOOP_OUTPUTS = ("i_inv", "v_inv", "e")
#: Points of the S_i / margin grid: log-spaced from 1 Hz to just below Nyquist, plus a dense band around each
#: harmonic up to the 7th, where resonant controllers put narrow S_i peaks that a log grid steps over.
_N_FREQ = 1500
_HARMONIC_BAND = (0.8, 1.2, 161)  # from 0.8 h f0 to 1.2 h f0, 161 points (0.25 % of h f0 apart)


def frequency_grid(params: SystemParameters) -> np.ndarray:
    """Return the frequency grid (Hz, sorted) on which S_i peaks and margins are evaluated."""
    low, high, count = _HARMONIC_BAND
    # Bands around harmonics 1..7; the log grid stops at 0.4999 / ts, just below Nyquist.
    bands = [np.linspace(low * h * params.f0, high * h * params.f0, count) for h in range(1, 8)]
    return np.unique(np.concatenate([np.logspace(0.0, math.log10(0.4999 / params.ts), _N_FREQ), *bands]))


def discrete_plant(params: SystemParameters, l_th: float = 0.0, r_th: float = 0.0, *,
                   outputs: Sequence[str] = OUTPUTS, delay: bool = False) -> control.StateSpace:
    """Return the plant a digital controller sees: eqs. (1)-(3) sampled exactly with a zero-order hold at ``params.ts``.

    Parameters
    ----------
    params : SystemParameters
    l_th : float
        Thevenin inductance, H.
    r_th : float
        Thevenin resistance, Ohm.
    outputs : sequence of str
        The samples to output, any of ``i_inv, v_pcc, i_l, v_c`` (A, V, A, V) in any order; all four by default.
    delay : bool
        With the one-sample computation delay: ``v_inv`` is then the command computed at step k, which an extra
        state ``v_applied`` (V) holds over the next period, ``v_applied[k+1] = v_inv[k]``. Without it ``v_inv`` is
        the bridge voltage over the period itself.

    Returns
    -------
    control.StateSpace
        Discrete with ``dt = params.ts``. States ``i_l, v_c, i_inv`` (A, V, A), then ``v_applied`` with the delay;
        inputs ``v_inv, v_th`` (V); the outputs sampled at the start of each period. The grid emf ``v_th`` is
        held over the period too (an approximation: the simulator takes it linear in time) and is not delayed; it
        reaches ``v_pcc`` directly.
    """
    a, b, c, d, states = discrete_matrices(params, l_th, r_th, outputs=outputs, delay=delay)
    return control.ss(a, b, c, d, params.ts, states=states, inputs=list(INPUTS), outputs=list(outputs))


def _controller_inputs(plant: control.StateSpace, names: Sequence[str]) -> tuple[np.ndarray, np.ndarray]:
    """``(C_u, D_u)``: the named controller inputs ``u = C_u x + D_u [i_ref, v_th]`` on the states of ``plant``."""
    index = {name: k for k, name in enumerate(plant.output_labels)}
    c_u, d_u = np.zeros((len(names), plant.nstates)), np.zeros((len(names), 2))
    for row, name in enumerate(names):
        if name not in LOOP_SIGNALS:
            raise ValueError(f"controller input {name!r} is not one of {LOOP_SIGNALS}")
        if name == "i_ref":
            d_u[row, 0] = 1.0
        elif name == "e":
            c_u[row], d_u[row] = -plant.C[index["i_inv"]], (1.0, -plant.D[index["i_inv"], 1])
        else:
            c_u[row], d_u[row, 1] = plant.C[index[name]], plant.D[index[name], 1]
    return c_u, d_u


def _check_controller(params: SystemParameters, controller: control.StateSpace) -> None:
    if controller.noutputs != 1 or controller.dt != params.ts:
        raise ValueError(f"the controller must be discrete at ts = {params.ts} s with one output v_inv; got "
                         f"{controller.noutputs} outputs at dt = {controller.dt}")


def closed_loop(params: SystemParameters, controller: control.StateSpace, l_th: float = 0.0,
                r_th: float = 0.0) -> control.StateSpace:
    """Close the sampled loop: :func:`discrete_plant` with the computation delay and a discrete controller.

    Parameters
    ----------
    params : SystemParameters
    controller : control.StateSpace
        Discrete at ``params.ts``; inputs named from :data:`LOOP_SIGNALS`, one output, the command ``v_inv`` (V).
    l_th : float
        Thevenin inductance, H.
    r_th : float
        Thevenin resistance, Ohm.

    Returns
    -------
    control.StateSpace
        Inputs ``i_ref`` (A) and ``v_th`` (V); outputs ``i_inv`` (A), ``v_inv`` (V, the command computed at the
        step) and ``e = i_ref - i_inv`` (A). States: the delayed plant's ``i_l, v_c, i_inv, v_applied``, then the
        controller's.
    """
    _check_controller(params, controller)
    plant = discrete_plant(params, l_th, r_th, delay=True)
    c_u, d_u = _controller_inputs(plant, tuple(controller.input_labels))
    ak, bk, ck, dk = (np.asarray(m, dtype=float) for m in (controller.A, controller.B, controller.C, controller.D))
    n_p, n_k = plant.nstates, ak.shape[0]
    # the command computed at the step: v_inv = v_x [x, x_k] + v_w [i_ref, v_th]
    v_x, v_w = np.hstack([dk @ c_u, ck]), dk @ d_u
    b_v = np.vstack([plant.B[:, :1], np.zeros((n_k, 1))])  # v_inv enters the plant's v_applied row only
    a = np.block([[plant.A, np.zeros((n_p, n_k))], [bk @ c_u, ak]]) + b_v @ v_x
    b = np.vstack([np.column_stack([np.zeros(n_p), plant.B[:, 1]]), bk @ d_u]) + b_v @ v_w
    i_inv = list(plant.output_labels).index("i_inv")
    c_i, d_i = np.concatenate([plant.C[i_inv], np.zeros(n_k)]), np.array([0.0, plant.D[i_inv, 1]])
    c = np.vstack([c_i, v_x, -c_i])
    d = np.vstack([d_i, v_w, np.array([1.0, 0.0]) - d_i])
    states = [*plant.state_labels, *(f"controller.{name}" for name in controller.state_labels)]
    return control.ss(a, b, c, d, params.ts, states=states, inputs=list(LOOP_INPUTS), outputs=list(LOOP_OUTPUTS))


def pole_radius(params: SystemParameters, controller: control.StateSpace, l_th: float, r_th: float) -> float:
    """Largest closed-loop pole modulus of :func:`closed_loop` at ``l_th`` (H), ``r_th`` (Ohm); < 1 is stable."""
    return float(np.max(np.abs(np.linalg.eigvals(closed_loop(params, controller, l_th, r_th).A))))


def _frequency_response(a: np.ndarray, b: np.ndarray, c: np.ndarray, d: np.ndarray, z: np.ndarray) -> np.ndarray:
    """``C (zI - A)^-1 B + D`` at every ``z``, shape (len(z), p, m), by one eigendecomposition.

    A defective ``A`` (nearly dependent eigenvectors: a chain of delays is a Jordan block at 0) is solved at every
    ``z`` instead, where the modal sum would be wrong.
    """
    lam, v = np.linalg.eig(a)
    if np.linalg.cond(v) > 1e8:
        n = a.shape[0]
        x = np.linalg.solve(z[:, None, None] * np.eye(n)[None] - a[None], np.broadcast_to(b, (z.size, *b.shape)))
        response: np.ndarray = np.einsum("pi,fim->fpm", c, x) + d[None]
        return response
    vb, cv = np.linalg.solve(v, b), c @ v
    response = np.einsum("pi,fi,im->fpm", cv, 1.0 / (z[:, None] - lam[None, :]), vb) + d[None]
    return response


def input_sensitivity(params: SystemParameters, controller: control.StateSpace, l_th: float, r_th: float,
                      f_hz: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """``(f_hz, S_i)``: input sensitivity of the sampled loop on a frequency grid (Hz, up to Nyquist).

    Parameters
    ----------
    params : SystemParameters
    controller : control.StateSpace
        As for :func:`closed_loop`.
    l_th, r_th : float
        H, Ohm.
    f_hz : ndarray, shape (n,), optional
        Frequencies in Hz; :func:`frequency_grid` by default.

    Returns
    -------
    f_hz : ndarray, shape (n,)
    s_i : ndarray of complex, shape (n,)
        ``1 / (1 + L_i)`` at ``z = exp(j 2 pi f ts)``.
    """
    _check_controller(params, controller)
    if f_hz is None:
        f_hz = frequency_grid(params)
    plant = discrete_plant(params, l_th, r_th, delay=True)
    names = tuple(controller.input_labels)
    c_u, _ = _controller_inputs(plant, names)
    z = np.exp(2j * math.pi * f_hz * params.ts)
    k_resp = _frequency_response(np.asarray(controller.A), np.asarray(controller.B), np.asarray(controller.C),
                                 np.asarray(controller.D), z)[:, 0, :]
    g_resp = _frequency_response(plant.A, plant.B[:, :1], c_u, np.zeros((len(names), 1)), z)[:, :, 0]
    loop = -(k_resp * g_resp).sum(axis=1)
    return f_hz, 1.0 / (1.0 + loop)


@dataclass(frozen=True)
class LoopPoint:
    """The loop at one grid impedance.

    Attributes
    ----------
    l_th, r_th : float
        H, Ohm.
    stable : bool
        All closed-loop poles strictly inside the unit circle.
    pole_radius : float
        Largest closed-loop pole modulus.
    si_peak : float
        Peak |S_i| (inf when unstable); 1 / modulus margin.
    si_peak_hz : float
    gm_db, pm_deg : float
        Gain and phase margin of ``L_i`` on the S_i grid: the smallest ``|20 log10 |L_i||`` at a -180 deg crossing
        (a gain change either way, as for the conditionally stable loops that resonators make) and the smallest
        phase margin at a 0 dB crossing; inf if there is none.
    slowest_damping : float
        Damping ratio of the least damped closed-loop mode that is not a controller resonator pole: closed-loop
        poles within ``RESONATOR_NEIGHBOURHOOD`` (relative, in the s-plane) of a controller pole damped less than
        ``RESONATOR_DAMPING`` are the resonators' own and are left out.
    """

    l_th: float
    r_th: float
    stable: bool
    pole_radius: float
    si_peak: float
    si_peak_hz: float
    gm_db: float
    pm_deg: float
    slowest_damping: float


RESONATOR_DAMPING = 0.05
RESONATOR_NEIGHBOURHOOD = 0.03


def _margins(f_hz: np.ndarray, s_i: np.ndarray) -> tuple[float, float]:
    loop = 1.0 / s_i - 1.0
    mag, phase = np.abs(loop), np.angle(loop)
    gm, pm = math.inf, math.inf
    for k in range(len(f_hz) - 1):
        # phase crossing of -180 deg: the imaginary part changes sign with a negative real part
        if np.sign(loop[k].imag) != np.sign(loop[k + 1].imag) and loop[k].real < 0.0:
            gm = min(gm, abs(20.0 * math.log10(max(abs(loop[k].real), 1e-300))))
        if (mag[k] - 1.0) * (mag[k + 1] - 1.0) <= 0.0 and mag[k] != mag[k + 1]:
            pm = min(pm, math.degrees(math.pi - abs(phase[k])))
    return gm, pm


def _mode_damping(poles: np.ndarray, ts: float) -> np.ndarray:
    s = np.log(poles.astype(complex)) / ts
    damping: np.ndarray = -s.real / np.maximum(np.abs(s), 1e-12)
    return damping


def analyse_loop(params: SystemParameters, controller: control.StateSpace, l_th: float, r_th: float) -> LoopPoint:
    """Stability, peak |S_i|, margins and slowest loop-mode damping at one grid impedance."""
    poles = np.linalg.eigvals(closed_loop(params, controller, l_th, r_th).A)
    radius = float(np.max(np.abs(poles)))
    stable = radius < 1.0
    own = np.linalg.eigvals(np.asarray(controller.A)) if controller.nstates else np.array([], dtype=complex)
    own = own[np.abs(own) > 0.0]
    s_own = np.log(own.astype(complex)) / params.ts
    resonators = s_own[(_mode_damping(own, params.ts) < RESONATOR_DAMPING) & (np.abs(s_own.imag) > 0.0)]
    s_poles = np.log(poles[np.abs(poles) > 0.0].astype(complex)) / params.ts
    keep = [s for s in s_poles
            if not (resonators.size and np.min(np.abs(resonators - s) / np.abs(resonators)) < RESONATOR_NEIGHBOURHOOD)]
    damping = float(np.min([-s.real / max(abs(s), 1e-12) for s in keep])) if keep else math.inf
    if not stable:
        return LoopPoint(l_th, r_th, False, radius, math.inf, math.nan, -math.inf, -math.inf, damping)
    f_hz, s_i = input_sensitivity(params, controller, l_th, r_th)
    peak = int(np.argmax(np.abs(s_i)))
    gm, pm = _margins(f_hz, s_i)
    return LoopPoint(l_th, r_th, True, radius, float(np.abs(s_i[peak])), float(f_hz[peak]), gm, pm, damping)
