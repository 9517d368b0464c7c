"""Runtime discrete state-space current controller (the H-infinity design), with anti-windup and bumpless tracking.

Per step, from the samples of step k, with ``u`` the design's named inputs (``e = i_ref - i_inv``, ``i_ref``,
``i_inv``, ``v_pcc``; a 1-DOF design reads ``e`` alone)::

    v     = C x + D u                    (compute: the unsaturated command)
    v_inv = clip(v, -V_dc, V_dc)         (gfvsi_common.controller.apply_step), or another controller's command
    x    <- A x + B u + L (v_inv - v)    (update: with the command the bridge got)

Anti-windup is the observer form of back-calculation (Astrom & Rundqwist; Hanus' conditioning technique is the case
``L = B / D``): the saturated output is fed back into the state update, so while saturated the state follows the
stable dynamics ``A - L C`` driven by the realised output instead of integrating an error the actuator cannot remove.
``L`` is the design file's ``antiwindup`` when it has one (a design whose state holds the applied command, e.g.
an observer, needs exactly that column), else :func:`antiwindup_gain`. An inactive controller gets the same update
with the active controller's command in place of the clipped output, so it stays ready for a bumpless swap.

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

from gfvsi_common.controller import Sensed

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
    """Discrete controller ``u -> v_inv`` with anti-windup, on :mod:`gfvsi_common.controller`'s protocol.

    :meth:`compute` returns the unsaturated ``v = C x + D u`` of a step and changes nothing (the step's schedule
    decision and estimator update are held as pending); :meth:`update` commits them and ``x <- A x + B u + L
    (v_applied - v)`` with the command the bridge got (the clip to +-V_dc, or another controller's).

    Parameters
    ----------
    design : Design
        The controller (``ts`` in s, arrays (n, n), (n, m), (1, n), (1, m), inputs named by ``design.inputs``).
    antiwindup : numpy.ndarray, optional
        Gain ``L`` of shape (n, 1) or (n,); the design's own, else :func:`antiwindup_gain`, if omitted; zeros turn
        anti-windup off.
    backend : {"auto", "python", "numpy"}
    """

    def __init__(self, design: Design, antiwindup: np.ndarray | None = None, backend: str = "auto") -> None:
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
        self.design_box = design.design_box
        self.inputs = self.sensed_inputs(design)
        self.antiwindup = gain
        self.backend = ("numpy" if n >= NUMPY_FROM_ORDER else "python") if backend == "auto" else backend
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
        self._output = self._output_numpy if self.backend == "numpy" else self._output_python
        self._advance = self._advance_numpy if self.backend == "numpy" else self._advance_python
        self._pending: Sensed | None = None  # the step computed and not yet committed, with:
        self._v = 0.0  # its command (V)
        self._u: list[float] = []  # its inputs
        self._next_running = self._variants[0]  # the realisation that computed it
        self._next_grid = self._next_variant = False  # the grid's class and the realisation from it on
        self._notice: str | None = None
        self._restart_schedule()

    @staticmethod
    def sensed_inputs(design: Design) -> tuple[str, ...]:
        """Return the :class:`~gfvsi_common.controller.Sensed` fields ``design``'s inputs are made of."""
        return tuple(dict.fromkeys(field for name in design.inputs
                                   for field in (("i_ref", "i_inv") if name == "e" else (name,))))

    def _restart_schedule(self) -> None:
        self.weak_grid = False  # the grid's class from the estimate
        self.weak_variant = False  # the realisation that runs
        self._reference = (0.0, 0.0)  # r[k-1], r[k-2]
        if self._schedule is not None:
            self.estimator.reset()
        self._running = self._variants[0]

    @property
    def state(self) -> np.ndarray:
        """A copy of the controller state x, shape (n,)."""
        return np.array(self._zx if self.backend == "numpy" else self._x)

    def reset(self) -> None:
        """Zero the state, restart the schedule and forget a step computed but not committed."""
        self._zx[:] = 0.0
        for i in range(self._n):
            self._x[i] = 0.0
        self._pending = None
        self._notice = None
        self._restart_schedule()

    def _scheduled(self, settings: ScheduleSettings, i_ref: float, i_inv: float, v_pcc: float) -> float:
        """Compute the schedule's step (its ``settings``) without taking it; return the reference with the probe.

        The grid's class and the realisation to run from this step are held for :meth:`update`.
        """
        estimator = self.estimator
        probe = estimator.probe()  # a_p sin(w_p k Ts) at the k-th step since construction or reset
        l_th = estimator.pending(i_inv, v_pcc)
        weak_grid = self.weak_grid
        if l_th is not None:
            if l_th > settings.weak_from:
                weak_grid = True
            elif l_th < settings.stiff_below:
                weak_grid = False
        previous, before = self._reference
        weak_variant = self.weak_variant
        if weak_grid != weak_variant and abs(i_ref - self._two_cos * previous + before) >= settings.reference_change:
            weak_variant = weak_grid
        self._next_grid, self._next_variant = weak_grid, weak_variant
        return i_ref + probe

    def compute(self, sensed: Sensed) -> float:
        """Return the unsaturated command ``v`` (V) of this step; changes no state (the step is held as pending)."""
        if sensed is self._pending:
            return self._v
        i_ref, i_inv = sensed.i_ref, sensed.i_inv
        running = self._running
        if self._schedule is not None:
            i_ref = self._scheduled(self._schedule.settings, i_ref, i_inv, sensed.v_pcc)
            running = self._variants[self._next_variant]
        signals = (i_ref - i_inv, i_ref, i_inv, sensed.v_pcc)  # INPUT_SIGNALS order
        u = [signals[j] for j in self._select]
        self._v = self._output(running, u)
        self._pending, self._u, self._next_running = sensed, u, running
        return self._v

    def update(self, v_applied: float) -> None:
        """Commit the step last computed with the command ``v_applied`` (V) that reached the bridge.

        Raises
        ------
        RuntimeError
            No step was computed since the last update or reset.
        """
        sensed = self._pending
        if sensed is None:
            raise RuntimeError("update() without compute(): there is no step to commit")
        self._pending = None
        if self._schedule is not None:
            self.estimator.commit()
            self.weak_grid = self._next_grid
            self._reference = (sensed.i_ref, self._reference[0])
            switched = self._next_variant != self.weak_variant
            self.weak_variant = self._next_variant
            self._running = self._next_running
            self._notice = switch_notice(self.weak_variant, self.estimator.l_th_h) if switched else None
        self._advance(self._next_running, self._u, v_applied - self._v)

    def notice(self) -> str | None:
        """Say so once the step just committed changed the running realisation (with the L_Th estimate)."""
        return self._notice

    def _output_python(self, r: _Realisation, u: list[float]) -> float:
        x, c, n, m, d = self._x, r.c, self._n, self._m_in, r.d
        v = 0.0
        for j in range(m):
            v += d[j] * u[j]
        for j in range(n):
            v += c[j] * x[j]
        return v

    def _advance_python(self, r: _Realisation, u: list[float], dv: float) -> None:
        x, n, m = self._x, self._n, self._m_in
        x_next = self._x_next
        for i, row in enumerate(r.rows):
            s = row[n + m] * dv
            for j in range(m):
                s += row[n + j] * u[j]
            for j in range(n):
                s += row[j] * x[j]
            x_next[i] = s
        self._x, self._x_next = x_next, x

    def _output_numpy(self, r: _Realisation, u: list[float]) -> float:
        z = self._z
        self._zu[:] = u  # scratch, left holding the pending step's u for _advance_numpy
        z[-1] = 0.0
        return float(r.out_row.dot(z))

    def _advance_numpy(self, r: _Realisation, u: list[float], dv: float) -> None:
        z = self._z  # its u part: the pending step's, as compute left it
        z[-1] = dv
        np.dot(r.m, z, out=self._next)
        self._zx[:] = self._next


def switch_notice(weak_variant: bool, l_th: float | None) -> str:
    """Return the log line of a change of the running realisation to ``weak_variant``, with the L_Th estimate (H)."""
    estimate = "none" if l_th is None else f"{l_th * 1e3:.2f} mH"  # none only after a reset
    return f"{'weak' if weak_variant else 'stiff'}-grid feed-forward from here (L_Th estimate {estimate})"


class _Realisation:
    """One realisation's matrices in both back-ends' forms: rows of ``[A | B | L]``, C, D; ``[A B L]``, ``[C D 0]``."""

    def __init__(self, a: np.ndarray, b: np.ndarray, c: np.ndarray, d: np.ndarray, gain: np.ndarray) -> None:
        self.rows = [list(map(float, row)) for row in np.hstack([a, b, gain])]
        self.c = [float(v) for v in c[0]]
        self.d = [float(v) for v in d[0]]
        self.m = np.ascontiguousarray(np.hstack([a, b, gain]))
        self.out_row = np.ascontiguousarray(np.concatenate([c[0], d[0], [0.0]]))
