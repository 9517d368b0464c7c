"""The sampled-data loop of a fleet: the network plant with every unit's discrete controller and computation delay.

:func:`fleet_closed_loop` samples the network of :mod:`inverter_plant.network` exactly (zero-order hold per bridge,
as :func:`inverter_plant.sampled_loop.discrete_plant` does one unit), holds each unit's command one period (its own
computation delay) and closes each unit's controller on that unit's samples. Its poles say whether the fleet is
stable; :func:`fleet_modes` names the least damped modes and which units take part in them.

For N identical units behind one impedance Z the loop splits exactly into the fleet's common mode, one unit on N Z,
and N - 1 differential modes, each one unit on no grid impedance at all (the units' differences flow between them,
through their own filters only): ``test_network_loop`` checks the poles against that.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from .network import FeederLine, Unit, network_matrices
from .simulator import van_loan

if TYPE_CHECKING:
    import control

__all__ = ["FleetMode", "fleet_closed_loop", "fleet_modes"]

_SIGNALS = ("i_inv", "v_pcc", "i_l", "v_c")  # the per-unit outputs of network_matrices, in order


def fleet_closed_loop(units: Sequence[Unit], controllers: Sequence[control.StateSpace],
                      lines: Sequence[FeederLine] = (), l_th: float = 0.0,
                      r_th: float = 0.0) -> tuple[np.ndarray, list[slice]]:
    """Return the fleet's closed-loop state matrix and, per unit, the slice of its plant states in it.

    Parameters
    ----------
    units : sequence of Unit
    controllers : sequence of control.StateSpace
        Per unit, discrete at its Ts with one output (the command ``v_inv``, V) and inputs named from ``e``,
        ``i_ref``, ``i_inv``, ``v_pcc``, ``i_l`` (as :func:`inverter_plant.sampled_loop.closed_loop` takes them).
    lines : sequence of FeederLine
    l_th, r_th : float
        Thevenin inductance (H) and resistance (Ohm) at the head.

    Returns
    -------
    a : ndarray
        States: the network's (3 per unit), one held command per unit, then each controller's states.
    plant_states : list of slice
        Unit k's ``i_l, v_c, i_inv`` rows in ``a``.
    """
    n = len(units)
    if len(controllers) != n:
        raise ValueError(f"{len(controllers)} controllers for {n} units")
    ts = units[0].params.ts
    a_c, b_c, c_c, _ = network_matrices(units, lines, l_th, r_th)
    phi, gamma, _ = van_loan(a_c, b_c, ts)
    sizes = [int(k.nstates) for k in controllers]
    n_x, total = 3 * n, 3 * n + n + sum(sizes)
    a = np.zeros((total, total))
    a[:n_x, :n_x] = phi
    a[:n_x, n_x:n_x + n] = gamma[:, :n]  # each bridge applies the command held from the step before
    offset = n_x + n
    for k, law in enumerate(controllers):
        if law.noutputs != 1 or not math.isclose(float(law.dt), ts, rel_tol=1e-12):
            raise ValueError(f"controller {k} must be discrete at ts = {ts} s with one output v_inv")
        # unit k's controller inputs on the network's states (i_ref and v_th are the loop's inputs: no poles)
        rows = {name: c_c[4 * k + j] for j, name in enumerate(_SIGNALS)}
        c_u = np.array([-rows["i_inv"] if name == "e" else np.zeros(n_x) if name == "i_ref" else rows[name]
                        for name in law.input_labels])
        ak, bk, ck, dk = (np.asarray(m, dtype=float) for m in (law.A, law.B, law.C, law.D))
        own = slice(offset, offset + sizes[k])
        a[own, :n_x] = bk @ c_u
        a[own, own] = ak
        a[n_x + k, :n_x] = (dk @ c_u)[0]  # the command computed at the step, held over the next
        a[n_x + k, own] = ck[0]
        offset += sizes[k]
    return a, [slice(3 * k, 3 * k + 3) for k in range(n)]


@dataclass(frozen=True)
class FleetMode:
    """A closed-loop mode: its pole's modulus (< 1 stable), frequency (Hz), damping ratio and who takes part.

    ``participation`` is each unit's share of the mode's eigenvector on the plant states (the units' filters), summing
    to 1.
    """

    radius: float
    frequency_hz: float
    damping: float
    participation: tuple[float, ...]


def fleet_modes(units: Sequence[Unit], controllers: Sequence[control.StateSpace], lines: Sequence[FeederLine] = (),
                l_th: float = 0.0, r_th: float = 0.0, count: int = 3) -> list[FleetMode]:
    """Return the ``count`` closed-loop modes of largest pole modulus of :func:`fleet_closed_loop`, one per pair.

    The controllers' internal-model resonators (their own poles damped less than
    :data:`~inverter_plant.sampled_loop.RESONATOR_DAMPING`) stay nearly where they are in closed loop by design; the
    modes within :data:`~inverter_plant.sampled_loop.RESONATOR_NEIGHBOURHOOD` of one (relative, s-plane) are left
    out, as :func:`~inverter_plant.sampled_loop.analyse_loop` leaves them out of its damping. The stability of the
    whole loop is the largest modulus of every pole (``np.linalg.eigvals`` of :func:`fleet_closed_loop`).
    """
    from .sampled_loop import RESONATOR_DAMPING, RESONATOR_NEIGHBOURHOOD

    a, plant = fleet_closed_loop(units, controllers, lines, l_th, r_th)
    ts = units[0].params.ts
    own = np.concatenate([np.linalg.eigvals(np.asarray(k.A)) for k in controllers if k.nstates])
    own = np.log(own[np.abs(own) > 0.0].astype(complex)) / ts
    resonators = own[(-own.real / np.maximum(np.abs(own), 1e-12) < RESONATOR_DAMPING) & (np.abs(own.imag) > 0.0)]
    poles, vectors = np.linalg.eig(a)
    order = np.argsort(-np.abs(poles))
    modes: list[FleetMode] = []
    for i in order:
        if poles[i].imag < 0.0:  # one of each conjugate pair
            continue
        s = np.log(poles[i].astype(complex)) / ts if abs(poles[i]) > 0.0 else complex(-math.inf)
        if resonators.size and np.min(np.abs(resonators - s) / np.abs(resonators)) < RESONATOR_NEIGHBOURHOOD:
            continue
        weight = np.array([float(np.linalg.norm(vectors[rows, i])) for rows in plant])
        share = weight / weight.sum() if weight.sum() > 0.0 else weight
        modes.append(FleetMode(float(abs(poles[i])), float(abs(s.imag) / (2 * math.pi)),
                               float(-s.real / max(abs(s), 1e-12)), tuple(float(v) for v in share)))
        if len(modes) == count:
            break
    return modes
