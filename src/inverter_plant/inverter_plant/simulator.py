"""Sampled-data simulation of the VSI plant: exact integration of eqs. (1)-(3) between bridge events.

One call of :meth:`InverterPlant.advance` moves the plant over one control period ``ts``. The bridge turns the
command into constant-voltage sub-intervals (one for the averaged bridge, two pulses and three zero states for
unipolar PWM); the linear model is integrated exactly over them, with the grid emf linear between the period's
two ends (:class:`ExactPropagator`).
"""

from __future__ import annotations

import cmath
import math

import numpy as np

from gfvsi_interfaces.schema import Measurement

from .bridge import BRIDGE_MODELS, saturate, unipolar_pulse
from .grid import GridSource
from .model import INPUTS, OUTPUTS, check_grid_impedance, matrices
from .parameters import ParameterError, SystemParameters
from .sensors import SensorChain


def van_loan(a: np.ndarray, b: np.ndarray, duration: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Exact discretisation over ``duration`` for an input that ramps linearly from ``u0`` to ``u1``.

    ``x(duration) = phi x(0) + gamma0 u0 + gamma1 (u1 - u0)``, from one matrix exponential of the block matrix
    ``[[A T, B T, 0], [0, 0, I], [0, 0, 0]]`` (Van Loan; the same construction as first-order-hold discretisation).
    A constant input is the case ``u1 = u0``, i.e. the zero-order hold.
    """
    n, m = b.shape
    block = np.zeros((n + 2 * m, n + 2 * m))
    block[:n, :n] = a * duration
    block[:n, n : n + m] = b * duration
    block[n : n + m, n + m :] = np.eye(m)
    import scipy.linalg  # here, not at the top: the bag analysis reads the plant's defaults, and scipy takes ~0.7 s

    exponential = scipy.linalg.expm(block)
    return exponential[:n, :n], exponential[:n, n : n + m], exponential[:n, n + m :]


class ExactPropagator:
    """Exact solution of ``dx/dt = A x + B [v_inv, v_th]`` over one control period, for both bridges.

    Over the period the grid emf ``v_th`` is linear in time (given by its values at the two ends).

    The piecewise-linear emf matters: holding it constant over a period would add a sawtooth of about
    ``w0 ts V / 2`` (3 V here) whose current ripple, sampled at the same phase every period, biases the sampled
    fundamental by about 0.2 %. The chord error of a 60 Hz sine over 50 us is below 0.02 V.

    The averaged bridge holds ``v_inv`` over the period: precomputed matrices (:func:`van_loan`). The unipolar
    PWM bridge applies two pulses of ``+-v_dc``, of width ``w`` and centred at ``ts/4`` and ``3 ts/4``
    (:func:`~inverter_plant.bridge.unipolar_intervals`); by superposition its period is the averaged one with
    ``v_inv = 0`` plus the pulses' response, which in the modal form ``A = V diag(lambda) V^-1`` is, per mode,
    ``(exp(3 lambda ts/4) + exp(lambda ts/4)) 2 sinh(lambda w/2) / lambda`` times the mode's input weight:
    one ``sinh`` per mode depends on the command. The model is lossy (``R_f, R_T > 0``), so no eigenvalue is zero.

    Parameters
    ----------
    a : ndarray, shape (n, n)
    b : ndarray, shape (n, 2)
        Input columns for ``v_inv`` and ``v_th``.
    ts : float
        Control period in s.
    """

    def __init__(self, a: np.ndarray, b: np.ndarray, ts: float) -> None:
        self.a = np.asarray(a, dtype=float)
        self.b = np.asarray(b, dtype=float)
        phi, gamma0, gamma1 = van_loan(self.a, self.b, ts)
        # x+ = [phi | gamma0 | gamma1[:, v_th]] @ [x, v_inv, v_th0, v_th1 - v_th0]
        self._period = [
            [*row_phi, *row_g0, row_g1[1]] for row_phi, row_g0, row_g1 in zip(phi, gamma0, gamma1, strict=True)
        ]
        eigenvalues, vectors = np.linalg.eig(self.a)
        weights = np.linalg.solve(vectors, self.b[:, 0])  # the modes' share of v_inv
        placement = np.exp(0.75 * eigenvalues * ts) + np.exp(0.25 * eigenvalues * ts)
        pulses = vectors * (2.0 * weights * placement / eigenvalues)  # column j: state response per sinh of mode j
        self._half_lambda = [complex(v) / 2.0 for v in eigenvalues]
        self._pulses = [[complex(v) for v in row] for row in pulses]

    def period(self, x: list[float], v_inv: float, v_th0: float, v_th1: float) -> list[float]:
        """State after one full control period of constant ``v_inv``.

        The three-state plant (every step of a run) has its dot products written out, summed left to right as the
        general form does: the same numbers, about twice as fast.
        """
        dv_th = v_th1 - v_th0
        if len(x) == 3:
            x0, x1, x2 = x
            return [m0 * x0 + m1 * x1 + m2 * x2 + m3 * v_inv + m4 * v_th0 + m5 * dv_th
                    for m0, m1, m2, m3, m4, m5 in self._period]
        vector = (*x, v_inv, v_th0, dv_th)
        return [sum(m * v for m, v in zip(row, vector, strict=True)) for row in self._period]

    def pwm_period(self, x: list[float], level: float, width: float, v_th0: float, v_th1: float) -> list[float]:
        """State after one period of unipolar PWM: pulses of ``level`` (V) and ``width`` (s) at ``ts/4``, ``3 ts/4``."""
        after = self.period(x, 0.0, v_th0, v_th1)
        if width <= 0.0:
            return after
        s0, s1, s2 = (cmath.sinh(h * width) for h in self._half_lambda)
        return [v + level * (p0 * s0 + p1 * s1 + p2 * s2).real for v, (p0, p1, p2) in zip(after, self._pulses,
                                                                                          strict=True)]

    def span(self, x: list[float], duration: float, v_inv: float, v_th0: float, v_th1: float) -> list[float]:
        """State after one interval of any length, from its matrix exponential (slow: rare paths and checks)."""
        phi, gamma0, gamma1 = van_loan(self.a, self.b, duration)
        u0 = np.array([v_inv, v_th0])
        du = np.array([0.0, v_th1 - v_th0])
        return list(phi @ np.asarray(x) + gamma0 @ u0 + gamma1 @ du)


class InverterPlant:
    """The LCL-filtered H-bridge on a Thevenin grid, advanced one control period at a time.

    Parameters
    ----------
    params : SystemParameters
        Table I values (``load_parameters()``).
    l_th, r_th : float
        Initial Thevenin inductance (H) and resistance (Ohm).
    bridge_model : {'averaged', 'switched'}
    trip_current : float, optional
        Over-current trip level in A; ``params.trip_current`` if omitted.

    Notes
    -----
    After a trip the bridge is blocked until :meth:`reset_trip`: with the gates off, the freewheeling diodes
    clamp ``v_inv`` to ``-v_dc sign(i_l)`` until ``i_l`` reaches zero, after which ``i_l`` stays at zero
    (``|v_c| < v_dc``) and only the capacitor and the grid branch remain.
    """

    def __init__(
        self,
        params: SystemParameters,
        l_th: float = 0.0,
        r_th: float = 0.0,
        bridge_model: str = "averaged",
        trip_current: float | None = None,
    ) -> None:
        self.params = params
        self._ts, self._v_dc = params.ts, params.v_dc
        self.grid = GridSource(params.v_rms, params.f0, harmonics=dict(params.harmonics))
        self.step_index = 0
        self.time_origin = 0.0  # s; > 0 puts a warm-up before t = 0 (step 0 is at t = -time_origin)
        self.tripped = False
        self.trip_reason = ""
        self._x = [0.0, 0.0, 0.0]
        self.sensors = SensorChain(params.sensors, params.ts)
        self.set_bridge_model(bridge_model)
        self.set_trip_current(params.trip_current if trip_current is None else trip_current)
        self.set_grid_impedance(l_th, r_th)

    # -- configuration -------------------------------------------------------------------------------------
    def set_grid_impedance(self, l_th: float, r_th: float) -> None:
        """Change L_Th (H) and R_Th (Ohm); the states carry over, so currents and voltage stay continuous."""
        check_grid_impedance(l_th, r_th)
        a, b, c, d = matrices(self.params, l_th, r_th)
        self.l_th, self.r_th = l_th, r_th
        pcc = OUTPUTS.index("v_pcc")  # the model's output row: v_pcc = c . [i_l, v_c, i_inv] + d v_th
        self._pcc = (*(float(v) for v in c[pcc]), float(d[pcc, INPUTS.index("v_th")]))
        self._full = ExactPropagator(a, b, self.params.ts)
        # Bridge blocked and i_l = 0: states (v_c, i_inv) with the grid emf as the only input.
        blocked_input = np.column_stack([np.zeros(2), b[1:, 1]])
        self._blocked = ExactPropagator(a[1:, 1:], blocked_input, self.params.ts)

    def set_bridge_model(self, bridge_model: str) -> None:
        """Select the bridge model (one of ``BRIDGE_MODELS``) for the following steps."""
        if bridge_model not in BRIDGE_MODELS:
            raise ParameterError(f"'bridge_model' must be one of {BRIDGE_MODELS}, got {bridge_model!r}")
        self.bridge_model = bridge_model
        self._switched = bridge_model == "switched"

    def set_trip_current(self, trip_current: float) -> None:
        """Set the over-current trip level on ``|i_l|`` and ``|i_inv|`` (A, > 0)."""
        if not math.isfinite(trip_current) or trip_current <= 0.0:
            raise ParameterError(f"'trip_current' must be a positive number of amperes, got {trip_current!r}")
        self.trip_current = trip_current

    @property
    def state(self) -> tuple[float, float, float]:
        """``(i_l, v_c, i_inv)`` in A, V, A."""
        return (self._x[0], self._x[1], self._x[2])

    @state.setter
    def state(self, value: tuple[float, float, float]) -> None:
        self._x = [float(v) for v in value]

    @property
    def time(self) -> float:
        """Simulation time of the current sample, s: ``step_index ts - time_origin``."""
        return self.step_index * self._ts - self.time_origin

    # -- protection ----------------------------------------------------------------------------------------
    def trip(self, reason: str) -> None:
        """Block the bridge (the first reason is kept)."""
        if not self.tripped:
            self.tripped = True
            self.trip_reason = reason

    def reset_trip(self) -> None:
        """Clear the trip and its reason, so the bridge follows the commands again."""
        self.tripped = False
        self.trip_reason = ""

    # -- simulation ----------------------------------------------------------------------------------------
    def measure(self) -> Measurement:
        """Return the samples at the current time ``t_k = k ts``, once per step.

        ``i_inv``, ``v_pcc``, ``i_l``, ``v_c`` are what the system file's sensors read (:mod:`.sensors`; exact
        without them); ``v_th``, ``l_th``, ``r_th`` and :attr:`state` are the plant's truth.
        """
        i_l, v_c, i_inv = self._x
        v_th = self.grid.value()
        c_l, c_c, c_i, d_th = self._pcc
        v_pcc = c_l * i_l + c_c * v_c + c_i * i_inv + d_th * v_th
        if self.sensors.active:
            sensed = self.sensors.sense({"i_inv": i_inv, "v_pcc": v_pcc, "i_l": i_l, "v_c": v_c})
            i_inv, v_pcc, i_l, v_c = sensed["i_inv"], sensed["v_pcc"], sensed["i_l"], sensed["v_c"]
        return Measurement(
            self.step_index, self.time, i_inv, v_pcc, i_l, v_c, v_th, self.l_th, self.r_th, self.tripped
        )

    def advance(self, v_command: float) -> None:
        """Apply ``v_command`` (V, saturated to +-v_dc by the bridge) over ``[t_k, t_k + ts)`` and move to k + 1.

        The command is ignored while tripped. The one-sample computation delay of a digital controller is the
        caller's business (see :func:`inverter_plant.closed_loop.simulate`).
        """
        ts, v_dc, grid = self._ts, self._v_dc, self.grid
        v_th0, v_th1 = grid.value(), grid.value(ts)
        if self.tripped:
            self._advance_blocked(ts, v_th0, v_th1)
        elif self._switched:
            level, width = unipolar_pulse(v_command, v_dc, ts)
            self._x = self._full.pwm_period(self._x, level, width, v_th0, v_th1)
        else:
            self._x = self._full.period(self._x, saturate(v_command, v_dc), v_th0, v_th1)
        grid.advance(ts)
        self.step_index += 1
        peak = max(abs(self._x[0]), abs(self._x[2]))
        if peak > self.trip_current and not self.tripped:
            self.trip(
                f"over-current: |i| = {peak:.1f} A > trip_current {self.trip_current:.1f} A at step {self.step_index}"
            )

    def _advance_blocked(self, ts: float, v_th0: float, v_th1: float) -> None:
        i_l = self._x[0]
        if i_l != 0.0:
            clamp = -math.copysign(self.params.v_dc, i_l)  # the diodes conduct against the current
            after = self._full.period(self._x, clamp, v_th0, v_th1)
            if math.copysign(1.0, after[0]) == math.copysign(1.0, i_l):
                self._x = after
                return
            start = list(self._x)
            slope = (v_th1 - v_th0) / ts

            def i_l_at(tau: float) -> float:
                return self._full.span(start, tau, clamp, v_th0, v_th0 + slope * tau)[0]

            import scipy.optimize  # here, not at the top: as scipy.linalg above (loaded once, then a look-up)

            zero_at = scipy.optimize.brentq(i_l_at, 0.0, ts, xtol=1e-13)
            self._x = self._full.span(start, zero_at, clamp, v_th0, v_th0 + slope * zero_at)
            reduced = self._blocked.span(self._x[1:], ts - zero_at, 0.0, v_th0 + slope * zero_at, v_th1)
        else:
            reduced = self._blocked.period(self._x[1:], 0.0, v_th0, v_th1)
        self._x = [0.0, reduced[0], reduced[1]]
