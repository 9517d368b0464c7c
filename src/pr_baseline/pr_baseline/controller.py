"""Runtime PR current controller.

P + resonators at w0, 3w0, 5w0, 7w0, PCC voltage feed-forward, optional capacitor-current active damping, output
saturation with anti-windup.

Per step (samples of step k)::

    e     = i_ref - i_inv                                 (feedback: i_inv, the default)
    e     = i_ref + k_c (v_pcc[k] - v_pcc[k-1]) - i_l     (feedback: i_l; k_c = C_f / Ts with capacitor_correction)
    v     = C(z) e + v_pcc - k_ad (i_l - i_inv)          C(z) = kp + sum_h R_h(z)
    v_inv = clip(v, -V_dc, V_dc)                       (gfvsi_common.controller.apply_step)

With inverter-current feedback the reference is the grid current's, so the loop alone would leave the filter
capacitor's current (``C_f dv_c/dt``, ``C_f w0 sqrt(2) V_rms`` peak in steady state) as a steady error of the grid
current; the correction adds its estimate from the measured PCC voltage (``v_c`` differs from ``v_pcc`` by the drop
across ``L_g``, a few percent of it). The first step has no previous sample: its difference is taken as zero.

Anti-windup is Hanus' conditioning technique: when the output is clipped (or replaced by another controller's output
while this one is inactive), the resonator states are updated with the *realisable* error
``e_r = e + (v_inv - v) / D`` (``D`` = direct feed-through of ``C(z)``), the error that would have produced
exactly ``v_inv``. While saturated the states then evolve with the zeros of ``C(z)``; ``C(z)`` is strictly
positive real (a positive ``kp`` plus resonators that are positive real, which prewarped or plain Tustin preserves),
so those zeros lie inside the unit circle and the states stay bounded: no wind-up. The constructor checks this.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from gfvsi_common.controller import Sensed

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


def correction_gain(gains: PRGains, ts: float, c_f: float) -> float:
    """Return ``k_c`` (A/V) of the capacitor-current correction: ``C_f / Ts``, or 0 without it."""
    if not gains.capacitor_correction:
        return 0.0
    if not (c_f > 0.0 and math.isfinite(c_f)):
        raise ValueError(f"capacitor_correction needs the filter capacitance C_f > 0 (F), got {c_f!r}")
    return c_f / ts


def linear_law(gains: PRGains, omega0: float, ts: float, c_f: float = 0.0) -> control.StateSpace:
    """Return the unsaturated control law (the module docstring's, without the clip) as a discrete LTI system.

    Parameters
    ----------
    gains : PRGains
    omega0 : float
        Grid angular frequency in rad/s that the resonators are tuned to.
    ts : float
        Control period in s.
    c_f : float
        Filter capacitance in F, for ``gains.capacitor_correction``.

    Returns
    -------
    control.StateSpace
        Output ``v_inv`` (V). With ``i_inv`` feedback: inputs ``e, v_pcc, i_l, i_inv`` (A, V, A, A), the states
        those of :func:`feedback_controller`, so the three measurements enter through static gains only (``ff`` is 1
        with ``gains.feedforward``, else 0; ``k_ad = gains.active_damping`` in Ohm). With ``i_l`` feedback: inputs
        ``i_ref, v_pcc, i_l, i_inv``, and with the correction one more state, the previous ``v_pcc`` (V).
    """
    import control

    c_fb = feedback_controller(gains, omega0, ts)
    a_c, b_c, c_c, d_c = (np.asarray(m, dtype=float) for m in (c_fb.A, c_fb.B, c_fb.C, c_fb.D))
    ff = 1.0 if gains.feedforward else 0.0
    k = gains.active_damping
    n = a_c.shape[0]
    if gains.feedback == "i_inv":
        b = np.hstack([b_c, np.zeros((n, 3))])
        d = np.array([[float(d_c[0, 0]), ff, -k, k]])
        return control.ss(a_c, b, c_c, d, ts, inputs=["e", "v_pcc", "i_l", "i_inv"], outputs="v_inv")
    k_c = correction_gain(gains, ts, c_f)
    # e = i_ref + k_c v_pcc - k_c x_v - i_l, x_v[k+1] = v_pcc[k]: columns i_ref, v_pcc, i_l, i_inv
    e_in = np.array([[1.0, k_c, -1.0, 0.0]])
    d = d_c @ e_in + np.array([[0.0, ff, -k, k]])
    if k_c == 0.0:
        return control.ss(a_c, b_c @ e_in, c_c, d, ts, inputs=["i_ref", "v_pcc", "i_l", "i_inv"], outputs="v_inv")
    a = np.block([[a_c, -k_c * b_c], [np.zeros((1, n)), np.zeros((1, 1))]])
    b = np.vstack([b_c @ e_in, [[0.0, 1.0, 0.0, 0.0]]])
    c = np.hstack([c_c, -k_c * d_c])
    return control.ss(a, b, c, d, ts, inputs=["i_ref", "v_pcc", "i_l", "i_inv"], outputs="v_inv")


class PRController:
    """PR current controller on :mod:`gfvsi_common.controller`'s protocol, per step in plain Python floats.

    :meth:`compute` returns the unsaturated command of a step and changes nothing; :meth:`update` conditions the
    resonators on the command the bridge got (the module docstring's anti-windup).

    Parameters
    ----------
    gains : PRGains
    omega0 : float
        Grid angular frequency in rad/s that the resonators are tuned to.
    ts : float
        Control period in s.
    c_f : float
        Filter capacitance in F, for ``gains.capacitor_correction``.
    """

    def __init__(self, gains: PRGains, omega0: float, ts: float, c_f: float = 0.0) -> None:
        self.gains = gains
        self.ts = ts
        self.design_box = gains.design_box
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
        self._il = gains.feedback == "i_l"
        self._kc = correction_gain(gains, ts, c_f)
        feedback = ("i_ref", "i_l") if self._il else ("i_ref", "i_inv")
        reads = {"v_pcc": self._ff != 0.0 or self._kc != 0.0, "i_l": self._kad != 0.0, "i_inv": self._kad != 0.0}
        self.inputs = (*feedback, *(name for name, read in reads.items() if read and name not in feedback))
        self._v_prev: float | None = None  # the previous step's v_pcc, for the correction
        self._s1 = [0.0] * self._n
        self._s2 = [0.0] * self._n
        self._pending: Sensed | None = None
        self._e = self._v = 0.0  # the pending step's error (A) and command (V)

    def reset(self) -> None:
        """Zero the resonator states, forget the previous PCC voltage and a step computed but not committed."""
        for i in range(self._n):
            self._s1[i] = 0.0
            self._s2[i] = 0.0
        self._v_prev = None
        self._pending = None

    def compute(self, sensed: Sensed) -> float:
        """Return the unsaturated command ``v_inv`` (V) of this step; changes no state.

        Reads ``i_ref``, ``i_inv`` (A), ``v_pcc`` (V, if ``feedforward`` or the correction) and ``i_l`` (A, with
        ``i_l`` feedback and if ``active_damping`` > 0; ``i_C = i_l - i_inv``) of ``sensed``.
        """
        if sensed is self._pending:
            return self._v
        v_pcc, i_l, i_inv = sensed.v_pcc, sensed.i_l, sensed.i_inv
        if self._il:  # the i_l feedback error of the module docstring; the first step has no previous v_pcc
            previous = v_pcc if self._v_prev is None else self._v_prev
            e = sensed.i_ref + self._kc * (v_pcc - previous) - i_l
        else:
            e = sensed.i_ref - i_inv
        v = self.gains.kp * e + self._ff * v_pcc - self._kad * (i_l - i_inv)
        s1, b0 = self._s1, self._b0
        for i in range(self._n):
            v += b0[i] * e + s1[i]
        self._pending, self._e, self._v = sensed, e, v
        return v

    def update(self, v_applied: float) -> None:
        """Commit the step last computed with the command ``v_applied`` (V) that reached the bridge.

        The resonators take the realisable error ``e + (v_applied - v) / D`` (``e`` itself when the command was
        the controller's own).

        Raises
        ------
        RuntimeError
            No step was computed since the last update or reset.
        """
        sensed = self._pending
        if sensed is None:
            raise RuntimeError("update() without compute(): there is no step to commit")
        self._pending = None
        self._v_prev = sensed.v_pcc  # for the next step's correction
        e, v = self._e, self._v
        if v_applied != v:
            e += (v_applied - v) / self._feedthrough
        s1, s2, b0, b1, b2, a1, a2 = self._s1, self._s2, self._b0, self._b1, self._b2, self._a1, self._a2
        for i in range(self._n):
            y = b0[i] * e + s1[i]
            s1[i] = b1[i] * e - a1[i] * y + s2[i]
            s2[i] = b2[i] * e - a2[i] * y
