"""The generalised plant P of the paper's Fig. 4b, built with python-control's ``interconnect``.

Exogenous inputs ``w = [wd_l, wd_r, i_ref, v_th_hat]``, control input ``v_inv``; performance outputs
``z = [zd_l, zd_r, z_s, z_cs]``, measurement ``e = i_ref - i_inv``. The Delta channels carry constant
D-scales: ``zd = D z_Delta`` and ``w_Delta = D^-1 wd`` with ``D = diag(d_l, d_r)``, which leaves the loop
``w_Delta = Delta z_Delta`` unchanged because diagonal D commutes with the diagonal Delta. The digital delay sits
between the controller output ``v_inv`` and the bridge voltage ``v_br`` as a Pade approximation. The physical
plant is :func:`inverter_plant.model.filter_branch` (eqs. (1), (3), from the one model) closed by the grid-side
branch, eq. (2), in the uncertain form of :func:`.uncertainty.lft_m`.
"""

from __future__ import annotations

import control
import numpy as np

from inverter_plant import SystemParameters
from inverter_plant.model import filter_branch

from .conditioning import balance
from .uncertainty import GridBox, lft_m

INPUTS = ("wd_l", "wd_r", "i_ref", "v_th_hat", "v_inv")
OUTPUTS = ("zd_l", "zd_r", "z_s", "z_cs", "e")
N_DELTA = 2


def pade_delay(delay: float, order: int, inputs: str = "v_inv", outputs: str = "v_br") -> control.StateSpace:
    """Return a Pade approximation of ``exp(-s delay)`` (delay in s) as a state-space system; order 0 is a wire."""
    if delay < 0.0 or order < 0:
        raise ValueError(f"delay must be >= 0 s and the Pade order >= 0, got {delay!r} s, order {order!r}")
    if order == 0 or delay == 0.0:
        return control.ss([], [], [], [[1.0]], inputs=inputs, outputs=outputs)
    num, den = control.pade(delay, order)
    return balance(control.ss(control.tf(num, den), inputs=inputs, outputs=outputs))


def filter_side(params: SystemParameters) -> control.StateSpace:
    """Return :func:`inverter_plant.model.filter_branch` (eqs. (1), (3)) driven by ``v_br`` after the delay block.

    Inputs ``v_br`` (the bridge voltage), ``i_inv``; output ``v_c``; states ``i_l, v_c``.
    """
    return control.ss(filter_branch(params), inputs=["v_br", "i_inv"], outputs="v_c")


def generalized_plant(
    params: SystemParameters,
    w_s: control.StateSpace,
    w_cs: control.StateSpace,
    w_d: control.StateSpace,
    delay: control.StateSpace,
    d_scales: tuple[float, float] = (1.0, 1.0),
) -> control.StateSpace:
    """Assemble P (Fig. 4b).

    Parameters
    ----------
    params : SystemParameters
        Table I (filter and grid box).
    w_s, w_cs, w_d : control.StateSpace
        Weights with signals ``e -> z_s``, ``v_inv -> z_cs``, ``v_th_hat -> v_th``.
    delay : control.StateSpace
        ``v_inv -> v_br``, the computation and PWM delay.
    d_scales : (float, float)
        Constant D-scales ``(d_l, d_r)`` > 0 on the Delta channels.

    Returns
    -------
    control.StateSpace
        Inputs :data:`INPUTS`, outputs :data:`OUTPUTS` (the last input/output pair is the control loop).
    """
    d_l, d_r = d_scales
    if not (d_l > 0.0 and d_r > 0.0):
        raise ValueError(f"D-scales must be > 0, got {d_scales!r}")
    m = control.ss(lft_m(GridBox.from_parameters(params)), inputs=["w_l", "w_r", "u_t"],
                   outputs=["z_l", "z_r", "i_inv"])
    blocks = [
        m,
        filter_side(params),
        control.summing_junction(inputs=["v_c", "-v_th"], output="u_t"),
        control.summing_junction(inputs=["i_ref", "-i_inv"], output="e"),
        control.ss([], [], [], np.diag([1.0 / d_l, 1.0 / d_r]), inputs=["wd_l", "wd_r"], outputs=["w_l", "w_r"]),
        control.ss([], [], [], np.diag([d_l, d_r]), inputs=["z_l", "z_r"], outputs=["zd_l", "zd_r"]),
        w_s,
        w_cs,
        w_d,
        delay,
    ]
    plant = control.interconnect(blocks, inplist=list(INPUTS), outlist=list(OUTPUTS), inputs=list(INPUTS),
                                 outputs=list(OUTPUTS), name="P")
    return balance(plant)
