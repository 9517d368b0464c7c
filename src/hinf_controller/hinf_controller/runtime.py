"""Runtime discrete state-space current controller (the H-infinity design), with anti-windup and bumpless tracking.

Per step, from the samples of step k::

    e     = i_ref - i_inv
    v     = C x + D e
    v_inv = clip(v, -v_limit, v_limit)
    x    <- A x + B e + L (v_inv - v)

Anti-windup is the observer form of back-calculation (Astrom & Rundqwist; Hanus' conditioning technique is the case
``L = B / D``): the saturated output is fed back into the state update, so while saturated the state follows the
stable dynamics ``A - L C`` driven by the realised output instead of integrating an error the actuator cannot remove.
``L`` defaults to :func:`antiwindup_gain`. :meth:`StateSpaceController.track` uses the same update with another
controller's command in place of the clipped output, so an inactive controller stays ready for a bumpless swap.

Two interchangeable back-ends compute the step without allocating arrays: plain Python floats (lists of rows) and
numpy with preallocated buffers and ``out=``; ``backend="auto"`` picks floats for small orders and numpy above
:data:`NUMPY_FROM_ORDER`, the break-even measured by :func:`hinf_controller.bench.bench_runtime`.
"""

from __future__ import annotations

import math

import numpy as np
import scipy.linalg

from .design_file import Design

NUMPY_FROM_ORDER = 2  # bench_runtime(): numpy out= is as fast at order 2 and ~4x faster at order 11
BACKENDS = ("auto", "python", "numpy")


def antiwindup_gain(design: Design, hanus_radius: float = 0.999) -> np.ndarray:
    """Anti-windup gain ``L`` (n x 1) such that ``A - L C`` is stable.

    Hanus conditioning ``L = B / D`` when ``D != 0`` and the controller's zeros (``eig(A - B C / D)``) lie within
    ``hanus_radius``; otherwise the steady-state Kalman predictor gain for ``(A, C)`` with process noise ``B B^T + I``
    and unit output noise (a discrete Riccati solution, stable whenever ``(C, A)`` is detectable).
    """
    a, b, c, d = design.a, design.b, design.c, float(design.d[0, 0])
    if design.order == 0:
        return np.zeros((0, 1))
    if d != 0.0:
        gain = b / d
        if np.max(np.abs(np.linalg.eigvals(a - gain @ c))) < hanus_radius:
            return gain
    process = b @ b.T + np.eye(design.order)
    p = scipy.linalg.solve_discrete_are(a.T, c.T, process, np.eye(1))
    return a @ p @ c.T @ np.linalg.inv(c @ p @ c.T + np.eye(1))


class StateSpaceController:
    """Discrete SISO controller ``e -> v_inv`` with output saturation and anti-windup.

    Parameters
    ----------
    design : Design
        The controller (``ts`` in s, arrays (n, n), (n, 1), (1, n), (1, 1)).
    v_limit : float
        Output saturation in V (the dc-bus voltage).
    antiwindup : numpy.ndarray, optional
        Gain ``L`` of shape (n, 1) or (n,); :func:`antiwindup_gain` if omitted; zeros turn anti-windup off.
    backend : {"auto", "python", "numpy"}
    """

    def __init__(self, design: Design, v_limit: float, antiwindup: np.ndarray | None = None,
                 backend: str = "auto") -> None:
        if not (math.isfinite(v_limit) and v_limit > 0):
            raise ValueError(f"v_limit must be a positive number of volts, got {v_limit!r}")
        if backend not in BACKENDS:
            raise ValueError(f"backend must be one of {BACKENDS}, got {backend!r}")
        n = design.order
        gain = antiwindup_gain(design) if antiwindup is None else np.asarray(antiwindup, dtype=float).reshape(n, 1)
        if n and np.max(np.abs(np.linalg.eigvals(design.a - gain @ design.c))) >= 1.0:
            raise ValueError("the anti-windup gain leaves A - L C unstable; the state would diverge when saturated")
        self.design = design
        self.v_limit = float(v_limit)
        self.antiwindup = gain
        self.backend = ("numpy" if n >= NUMPY_FROM_ORDER else "python") if backend == "auto" else backend
        self.saturated = False
        self._n = n
        self._d = float(design.d[0, 0])
        # python back-end: rows of [A | B | L] acting on [x, e, dv]
        self._rows = [list(map(float, row)) for row in np.hstack([design.a, design.b, gain])]
        self._c = [float(v) for v in design.c[0]]
        self._x = [0.0] * n
        self._x_next = [0.0] * n
        # numpy back-end: z = [x, e, dv]; x_next = M z, v = c . x + d e
        self._m = np.ascontiguousarray(np.hstack([design.a, design.b, gain]))
        self._c_row = np.ascontiguousarray(design.c[0])
        self._z = np.zeros(n + 2)
        self._zx = self._z[:n]
        self._next = np.zeros(n)
        self._step = self._step_numpy if self.backend == "numpy" else self._step_python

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

    def _applied(self, v: float, forced: float | None) -> float:
        """What reaches the bridge: ``v`` saturated to +-v_limit, or the other controller's ``forced`` command."""
        if forced is not None:
            return forced
        limit = self.v_limit
        out = limit if v > limit else (-limit if v < -limit else v)
        self.saturated = out != v
        return out

    def _step_python(self, e: float, forced: float | None) -> float:
        x, c, n = self._x, self._c, self._n
        v = self._d * e
        for j in range(n):
            v += c[j] * x[j]
        out = self._applied(v, forced)
        dv = out - v
        x_next = self._x_next
        for i, row in enumerate(self._rows):
            s = row[n] * e + row[n + 1] * dv
            for j in range(n):
                s += row[j] * x[j]
            x_next[i] = s
        self._x, self._x_next = x_next, x
        return out if forced is None else v

    def _step_numpy(self, e: float, forced: float | None) -> float:
        z = self._z
        v = self._d * e + float(self._c_row.dot(self._zx))
        out = self._applied(v, forced)
        n = self._n
        z[n] = e
        z[n + 1] = out - v
        np.dot(self._m, z, out=self._next)
        self._zx[:] = self._next
        return out if forced is None else v

    def step(self, i_ref: float, i_inv: float) -> float:
        """One control period: the saturated command ``v_inv`` in V from reference and grid current in A."""
        return self._step(i_ref - i_inv, None)

    def track(self, v_applied: float, i_ref: float, i_inv: float) -> float:
        """Follow the command ``v_applied`` (V) that another controller put on the bridge (bumpless transfer).

        Returns this controller's own unconstrained command for the step, in V.
        """
        return self._step(i_ref - i_inv, float(v_applied))
