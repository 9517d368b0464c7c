"""Continuous-time model of the LCL filter and Thevenin grid, paper eqs. (1)-(4).

States ``x = [i_l, v_c, i_inv]`` (A, V, A), inputs ``u = [v_inv, v_th]`` (V):

    L_f di_l/dt   = v_inv - v_c - R_f i_l          (1)
    L_T di_inv/dt = v_c - v_th - R_T i_inv          (2)
    C_f dv_c/dt   = i_l - i_inv                     (3)

with ``L_T = L_g + L_Th`` and ``R_T = R_g + R_Th``. The PCC voltage is the grid emf plus the drop across
the Thevenin impedance, ``v_pcc = v_th + L_Th di_inv/dt + R_Th i_inv``.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from .parameters import ParameterError, SystemParameters

if TYPE_CHECKING:
    import control

STATES = ("i_l", "v_c", "i_inv")
INPUTS = ("v_inv", "v_th")
OUTPUTS = ("i_inv", "v_pcc", "i_l", "v_c")


def check_grid_impedance(l_th: float, r_th: float) -> None:
    """Raise :class:`ParameterError` unless ``l_th`` (H) and ``r_th`` (Ohm) are finite and >= 0."""
    for name, value in (("l_th", l_th), ("r_th", r_th)):
        if not math.isfinite(value) or value < 0.0:
            raise ParameterError(f"'{name}' must be a finite value >= 0, got {value!r}")


def state_space(params: SystemParameters, l_th: float = 0.0, r_th: float = 0.0) -> control.StateSpace:
    """Continuous state-space model of eqs. (1)-(3) with named signals.

    Parameters
    ----------
    params : SystemParameters
    l_th : float
        Thevenin grid inductance in H.
    r_th : float
        Thevenin grid resistance in Ohm.

    Returns
    -------
    control.StateSpace
        States ``i_l, v_c, i_inv``; inputs ``v_inv, v_th``; outputs ``i_inv, v_pcc, i_l, v_c``.
    """
    import control  # here, not at the top: the plant node needs only matrices(), and control takes ~1 s to load

    return control.ss(*matrices(params, l_th, r_th), states=list(STATES), inputs=list(INPUTS), outputs=list(OUTPUTS))


def matrices(params: SystemParameters, l_th: float = 0.0,
             r_th: float = 0.0) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Return the matrices ``(A, B, C, D)`` of :func:`state_space`, shapes (3, 3), (3, 2), (4, 3), (4, 2).

    States, inputs and output rows in the order of :data:`STATES`, :data:`INPUTS`, :data:`OUTPUTS`; SI units.
    """
    check_grid_impedance(l_th, r_th)
    l_t = params.l_g + l_th
    r_t = params.r_g + r_th
    a = np.array(
        [
            [-params.r_f / params.l_f, -1.0 / params.l_f, 0.0],
            [1.0 / params.c_f, 0.0, -1.0 / params.c_f],
            [0.0, 1.0 / l_t, -r_t / l_t],
        ]
    )
    b = np.array([[1.0 / params.l_f, 0.0], [0.0, 0.0], [0.0, -1.0 / l_t]])
    share = l_th / l_t  # fraction of the v_c - v_th drop across the Thevenin inductance
    c = np.array(
        [
            [0.0, 0.0, 1.0],
            [0.0, share, r_th - share * r_t],
            [1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
        ]
    )
    d = np.array([[0.0, 0.0], [0.0, 1.0 - share], [0.0, 0.0], [0.0, 0.0]])
    return a, b, c, d


def filter_branch(params: SystemParameters) -> control.StateSpace:
    """Eqs. (1) and (3) alone: the converter-side inductor and the capacitor, driven by the grid current.

    The ``i_l`` and ``v_c`` rows of :func:`state_space` hold no grid term (``L_T`` and ``R_T`` enter only the
    ``i_inv`` row, eq. (2)), so this is that model partitioned at ``i_inv``; the grid-side branch can then be closed
    around it in another form, such as the H-infinity design's uncertainty LFT of ``1 / (s L_T + R_T)``.

    Parameters
    ----------
    params : SystemParameters

    Returns
    -------
    control.StateSpace
        States ``i_l, v_c`` (A, V); inputs ``v_inv`` (V), ``i_inv`` (A); output ``v_c`` (V).
    """
    full = state_space(params)
    kept = [STATES.index("i_l"), STATES.index("v_c")]
    a = full.A[np.ix_(kept, kept)]
    b = np.column_stack([full.B[kept, INPUTS.index("v_inv")], full.A[kept, STATES.index("i_inv")]])
    c = np.array([[0.0, 1.0]])
    import control

    return control.ss(a, b, c, np.zeros((1, 2)), states=["i_l", "v_c"], inputs=["v_inv", "i_inv"], outputs="v_c")


def transfer_functions(
    params: SystemParameters, l_th: float = 0.0, r_th: float = 0.0
) -> tuple[control.TransferFunction, control.TransferFunction]:
    """``(G_inv, G_Th)`` of eq. (4): ``I_inv(s) = G_inv(s) V_inv(s) - G_Th(s) V_Th(s)``.

    With ``Z_f = s L_f + R_f`` and ``Z_T = s L_T + R_T``:
    ``G_inv = 1 / (s C_f Z_f Z_T + Z_f + Z_T)`` and ``G_Th = (s C_f Z_f + 1) / (s C_f Z_f Z_T + Z_f + Z_T)``.
    """
    check_grid_impedance(l_th, r_th)
    z_f = np.array([params.l_f, params.r_f])
    z_t = np.array([params.l_g + l_th, params.r_g + r_th])
    s_c = np.array([params.c_f, 0.0])
    den = np.polyadd(np.polymul(s_c, np.polymul(z_f, z_t)), np.polyadd(z_f, z_t))
    import control

    g_inv = control.tf([1.0], den, inputs="v_inv", outputs="i_inv")
    g_th = control.tf(np.polyadd(np.polymul(s_c, z_f), [1.0]), den, inputs="v_th", outputs="i_inv")
    return g_inv, g_th


def resonance_frequency(params: SystemParameters, l_th: float = 0.0) -> float:
    """Return the LCL resonance in Hz, neglecting resistances (paper Sec. III-A).

    ``f_res = sqrt((L_f + L_T) / (L_f L_T C_f)) / (2 pi)``.
    """
    l_t = params.l_g + l_th
    return math.sqrt((params.l_f + l_t) / (params.l_f * l_t * params.c_f)) / (2.0 * math.pi)
