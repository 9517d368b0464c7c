"""The discrete plant as matrices: eqs. (1)-(3) sampled exactly with a zero-order hold, numpy and scipy only.

:func:`inverter_plant.sampled_loop.discrete_plant` wraps these matrices in a python-control ``StateSpace`` for the
loop analysis; code that needs only the matrices (the bag analysis' physical limit) takes them from here without
loading python-control (~1 s).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import scipy.linalg

from .model import OUTPUTS, STATES, matrices
from .parameters import SystemParameters

__all__ = ["discrete_matrices", "zoh"]


def zoh(a: np.ndarray, b: np.ndarray, ts: float) -> tuple[np.ndarray, np.ndarray]:
    """Exact zero-order-hold ``(Phi, Gamma)`` of ``dx/dt = A x + B u`` over ``ts`` (one matrix exponential)."""
    n, m = b.shape
    block = np.zeros((n + m, n + m))
    block[:n, :n], block[:n, n:] = a * ts, b * ts
    expm = scipy.linalg.expm(block)
    return expm[:n, :n], expm[:n, n:]


def discrete_matrices(params: SystemParameters, l_th: float = 0.0, r_th: float = 0.0, *,
                      outputs: Sequence[str] = OUTPUTS,
                      delay: bool = False) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, list[str]]:
    """Return ``(A, B, C, D, states)`` of the sampled plant; see :func:`inverter_plant.sampled_loop.discrete_plant`.

    Inputs ``v_inv, v_th`` (V); the rows of ``C`` and ``D`` are ``outputs`` in that order; ``states`` names the
    states (``i_l, v_c, i_inv``, then ``v_applied`` with the one-sample computation delay).
    """
    unknown = [name for name in outputs if name not in OUTPUTS]
    if unknown:
        raise ValueError(f"outputs {unknown} are not among the plant outputs {OUTPUTS}")
    a_c, b_c, c_c, d_c = matrices(params, l_th, r_th)
    rows = [OUTPUTS.index(name) for name in outputs]
    phi, gamma = zoh(a_c, b_c, params.ts)
    a, b, c, d = phi, gamma, c_c[rows], d_c[rows]
    states = list(STATES)
    if delay:
        n = len(STATES)
        a = np.zeros((n + 1, n + 1))
        a[:n, :n], a[:n, n] = phi, gamma[:, 0]
        b = np.zeros((n + 1, 2))
        b[n, 0], b[:n, 1] = 1.0, gamma[:, 1]
        c = np.hstack([c, np.zeros((len(rows), 1))])  # d stays: the plant has no direct term from v_inv
        states.append("v_applied")
    return a, b, c, d, states
