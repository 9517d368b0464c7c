"""The prediction model of the model-based controllers: the sampled LCL filter, the delay and two exosystems.

A controller that predicts the grid current needs the plant and what drives it. Measured at step k: the filter's
states ``x = [i_l, v_c, i_inv]`` (A, V, A) and the PCC voltage; known: the command the bridge applies over the
period, ``v_d`` (V, computed at step k - 1: one sample of computation delay). The grid beyond the PCC is unknown,
so the model ends there: the grid-side inductor sees the PCC voltage, ``L_g di_inv/dt = v_c - v_pcc - R_g i_inv``,
which is eq. (2) of :mod:`inverter_plant.model` exactly, whatever the grid's impedance. The PCC voltage and the
current reference are sinusoids at the nominal grid frequency ``w0`` for the prediction, each the first component
of an exosystem ``dw/dt = [[0, -w0], [w0, 0]] w`` (two states). The filter and the PCC exosystem are sampled
together, exactly (one matrix exponential), so the model holds between the samples too: the PCC voltage is a
sinusoid over the period, not held.

On the states ``z = [i_l, v_c, i_inv, v_d]`` and the exosystem ``w = [w_pcc, w_ref]`` (four states)::

    z[k+1] = A z[k] + b v[k] + P w[k]          (v[k]: the command computed at step k)
    w[k+1] = S w[k]

The regulator equations (Francis) ``Pi S = A Pi + b gamma + P`` and ``c Pi = q`` (``c`` picks ``i_inv``, ``q``
picks ``i_ref``) give the steady state ``z = Pi w`` and command ``v = gamma w`` in which ``i_inv`` equals the
reference; in the error coordinates ``e_z = z - Pi w``, ``e_v = v - gamma w`` the exosystem drops out:
``e_z[k+1] = A e_z[k] + b e_v[k]``. Any stabilising state feedback ``e_v = K e_z`` then makes the error vanish for
sinusoidal references and PCC voltages at ``w0``; :mod:`.deadbeat` and :mod:`.mpc` are two such feedbacks.

The exosystems' states come from samples: ``w_ref`` from the reference's present and previous sample, exactly for a
sinusoid (:attr:`PredictionModel.from_samples`), and ``w_pcc`` from a state estimator on the PCC voltage
(:class:`PccEstimator`), whose bandwidth sets how fast the loop reacts through the PCC voltage: a grid with an
inductance ``L_Th`` makes the PCC voltage depend on the current, so a fast path from ``v_pcc`` to the command closes a
loop through the unknown grid (measured in :mod:`predictive_control` tests: deadbeat gains with the PCC voltage taken
from two samples are unstable from L_Th ~0.5 mH on Table I; with the estimator at 50 Hz they are stable beyond 8 mH).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import scipy.linalg

from inverter_plant import SystemParameters
from inverter_plant.discretize import zoh
from inverter_plant.model import matrices

__all__ = ["PccEstimator", "PredictionModel", "deadbeat_gain", "lq_gain", "prediction_model"]

N_STATES = 4  # i_l, v_c, i_inv, v_d
I_L, I_INV, V_D = 0, 2, 3


@dataclass(frozen=True)
class PredictionModel:
    """The sampled model of the module docstring, SI units.

    Attributes
    ----------
    ts : float
        Control period, s.
    a : ndarray, shape (4, 4)
        ``z[k+1] = a z[k] + b v[k] + p w[k]``.
    b : ndarray, shape (4,)
    p : ndarray, shape (4, 4)
    s : ndarray, shape (4, 4)
        Exosystem transition over one period (two rotations by ``w0 ts``).
    pi : ndarray, shape (4, 4)
        Steady state ``z = pi w`` of the regulator equations.
    gamma : ndarray, shape (4,)
        Steady-state command ``v = gamma w``, V.
    from_samples : ndarray, shape (2, 2)
        ``w = from_samples @ [y[k], y[k-1]]`` for a sinusoid ``y`` at ``w0``.
    """

    ts: float
    a: np.ndarray
    b: np.ndarray
    p: np.ndarray
    s: np.ndarray
    pi: np.ndarray
    gamma: np.ndarray
    from_samples: np.ndarray

    @property
    def rotation(self) -> np.ndarray:
        """One exosystem's transition over a period, shape (2, 2)."""
        return self.s[:2, :2]


def prediction_model(params: SystemParameters) -> PredictionModel:
    """Build the prediction model of ``params``' filter at its control period and nominal frequency.

    Raises
    ------
    ValueError
        If the regulator equations have no unique solution (the plant has a transmission zero at ``w0``).
    """
    a_c, b_c, _, _ = matrices(params, 0.0, 0.0)  # L_Th = 0: the v_th input is the PCC voltage
    w0 = params.omega0
    a_x = np.zeros((5, 5))
    a_x[:3, :3], a_x[:3, 3] = a_c, b_c[:, 1]
    a_x[3:, 3:] = [[0.0, -w0], [w0, 0.0]]
    b_x = np.zeros((5, 1))
    b_x[:3, 0] = b_c[:, 0]
    phi, gam = zoh(a_x, b_x, params.ts)
    a = np.zeros((N_STATES, N_STATES))
    a[:3, :3], a[:3, V_D] = phi[:3, :3], gam[:3, 0]
    b = np.zeros(N_STATES)
    b[V_D] = 1.0
    rotation = phi[3:, 3:]
    p = np.zeros((N_STATES, 4))
    p[:3, :2] = phi[:3, 3:]
    s = scipy.linalg.block_diag(rotation, rotation)
    pi, gamma = _regulator(a, b, p, s)
    inverse = np.linalg.inv(rotation)  # w[k-1] = R^-1 w[k]: its first row gives y[k-1]
    from_samples = np.array([[1.0, 0.0], [-inverse[0, 0] / inverse[0, 1], 1.0 / inverse[0, 1]]])
    return PredictionModel(params.ts, a, b, p, s, pi, gamma, from_samples)


def _regulator(a: np.ndarray, b: np.ndarray, p: np.ndarray, s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Solve ``Pi S = A Pi + b gamma + P``, ``c Pi = q`` for ``(Pi, gamma)`` as one linear system (vec form)."""
    n, m = a.shape[0], s.shape[0]
    c = np.zeros(n)
    c[I_INV] = 1.0
    q = np.zeros(m)
    q[2] = 1.0  # the reference is w_ref's first component
    system = np.zeros((n * m + m, n * m + m))
    system[: n * m, : n * m] = np.kron(s.T, np.eye(n)) - np.kron(np.eye(m), a)
    system[: n * m, n * m :] = -np.kron(np.eye(m), b[:, None])
    system[n * m :, : n * m] = np.kron(np.eye(m), c[None, :])
    rhs = np.concatenate([p.flatten(order="F"), q])
    if np.linalg.cond(system) > 1e12:
        raise ValueError("the regulator equations have no unique solution: the filter blocks w0 (a zero at w0)")
    solution = np.linalg.solve(system, rhs)
    return solution[: n * m].reshape((n, m), order="F"), solution[n * m :]


def deadbeat_gain(model: PredictionModel, pole_radius: float = 0.0) -> np.ndarray:
    """Return ``K`` (shape (4,)) placing every pole of ``A + b K`` at ``pole_radius`` (Ackermann's formula).

    ``pole_radius`` 0 is deadbeat: the error states reach zero in four periods on the model.
    """
    if not 0.0 <= pole_radius < 1.0:
        raise ValueError(f"pole_radius must lie in [0, 1), got {pole_radius!r}")
    a, b = model.a, model.b
    n = a.shape[0]
    controllability = np.column_stack([np.linalg.matrix_power(a, i) @ b for i in range(n)])
    coefficients = np.poly(np.full(n, pole_radius))
    characteristic = sum(coef * np.linalg.matrix_power(a, n - i) for i, coef in enumerate(coefficients))
    gain: np.ndarray = -np.linalg.solve(controllability.T, np.eye(n)[-1]) @ characteristic
    return gain


def lq_gain(model: PredictionModel, q_current: float, r_command: float) -> tuple[np.ndarray, np.ndarray]:
    """Return ``(K, P)``: the LQ state feedback and the Riccati solution of the error system.

    Cost ``sum q_current (i_inv - i_ref)^2 + r_command e_v^2`` (1/A^2, 1/V^2) over the error coordinates.
    """
    c = np.zeros(N_STATES)
    c[I_INV] = 1.0
    q = q_current * np.outer(c, c)
    riccati = scipy.linalg.solve_discrete_are(model.a, model.b[:, None], q, np.array([[r_command]]))
    b = model.b
    gain: np.ndarray = -(b @ riccati @ model.a) / (r_command + b @ riccati @ b)
    return gain, riccati


class PccEstimator:
    """Current estimator of the PCC exosystem ``w_pcc`` from the PCC voltage samples, double pole at ``bandwidth``.

    ``w_post = w_prior + L (v_pcc - w_prior[0])`` at the step, ``w_prior <- R w_post`` for the next; the poles of the
    prior's recursion, ``R - R L [1, 0]``, both lie at ``exp(-2 pi bandwidth ts)``.

    Parameters
    ----------
    rotation : ndarray, shape (2, 2)
    bandwidth_hz : float
        > 0.
    ts : float
        s.
    """

    def __init__(self, rotation: np.ndarray, bandwidth_hz: float, ts: float) -> None:
        if not (math.isfinite(bandwidth_hz) and bandwidth_hz > 0.0):
            raise ValueError(f"the PCC estimator's bandwidth must be > 0 Hz, got {bandwidth_hz!r}")
        radius = math.exp(-2.0 * math.pi * bandwidth_hz * ts)
        # Ackermann on the dual pair (R^T, [1, 0]^T): R - L_p [1, 0] with the double pole at radius
        r_t = rotation.T
        e1 = np.array([1.0, 0.0])
        controllability = np.column_stack([e1, r_t @ e1])
        characteristic = r_t @ r_t - 2.0 * radius * r_t + radius**2 * np.eye(2)
        predictor_gain = np.linalg.solve(controllability.T, np.eye(2)[-1]) @ characteristic
        self.rotation = rotation
        self.gain = np.linalg.solve(rotation, predictor_gain)  # the current-estimator gain L = R^-1 L_p
        self.prior = np.zeros(2)

    def posterior(self, v_pcc: float) -> np.ndarray:
        """Return ``w_post`` for this step's PCC voltage (V), shape (2,); changes nothing."""
        posterior: np.ndarray = self.prior + self.gain * (v_pcc - self.prior[0])
        return posterior

    def commit(self, posterior: np.ndarray) -> None:
        """Advance to the next step from this step's ``posterior``."""
        self.prior = self.rotation @ posterior

    def reset(self) -> None:
        """Forget the estimate."""
        self.prior = np.zeros(2)
