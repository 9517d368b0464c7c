"""Numerical conditioning of state-space models: diagonal similarity balancing."""

from __future__ import annotations

import control
import scipy.linalg


def balance(system: control.StateSpace) -> control.StateSpace:
    """Diagonal similarity ``T^-1 A T``, ``T^-1 B``, ``C T`` that equalises row and column norms of A.

    The transfer function is unchanged; only the state coordinates are rescaled (powers of 2, no rounding).
    """
    if system.nstates == 0:
        return system
    _, (scale, _) = scipy.linalg.matrix_balance(system.A, permute=False, separate=True)
    inv = 1.0 / scale
    return control.ss(
        inv[:, None] * system.A * scale[None, :],
        inv[:, None] * system.B,
        system.C * scale[None, :],
        system.D,
        system.dt,
        inputs=system.input_labels,
        outputs=system.output_labels,
    )

