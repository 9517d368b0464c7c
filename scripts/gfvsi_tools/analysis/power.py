"""Active and reactive power per fundamental cycle from sampled v_pcc and i_inv.

Each cycle's fundamental phasors V and I are least-squares fits of ``a cos(w t) + b sin(w t) + c`` over the samples of
that cycle, which is exact for a sinusoid even though a cycle is not a whole number of samples (333.3 at 20 kHz). Then
S = V conj(I) = P + jQ (fundamental powers, IEEE 1459 P1 and Q1). Q > 0 when the current lags the voltage, the sign of
Q_ref in the paper's reference i_ref = sqrt(2) S/V sin(theta - atan(Q/P)).
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class CyclePower:
    """Per-cycle fundamental quantities; every array has shape (n_cycles,).

    Attributes
    ----------
    t_start : ndarray
        Start time of each cycle, s.
    p_w, q_var : ndarray
        Active (W) and reactive (var) fundamental power.
    v_rms, i_rms : ndarray
        Fundamental RMS voltage (V) and current (A).
    """

    t_start: np.ndarray
    p_w: np.ndarray
    q_var: np.ndarray
    v_rms: np.ndarray
    i_rms: np.ndarray

    def __len__(self) -> int:
        """Return the number of whole cycles."""
        return int(self.t_start.size)


def cycle_bounds(n_samples: int, samples_per_cycle: float) -> np.ndarray:
    """Sample indices at which whole cycles start (and the last one ends), shape (n_cycles + 1,)."""
    n_cycles = int(np.floor(n_samples / samples_per_cycle + 1e-9))
    bounds: np.ndarray = np.rint(np.arange(n_cycles + 1) * samples_per_cycle).astype(np.int64)
    return bounds


def _phasors(t: np.ndarray, signals: np.ndarray, omega: float) -> np.ndarray:
    """RMS phasors (sine reference) of the rows of ``signals`` (shape (m, n)) fitted over times ``t`` (shape (n,))."""
    basis = np.column_stack([np.cos(omega * t), np.sin(omega * t), np.ones_like(t)])
    coef, *_ = np.linalg.lstsq(basis, signals.T, rcond=None)
    # a cos + b sin = sqrt(2)|X| sin(w t + alpha) with b = sqrt(2)|X| cos(alpha), a = sqrt(2)|X| sin(alpha).
    phasors: np.ndarray = (coef[1] + 1j * coef[0]) / np.sqrt(2.0)
    return phasors


def per_cycle_power(t: np.ndarray, v_pcc: np.ndarray, i_inv: np.ndarray, f0: float) -> CyclePower:
    """Fundamental P and Q of each whole cycle, cycles counted from the first sample.

    Parameters
    ----------
    t : ndarray, shape (n,)
        Uniform sample times, s.
    v_pcc, i_inv : ndarray, shape (n,)
        PCC voltage (V) and current injected into the grid (A).
    f0 : float
        Fundamental frequency, Hz.

    Returns
    -------
    CyclePower
        Empty arrays when fewer than one cycle is available.
    """
    empty = np.zeros(0)
    if t.size < 2:
        return CyclePower(empty, empty, empty, empty, empty)
    ts = (t[-1] - t[0]) / (t.size - 1)
    bounds = cycle_bounds(t.size, 1.0 / (f0 * ts))
    omega = 2.0 * np.pi * f0
    rows = []
    for start, stop in itertools.pairwise(bounds):
        window = slice(int(start), int(stop))
        v, i = _phasors(t[window] - t[start], np.vstack([v_pcc[window], i_inv[window]]), omega)
        s = v * np.conj(i)
        rows.append((t[start], s.real, s.imag, abs(v), abs(i)))
    if not rows:
        return CyclePower(empty, empty, empty, empty, empty)
    cols = np.array(rows).T
    return CyclePower(cols[0], cols[1], cols[2], cols[3], cols[4])
