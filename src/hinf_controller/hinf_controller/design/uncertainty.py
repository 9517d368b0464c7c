"""Grid-impedance uncertainty as the paper's upper LFT (Sec. III-B).

``1/(s L_T + R_T) = F_U(M, Delta)`` with ``L_T = L_T^N + w_L d_L``, ``R_T = R_T^N + w_R d_R``,
``Delta = diag(d_L, d_R)``, ``d_L, d_R in [-1, 1]`` and

    M = 1/(s L_T^N + R_T^N) [[-s w_L, -w_R, 1],
                             [-s w_L, -w_R, 1],
                             [-s w_L, -w_R, 1]]

(rows: outputs ``z_L, z_R, i``; columns: inputs ``w_L, w_R, u``). Both ``z`` outputs carry the current ``i`` itself.
"""

from __future__ import annotations

from dataclasses import dataclass

import control
import numpy as np

from inverter_plant import SystemParameters


@dataclass(frozen=True)
class GridBox:
    """Nominal values and radii of the grid-side series impedance ``L_T = l_g + l_th``, ``R_T = r_g + r_th``.

    Attributes are in H (``l_t_nom``, ``w_l``) and Ohm (``r_t_nom``, ``w_r``).
    """

    l_t_nom: float
    r_t_nom: float
    w_l: float
    w_r: float
    l_g: float
    r_g: float
    l_th_range: tuple[float, float] = (0.0, 0.0)
    r_th_range: tuple[float, float] = (0.0, 0.0)

    @classmethod
    def from_parameters(cls, params: SystemParameters) -> GridBox:
        """Build the box of Table I: centre and half-width of the ``l_th`` and ``r_th`` ranges, ``l_g``, ``r_g``."""
        l_lo, l_hi = params.l_th_range
        r_lo, r_hi = params.r_th_range
        return cls(
            l_t_nom=params.l_g + 0.5 * (l_hi + l_lo),
            r_t_nom=params.r_g + 0.5 * (r_hi + r_lo),
            w_l=0.5 * (l_hi - l_lo),
            w_r=0.5 * (r_hi - r_lo),
            l_g=params.l_g,
            r_g=params.r_g,
            l_th_range=(l_lo, l_hi),
            r_th_range=(r_lo, r_hi),
        )

    def l_t(self, d_l: float) -> float:
        """``L_T`` in H at the normalised deviation ``d_l``."""
        return self.l_t_nom + self.w_l * d_l

    def r_t(self, d_r: float) -> float:
        """``R_T`` in Ohm at the normalised deviation ``d_r``."""
        return self.r_t_nom + self.w_r * d_r

    def l_th(self, d_l: float) -> float:
        """Thevenin inductance ``l_th`` in H at ``d_l``."""
        lo, hi = self.l_th_range
        # Interpolated between the ends, not L_T - l_g: the corners are the range's ends exactly (no -4e-17 H).
        return 0.5 * (1.0 - d_l) * lo + 0.5 * (1.0 + d_l) * hi

    def r_th(self, d_r: float) -> float:
        """Thevenin resistance ``r_th`` in Ohm at ``d_r``."""
        lo, hi = self.r_th_range
        return 0.5 * (1.0 - d_r) * lo + 0.5 * (1.0 + d_r) * hi


def lft_m(box: GridBox) -> control.StateSpace:
    """Return the paper's ``M`` as a proper 3x3 state-space system with one state.

    With ``x = L_T^N i + w_L w_L_in`` the improper ``-s w_L`` column becomes proper:
    ``dx/dt = u - R_T^N i - w_R w_R_in`` and ``i = (x - w_L w_L_in) / L_T^N``.

    Returns
    -------
    control.StateSpace
        Inputs ``w_l, w_r, u`` (V-equivalent), outputs ``z_l, z_r, i`` (A).
    """
    l_n, r_n = box.l_t_nom, box.r_t_nom
    a = np.array([[-r_n / l_n]])
    b = np.array([[r_n * box.w_l / l_n, -box.w_r, 1.0]])
    c = np.full((3, 1), 1.0 / l_n)
    d = np.tile(np.array([[-box.w_l / l_n, 0.0, 0.0]]), (3, 1))
    return control.ss(a, b, c, d, inputs=["w_l", "w_r", "u"], outputs=["z_l", "z_r", "i"], states=["x_t"])


def upper_lft(m: control.StateSpace, delta: np.ndarray) -> control.StateSpace:
    """``F_U(M, Delta)``: close the first ``len(delta)`` outputs onto the first inputs through ``diag(delta)``.

    Parameters
    ----------
    m : control.StateSpace
        The interconnection, Delta channels first.
    delta : ndarray, shape (k,)
        Real diagonal of ``Delta``.
    """
    delta = np.atleast_1d(np.asarray(delta, dtype=float))
    k = delta.size
    n_in, n_out = m.ninputs, m.noutputs
    # Reorder so the Delta channels come last, then python-control's lower LFT closes them.
    in_order = list(range(k, n_in)) + list(range(k))
    out_order = list(range(k, n_out)) + list(range(k))
    ss = control.ss(m)
    permuted = control.ss(ss.A, ss.B[:, in_order], ss.C[out_order, :], ss.D[np.ix_(out_order, in_order)])
    return permuted.lft(control.ss([], [], [], np.diag(delta)), nu=k, ny=k)
