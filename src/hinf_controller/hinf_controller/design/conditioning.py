"""Numerical conditioning of state-space models: diagonal similarity balancing and time scaling."""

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


def time_scale(system: control.StateSpace, omega_n: float) -> control.StateSpace:
    """Return the system in normalised frequency ``s_hat = s / omega_n``: ``A/omega_n``, ``B/omega_n``, C, D.

    Its frequency response at ``s_hat`` equals the original's at ``omega_n s_hat``; H-infinity norms are equal.
    """
    return control.ss(system.A / omega_n, system.B / omega_n, system.C, system.D,
                      inputs=system.input_labels, outputs=system.output_labels)
