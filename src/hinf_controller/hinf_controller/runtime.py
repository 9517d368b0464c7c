"""Runtime discrete state-space current controller (the H-infinity design), with anti-windup and bumpless tracking.

Per step, from the samples of step k, with ``u`` the design's named inputs (``e = i_ref - i_inv``, ``i_ref``,
``i_inv``, ``v_pcc``; a 1-DOF design reads ``e`` alone)::

    v     = C x + D u
    v_inv = clip(v, -v_limit, v_limit)
    x    <- A x + B u + L (v_inv - v)

Anti-windup is the observer form of back-calculation (Astrom & Rundqwist; Hanus' conditioning technique is the case
``L = B / D``): the saturated output is fed back into the state update, so while saturated the state follows the
stable dynamics ``A - L C`` driven by the realised output instead of integrating an error the actuator cannot remove.
``L`` is the design file's ``antiwindup`` when it has one (a design whose state holds the applied command, e.g.
an observer, needs exactly that column), else :func:`antiwindup_gain`. :meth:`StateSpaceController.track` uses
the same update with another controller's command in place of the clipped output, so an inactive controller
stays ready for a bumpless swap.

A design with a ``schedule`` (:class:`.design_file.Schedule`) carries a second realisation on the same states, for
weak grids: the default design's reference feed-forward, shaped over 12 samples on a stiff grid (where a one-sample
kick rings the LCL filter) and a single sample on a weak one (where the shaped one tracks the set-point more
slowly). The controller adds the probe of :class:`.grid_estimate.GridInductanceEstimator` to the reference, feeds
it every measurement, and classifies the grid from its estimate (weak above ``weak_from_h``, stiff again below
``stiff_below_h``). The running realisation follows the class only at a reference change (``|r[k] - 2 cos(w0 Ts)
r[k-1] + r[k-2]|``, zero for a steady sinusoid, at least ``reference_change_a``): the two feed-forwards differ at
w0 by a few volts, which a switch in steady state would leave the internal model to absorb; at a set-point step
it is part of the step (a step too small to reach that threshold, e.g. a small one near a zero crossing of the
change, leaves the switch to the next). The realisations differ in the reference path only, so the loop is the
same whichever runs and switching cannot destabilise it.

Two interchangeable back-ends compute the step: plain Python floats (lists of rows) and numpy on buffers made once
(``out=``); ``backend="auto"`` picks floats for small orders and numpy above :data:`NUMPY_FROM_ORDER`, the
break-even measured by ``bench/bench_hinf_runtime.py``.
"""

from __future__ import annotations

import math

import numpy as np
import scipy.linalg

from .design_file import INPUT_SIGNALS, Design, ScheduleSettings
from .grid_estimate import GridInductanceEstimator

NUMPY_FROM_ORDER = 2  # bench/bench_hinf_runtime.py: numpy out= is as fast at order 2 and ~4x faster at order 11
BACKENDS = ("auto", "python", "numpy")


def antiwindup_gain(design: Design, hanus_radius: float = 0.999) -> np.ndarray:
    """Anti-windup gain ``L`` (n x 1) such that ``A - L C`` is stable.

    Hanus conditioning ``L = B / D`` for a 1-DOF design when ``D != 0`` and the controller's zeros
    (``eig(A - B C / D)``) lie within ``hanus_radius``; otherwise the steady-state Kalman predictor gain for
    ``(A, C)`` with process noise ``B B^T + I`` and unit output noise (a discrete Riccati solution, stable whenever
    ``(C, A)`` is detectable).
    """
    a, b, c = design.a, design.b, design.c
    if design.order == 0:
        return np.zeros((0, 1))
    if design.inputs == ("e",) and float(design.d[0, 0]) != 0.0:
        gain = b / float(design.d[0, 0])
        if np.max(np.abs(np.linalg.eigvals(a - gain @ c))) < hanus_radius:
            return gain
    process = b @ b.T + np.eye(design.order)
    p = scipy.linalg.solve_discrete_are(a.T, c.T, process, np.eye(1))
    kalman_gain: np.ndarray = a @ p @ c.T @ np.linalg.inv(c @ p @ c.T + np.eye(1))
    return kalman_gain


class StateSpaceController:
    """Discrete controller ``u -> v_inv`` with output saturation and anti-windup.

    Parameters
    ----------
    design : Design
        The controller (``ts`` in s, arrays (n, n), (n, m), (1, n), (1, m), inputs named by ``design.inputs``).
    v_limit : float
        Output saturation in V (the dc-bus voltage).
    antiwindup : numpy.ndarray, optional
        Gain ``L`` of shape (n, 1) or (n,); the design's own, else :func:`antiwindup_gain`, if omitted; zeros turn
        anti-windup off.
    backend : {"auto", "python", "numpy"}
    """

    def __init__(self, design: Design, v_limit: float, antiwindup: np.ndarray | None = None,
                 backend: str = "auto") -> None:
        if not (math.isfinite(v_limit) and v_limit > 0):
            raise ValueError(f"v_limit must be a positive number of volts, got {v_limit!r}")
        if backend not in BACKENDS:
            raise ValueError(f"backend must be one of {BACKENDS}, got {backend!r}")
        n, m = design.order, len(design.inputs)
        if antiwindup is None:
            antiwindup = design.antiwindup if design.antiwindup is not None else antiwindup_gain(design)
        gain = np.asarray(antiwindup, dtype=float).reshape(n, 1)
        schedule = design.schedule
        realisations = [("", design.a, design.c)]
        if schedule is not None:
            realisations.append((" of the weak-grid realisation", schedule.a, schedule.c))
        for name, a, c in realisations:
            if n and np.max(np.abs(np.linalg.eigvals(a - gain @ c))) >= 1.0:
                raise ValueError(f"the anti-windup gain leaves A - L C{name} unstable; the state would diverge when "
                                 "saturated")
        self.design = design
        self.v_limit = float(v_limit)
        self.antiwindup = gain
        self.backend = ("numpy" if n >= NUMPY_FROM_ORDER else "python") if backend == "auto" else backend
        self.saturated = False
        self._n, self._m_in = n, m
        self._select = tuple(INPUT_SIGNALS.index(name) for name in design.inputs)
        self._variants = [_Realisation(design.a, design.b, design.c, design.d, gain)]
        self._schedule = schedule
        if schedule is not None:
            self._variants.append(_Realisation(schedule.a, schedule.b, schedule.c, schedule.d, gain))
            self.estimator = GridInductanceEstimator(design.ts, schedule.settings.probe)
            self._two_cos = 2.0 * math.cos(2.0 * math.pi * schedule.settings.probe.f0 * design.ts)
        self._x = [0.0] * n
        self._x_next = [0.0] * n
        # numpy back-end: z = [x, u, dv]; x_next = M z, v = [C D 0] . z
        self._z = np.zeros(n + m + 1)
        self._zx = self._z[:n]
        self._zu = self._z[n : n + m]
        self._next = np.zeros(n)
        self._step = self._step_numpy if self.backend == "numpy" else self._step_python
        self._restart_schedule()

    def _use(self, variant: int) -> None:
        """Run realisation ``variant`` (0: the design's own, 1: the schedule's weak-grid one) from this step on."""
        r = self._variants[variant]
        self._rows, self._c, self._d, self._m, self._out_row = r.rows, r.c, r.d, r.m, r.out_row

    def _restart_schedule(self) -> None:
        self.weak_grid = False  # the grid's class from the estimate
        self.weak_variant = False  # the realisation that runs
        self._reference = (0.0, 0.0)  # r[k-1], r[k-2]
        if self._schedule is not None:
            self.estimator.reset()
        self._use(0)

    @property
    def state(self) -> np.ndarray:
        """A copy of the controller state x, shape (n,)."""
        return np.array(self._zx if self.backend == "numpy" else self._x)

    def reset(self) -> None:
        """Zero the state."""
        self._zx[:] = 0.0
        for i in range(self._n):
            self._x[i] = 0.0
        self.saturated = False
        self._restart_schedule()

    def _applied(self, v: float, forced: float | None) -> float:
        """Return what reaches the bridge: ``v`` saturated to +-v_limit, or another controller's ``forced`` command."""
        if forced is not None:
            return forced
        limit = self.v_limit
        out = limit if v > limit else (-limit if v < -limit else v)
        self.saturated = out != v
        return out

    def _scheduled(self, settings: ScheduleSettings, i_ref: float, i_inv: float, v_pcc: float) -> float:
        """Run the schedule (its ``settings``) for this step; return the reference with the estimator's probe added."""
        estimator = self.estimator
        probe = estimator.probe()  # a_p sin(w_p k Ts) at the k-th step since construction or reset
        estimator.update(i_inv, v_pcc)
        l_th = estimator.l_th_h
        if l_th is not None:
            if l_th > settings.weak_from:
                self.weak_grid = True
            elif l_th < settings.stiff_below:
                self.weak_grid = False
        previous, before = self._reference
        self._reference = (i_ref, previous)
        if self.weak_grid != self.weak_variant and abs(i_ref - self._two_cos * previous + before) >= \
                settings.reference_change:
            self.weak_variant = self.weak_grid
            self._use(int(self.weak_variant))
        return i_ref + probe

    def _inputs(self, i_ref: float, i_inv: float, v_pcc: float) -> list[float]:
        if self._schedule is not None:
            i_ref = self._scheduled(self._schedule.settings, i_ref, i_inv, v_pcc)
        signals = (i_ref - i_inv, i_ref, i_inv, v_pcc)  # INPUT_SIGNALS order
        return [signals[j] for j in self._select]

    def _step_python(self, u: list[float], forced: float | None) -> float:
        x, c, n, m, d = self._x, self._c, self._n, self._m_in, self._d
        v = 0.0
        for j in range(m):
            v += d[j] * u[j]
        for j in range(n):
            v += c[j] * x[j]
        out = self._applied(v, forced)
        dv = out - v
        x_next = self._x_next
        for i, row in enumerate(self._rows):
            s = row[n + m] * dv
            for j in range(m):
                s += row[n + j] * u[j]
            for j in range(n):
                s += row[j] * x[j]
            x_next[i] = s
        self._x, self._x_next = x_next, x
        return out if forced is None else v

    def _step_numpy(self, u: list[float], forced: float | None) -> float:
        z = self._z
        self._zu[:] = u
        z[-1] = 0.0
        v = float(self._out_row.dot(z))
        out = self._applied(v, forced)
        z[-1] = out - v
        np.dot(self._m, z, out=self._next)
        self._zx[:] = self._next
        return out if forced is None else v

    def step(self, i_ref: float, i_inv: float, v_pcc: float = 0.0) -> float:
        """Run one control period; return the saturated command ``v_inv`` in V.

        From the reference and grid current (A) and the PCC voltage (V; read only by designs with a ``v_pcc`` input).
        """
        return self._step(self._inputs(i_ref, i_inv, v_pcc), None)

    def track(self, v_applied: float, i_ref: float, i_inv: float, v_pcc: float = 0.0) -> float:
        """Follow the command ``v_applied`` (V) that another controller put on the bridge (bumpless transfer).

        Returns this controller's own unconstrained command for the step, in V.
        """
        return self._step(self._inputs(i_ref, i_inv, v_pcc), float(v_applied))


class _Realisation:
    """One realisation's matrices in both back-ends' forms: rows of ``[A | B | L]``, C, D; ``[A B L]``, ``[C D 0]``."""

    def __init__(self, a: np.ndarray, b: np.ndarray, c: np.ndarray, d: np.ndarray, gain: np.ndarray) -> None:
        self.rows = [list(map(float, row)) for row in np.hstack([a, b, gain])]
        self.c = [float(v) for v in c[0]]
        self.d = [float(v) for v in d[0]]
        self.m = np.ascontiguousarray(np.hstack([a, b, gain]))
        self.out_row = np.ascontiguousarray(np.concatenate([c[0], d[0], [0.0]]))
