"""Discretisation of the controller at the control period."""

from __future__ import annotations

import control


def discretize(controller: control.StateSpace, ts: float, prewarp: float | None) -> control.StateSpace:
    """Tustin (bilinear) discretisation, exact in frequency at ``prewarp`` (rad/s) when given.

    Prewarping at the grid frequency keeps the controller's gain and phase at w0 - where the tracking
    requirement G(j w0) = 1 at 0 deg lives - identical to the continuous design.
    """
    discrete = control.c2d(controller, ts, method="tustin", prewarp_frequency=prewarp)
    return control.ss(discrete.A, discrete.B, discrete.C, discrete.D, ts, inputs="e", outputs="v_inv")
