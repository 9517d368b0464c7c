"""The sampled-data current loop of a digital controller on this plant: stability, input sensitivity, margins.

The plant is :func:`inverter_plant.model.state_space` discretised exactly with a zero-order hold on ``v_inv`` at the
control period; the controller is any discrete LTI system (python-control ``StateSpace``, one output ``v_inv``)
whose inputs are named from :data:`LOOP_SIGNALS`. The command computed from the samples of step k is applied from
step k + 1 (one sample of computation delay), exactly as :mod:`inverter_plant.closed_loop` and the lockstep graph do.

Loop-at-the-input quantities are those of the loop broken at the bridge command: ``L_i(z) = -z^-1 K_y(z) G_y(z)``
with ``K_y`` the controller from the measurements and ``G_y`` the plant from ``v_inv`` to them; the input
sensitivity ``S_i = 1 / (1 + L_i)`` and its peak is the inverse of the modulus margin.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import control
import numpy as np
import scipy.linalg

from .model import OUTPUTS, state_space
from .parameters import SystemParameters

__all__ = [
    "LOOP_SIGNALS",
    "LoopPoint",
    "analyse_loop",
    "closed_loop_matrix",
    "discrete_plant",
    "frequency_grid",
    "input_sensitivity",
    "zoh",
]

#: Controller inputs a loop can feed: the reference, the error and the measured plant outputs.
LOOP_SIGNALS = ("i_ref", "e", "i_inv", "v_pcc", "i_l", "v_c")
#: Points of the S_i / margin grid: log-spaced from 1 Hz to just below Nyquist, plus a dense band around each
#: harmonic up to the 7th, where resonant controllers put narrow S_i peaks that a log grid steps over.
_N_FREQ = 1500
_HARMONIC_BAND = (0.8, 1.2, 161)  # from 0.8 h f0 to 1.2 h f0, 161 points (0.25 % of h f0 apart)


def frequency_grid(params: SystemParameters) -> np.ndarray:
    """The frequency grid (Hz, sorted) on which S_i peaks and margins are evaluated."""
    low, high, count = _HARMONIC_BAND
    bands = [np.linspace(low * h * params.f0, high * h * params.f0, count) for h in range(1, 8)]
    return np.unique(np.concatenate([np.logspace(0.0, math.log10(0.4999 / params.ts), _N_FREQ), *bands]))


def zoh(a: np.ndarray, b: np.ndarray, ts: float) -> tuple[np.ndarray, np.ndarray]:
    """Exact zero-order-hold ``(Phi, Gamma)`` of ``dx/dt = A x + B u`` over ``ts`` (one matrix exponential)."""
    n, m = b.shape
    block = np.zeros((n + m, n + m))
    block[:n, :n], block[:n, n:] = a * ts, b * ts
    expm = scipy.linalg.expm(block)
    return expm[:n, :n], expm[:n, n:]


def discrete_plant(params: SystemParameters, l_th: float = 0.0, r_th: float = 0.0) -> control.StateSpace:
    """Exact ZOH discretisation at ``params.ts`` of eqs. (1)-(3), inputs ``v_inv, v_th``.

    Both inputs are held over the period (for ``v_th`` an approximation: the simulator takes it linear in time);
    outputs ``i_inv, v_pcc, i_l, v_c`` sampled at the period's start.
    """
    continuous = state_space(params, l_th, r_th)
    phi, gamma = zoh(continuous.A, continuous.B, params.ts)
    return control.ss(phi, gamma, continuous.C, continuous.D, params.ts,
                      inputs=list(continuous.input_labels), outputs=list(OUTPUTS))


def _measurement_rows(plant: control.StateSpace, names: tuple[str, ...]) -> tuple[np.ndarray, np.ndarray]:
    """``(C_u, r_u)``: controller input u = C_u x + r_u i_ref for the named inputs (v_th = 0)."""
    rows, ref = [], []
    index = {name: i for i, name in enumerate(OUTPUTS)}
    for name in names:
        if name not in LOOP_SIGNALS:
            raise ValueError(f"controller input {name!r} is not one of {LOOP_SIGNALS}")
        if name == "i_ref":
            rows.append(np.zeros(plant.nstates))
            ref.append(1.0)
        elif name == "e":
            rows.append(-plant.C[index["i_inv"]])
            ref.append(1.0)
        else:
            rows.append(plant.C[index[name]])
            ref.append(0.0)
    return np.array(rows), np.array(ref)


def closed_loop_matrix(params: SystemParameters, controller: control.StateSpace, l_th: float,
                       r_th: float) -> tuple[np.ndarray, np.ndarray]:
    """State matrix and reference column of the sampled closed loop.

    States ``[x_plant (i_l, v_c, i_inv), v_applied, x_controller]``; ``v_applied[k+1] = v_inv[k]``.

    Returns
    -------
    a_cl : ndarray, shape (4 + n, 4 + n)
    b_ref : ndarray, shape (4 + n,)
        Input column of ``i_ref``.
    """
    plant = discrete_plant(params, l_th, r_th)
    names = tuple(controller.input_labels)
    c_u, r_u = _measurement_rows(plant, names)
    ak, bk, ck, dk = (np.asarray(m, dtype=float) for m in (controller.A, controller.B, controller.C, controller.D))
    n = ak.shape[0]
    a_cl = np.zeros((4 + n, 4 + n))
    a_cl[:3, :3], a_cl[:3, 3] = plant.A, plant.B[:, 0]
    a_cl[3, :3], a_cl[3, 4:] = dk[0] @ c_u, ck[0]
    a_cl[4:, :3], a_cl[4:, 4:] = bk @ c_u, ak
    b_ref = np.concatenate([np.zeros(3), [dk[0] @ r_u], bk @ r_u])
    return a_cl, b_ref


def _frequency_response(a: np.ndarray, b: np.ndarray, c: np.ndarray, d: np.ndarray, z: np.ndarray) -> np.ndarray:
    """``C (zI - A)^-1 B + D`` at every ``z``, shape (len(z), p, m), by one eigendecomposition."""
    lam, v = np.linalg.eig(a)
    vb, cv = np.linalg.solve(v, b), c @ v
    return np.einsum("pi,fi,im->fpm", cv, 1.0 / (z[:, None] - lam[None, :]), vb) + d[None]


def input_sensitivity(params: SystemParameters, controller: control.StateSpace, l_th: float, r_th: float,
                      f_hz: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """``(f_hz, S_i)``: input sensitivity of the sampled loop on a frequency grid (Hz, up to Nyquist)."""
    if f_hz is None:
        f_hz = frequency_grid(params)
    plant = discrete_plant(params, l_th, r_th)
    names = tuple(controller.input_labels)
    c_u, _ = _measurement_rows(plant, names)
    z = np.exp(2j * math.pi * f_hz * params.ts)
    k_resp = _frequency_response(np.asarray(controller.A), np.asarray(controller.B), np.asarray(controller.C),
                                 np.asarray(controller.D), z)[:, 0, :]
    g_resp = _frequency_response(plant.A, plant.B[:, :1], c_u, np.zeros((len(names), 1)), z)[:, :, 0]
    loop = -(k_resp * g_resp).sum(axis=1) / z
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
    return -s.real / np.maximum(np.abs(s), 1e-12)


def analyse_loop(params: SystemParameters, controller: control.StateSpace, l_th: float, r_th: float) -> LoopPoint:
    """Stability, peak |S_i|, margins and slowest loop-mode damping at one grid impedance."""
    a_cl, _ = closed_loop_matrix(params, controller, l_th, r_th)
    poles = np.linalg.eigvals(a_cl)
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
