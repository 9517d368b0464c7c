"""Runtime PR current controller.

P + resonators at w0, 3w0, 5w0, 7w0, PCC voltage feed-forward, optional capacitor-current active damping, output
saturation with anti-windup.

Per step (samples of step k)::

    e     = i_ref - i_inv
    v     = C(z) e + v_pcc - k_ad (i_l - i_inv)          C(z) = kp + sum_h R_h(z)
    v_inv = clip(v, -v_limit, v_limit)

Anti-windup is Hanus' conditioning technique: when the output is clipped (or, in :meth:`PRController.track`,
replaced by another controller's output), the resonator states are updated with the *realisable* error
``e_r = e + (v_inv - v) / D`` (``D`` = direct feed-through of ``C(z)``), the error that would have produced
exactly ``v_inv``. While saturated the states then evolve with the zeros of ``C(z)``; ``C(z)`` is strictly
positive real (a positive ``kp`` plus resonators that are positive real, which prewarped or plain Tustin preserves),
so those zeros lie inside the unit circle and the states stay bounded: no wind-up. The constructor checks this.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from .gains import HARMONICS, PRGains
from .resonator import biquad, discretise, resonator

if TYPE_CHECKING:
    import control


def resonator_bank(gains: PRGains, omega0: float, ts: float) -> list[control.TransferFunction]:
    """Return the discrete resonators ``R_h(z)`` (orders with a zero gain are left out)."""
    return [
        discretise(resonator(h * omega0, gains.resonant_gains[h], gains.cutoff), ts, h * omega0, gains.discretisation)
        for h in HARMONICS
        if gains.resonant_gains[h] > 0.0
    ]


def feedback_controller(gains: PRGains, omega0: float, ts: float) -> control.StateSpace:
    """``C(z) = kp + sum_h R_h(z)`` from the error ``e`` (A) to the feedback part of ``v_inv`` (V)."""
    import control  # here, not at the top: reading the gains must not cost control's ~1 s import

    total = control.ss([], [], [], [[gains.kp]], ts)
    for section in resonator_bank(gains, omega0, ts):
        total = total + control.ss(section)
    return control.ss(total.A, total.B, total.C, total.D, ts, inputs="e", outputs="v_fb")


def linear_law(gains: PRGains, omega0: float, ts: float) -> control.StateSpace:
    """Return the unsaturated control law ``v_inv = C(z) e + ff v_pcc - k_ad (i_l - i_inv)`` as a discrete LTI system.

    Parameters
    ----------
    gains : PRGains
    omega0 : float
        Grid angular frequency in rad/s that the resonators are tuned to.
    ts : float
        Control period in s.

    Returns
    -------
    control.StateSpace
        Inputs ``e, v_pcc, i_l, i_inv`` (A, V, A, A), output ``v_inv`` (V); the states are those of
        :func:`feedback_controller`, so the three measurements enter through static gains only (``ff`` is 1 with
        ``gains.feedforward``, else 0; ``k_ad = gains.active_damping`` in Ohm).
    """
    c_fb = feedback_controller(gains, omega0, ts)
    ff = 1.0 if gains.feedforward else 0.0
    k = gains.active_damping
    b = np.hstack([np.asarray(c_fb.B), np.zeros((c_fb.nstates, 3))])
    d = np.array([[float(c_fb.D[0, 0]), ff, -k, k]])
    import control

    return control.ss(c_fb.A, b, c_fb.C, d, ts, inputs=["e", "v_pcc", "i_l", "i_inv"], outputs="v_inv")


class PRController:
    """PR current controller, computed per step in plain Python floats (no numpy on the per-step path).

    Parameters
    ----------
    gains : PRGains
    omega0 : float
        Grid angular frequency in rad/s that the resonators are tuned to.
    ts : float
        Control period in s.
    v_limit : float
        Output saturation in V (the dc-bus voltage).
    """

    def __init__(self, gains: PRGains, omega0: float, ts: float, v_limit: float) -> None:
        if not (v_limit > 0 and math.isfinite(v_limit)):
            raise ValueError(f"v_limit must be a positive number of volts, got {v_limit!r}")
        self.gains = gains
        self.ts = ts
        self.v_limit = float(v_limit)
        sections = [biquad(section) for section in resonator_bank(gains, omega0, ts)]
        self._b0 = [s[0] for s in sections]
        self._b1 = [s[1] for s in sections]
        self._b2 = [s[2] for s in sections]
        self._a1 = [s[3] for s in sections]
        self._a2 = [s[4] for s in sections]
        self._n = len(sections)
        self._feedthrough = gains.kp + sum(self._b0)
        import control

        zeros = control.zeros(feedback_controller(gains, omega0, ts)) if self._n else np.array([])
        if zeros.size and np.max(np.abs(zeros)) >= 1.0:
            raise ValueError(
                f"C(z) has a zero outside the unit circle (|z| = {np.max(np.abs(zeros)):.6f}), so the anti-windup "
                "conditioning would be unstable; use discretisation 'prewarp' or 'tustin' "
                f"(got {gains.discretisation!r})"
            )
        self._ff = 1.0 if gains.feedforward else 0.0
        self._kad = gains.active_damping
        self._s1 = [0.0] * self._n
        self._s2 = [0.0] * self._n
        self.saturated = False

    def reset(self) -> None:
        """Zero the resonator states."""
        for i in range(self._n):
            self._s1[i] = 0.0
            self._s2[i] = 0.0
        self.saturated = False

    def _output(self, e: float, v_pcc: float, i_l: float, i_inv: float) -> float:
        v = self.gains.kp * e + self._ff * v_pcc - self._kad * (i_l - i_inv)
        s1, b0 = self._s1, self._b0
        for i in range(self._n):
            v += b0[i] * e + s1[i]
        return v

    def _update(self, e: float) -> None:
        s1, s2, b0, b1, b2, a1, a2 = self._s1, self._s2, self._b0, self._b1, self._b2, self._a1, self._a2
        for i in range(self._n):
            y = b0[i] * e + s1[i]
            s1[i] = b1[i] * e - a1[i] * y + s2[i]
            s2[i] = b2[i] * e - a2[i] * y

    def step(self, i_ref: float, i_inv: float, v_pcc: float = 0.0, i_l: float = 0.0) -> float:
        """One control period: the saturated command ``v_inv`` (V) from the samples of this step.

        Parameters
        ----------
        i_ref, i_inv : float
            Reference and measured grid-side current in A.
        v_pcc : float
            Measured PCC voltage in V (used if ``feedforward``).
        i_l : float
            Measured inverter-side current in A (used if ``active_damping`` > 0; ``i_C = i_l - i_inv``).
        """
        e = i_ref - i_inv
        v = self._output(e, v_pcc, i_l, i_inv)
        limit = self.v_limit
        v_sat = limit if v > limit else (-limit if v < -limit else v)
        self.saturated = v_sat != v
        self._update(e + (v_sat - v) / self._feedthrough if self.saturated else e)
        return v_sat

    def track(self, v_applied: float, i_ref: float, i_inv: float, v_pcc: float = 0.0, i_l: float = 0.0) -> float:
        """Follow another controller's command ``v_applied`` (V) so that a later switch to this one is bumpless.

        The states are conditioned exactly as under saturation, with ``v_applied`` in place of the clipped output;
        returns this controller's own (unconditioned) command for the step, in V.
        """
        e = i_ref - i_inv
        v = self._output(e, v_pcc, i_l, i_inv)
        self._update(e + (v_applied - v) / self._feedthrough)
        return v
