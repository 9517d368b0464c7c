"""Controller order reduction by balanced truncation, with unstable/marginal modes split off and kept."""

from __future__ import annotations

from dataclasses import dataclass

import control
import numpy as np
import scipy.linalg


@dataclass(frozen=True)
class StableSplit:
    """``K = K_stable + K_kept``: ``kept`` holds the modes with real part >= ``-margin`` (rad/s), kept whole."""

    stable: control.StateSpace
    kept: control.StateSpace


def split_stable(system: control.StateSpace, margin: float) -> StableSplit:
    """Additive split by an ordered real Schur form and a Sylvester equation (block diagonalisation).

    Parameters
    ----------
    system : control.StateSpace
        Continuous system.
    margin : float
        Modes with real part >= ``-margin`` (rad/s) count as unstable or marginal.
    """
    t, z, n_stable = scipy.linalg.schur(system.A, output="real", sort=lambda re, im: re < -margin)
    b, c = z.T @ system.B, system.C @ z
    a11, a12, a22 = t[:n_stable, :n_stable], t[:n_stable, n_stable:], t[n_stable:, n_stable:]
    # [[I, X], [0, I]] decouples the blocks when a11 X - X a22 = -a12.
    x = scipy.linalg.solve_sylvester(a11, -a22, -a12)
    b1 = b[:n_stable] - x @ b[n_stable:]
    c2 = c[:, n_stable:] + c[:, :n_stable] @ x
    stable = control.ss(a11, b1, c[:, :n_stable], system.D)
    kept = control.ss(a22, b[n_stable:], c2, np.zeros_like(system.D))
    return StableSplit(stable, kept)


@dataclass(frozen=True)
class Reduction:
    """A reduced controller and what was dropped.

    Attributes
    ----------
    controller : control.StateSpace
        Reduced controller (input ``e``, output ``v_inv``).
    hankel : ndarray
        Hankel singular values of the stable part, descending.
    n_kept : int
        Unstable/marginal modes kept unreduced.
    error_bound : float
        ``2 * sum`` of the discarded Hankel singular values, the balanced-truncation bound on
        ``||K - K_r||_inf`` (V/A).
    """

    controller: control.StateSpace
    hankel: np.ndarray
    n_kept: int
    error_bound: float


def hankel_values(system: control.StateSpace, margin: float) -> tuple[np.ndarray, StableSplit]:
    """Hankel singular values (descending) of the stable part of ``system``."""
    split = split_stable(system, margin)
    if split.stable.nstates == 0:
        return np.zeros(0), split
    return np.sort(np.real(np.asarray(control.hsvd(split.stable))))[::-1], split


def reduce_controller(system: control.StateSpace, order: int, margin: float) -> Reduction:
    """Balanced truncation (``control.balred``) of the stable part to ``order - n_kept`` states."""
    hsv, split = hankel_values(system, margin)
    n_kept = split.kept.nstates
    n_stable = order - n_kept
    if n_stable < 0 or order > system.nstates:
        raise ValueError(f"order {order} is outside [{n_kept}, {system.nstates}] ({n_kept} modes cannot be reduced)")
    if n_stable == split.stable.nstates:
        reduced_stable = split.stable
    elif n_stable == 0:
        reduced_stable = control.ss([], [], [], split.stable.D)
    else:
        reduced_stable = control.balred(split.stable, n_stable, method="truncate")
    reduced = control.parallel(reduced_stable, split.kept) if n_kept else reduced_stable
    reduced = control.ss(reduced.A, reduced.B, reduced.C, reduced.D, inputs="e", outputs="v_inv")
    return Reduction(reduced, hsv, n_kept, float(2.0 * np.sum(hsv[n_stable:])))
