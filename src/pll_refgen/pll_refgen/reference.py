"""Current reference from the P/Q set-points and the PLL outputs (paper, "Reference Generation Block").

The paper's equation

    i_ref(t) = sqrt(2) sqrt(P_ref^2 + Q_ref^2) / V * sin(theta - atan(Q_ref / P_ref))

is evaluated with ``atan2(Q_ref, P_ref)``, which is the same for ``P_ref > 0`` and stays right for ``P_ref <= 0``
(``P_ref = 0``, absorbing power).  A positive ``Q_ref`` makes the current lag the voltage (reactive power
supplied).  ``P_ref = Q_ref = 0`` gives ``i_ref = 0``.

Step-ahead convention (the graph's timing, README "The plant node"): the reference for step ``k + 1`` is made from
the PLL outputs of step ``k``, with the phase advanced by one sample, ``theta_k + 2 pi f_k Ts``.
:meth:`ReferenceGenerator.i_ref_next` does exactly this, so the controller never waits for the PLL.
"""

from __future__ import annotations

import math

from inverter_plant import SystemParameters, load_parameters

from .config import ReferenceSettings

TWO_PI = 2.0 * math.pi
SQRT2 = math.sqrt(2.0)

# Relative slack on the current limit so that a set-point of exactly the limit (e.g. 150 % of rating written as
# 1.5*P, 1.5*Q) is not rejected by the last bit of floating-point rounding.
_LIMIT_ROUNDING = 1e-9


class SetpointError(ValueError):
    """A P/Q set-point is not finite or needs more current than the limit; the message gives value and limit."""


def current_reference(p_ref: float, q_ref: float, theta: float, v_rms: float) -> float:
    """Return the paper's ``i_ref`` in A, without limits or floors (the plain equation, for checks and plots).

    Parameters
    ----------
    p_ref : float
        Active-power set-point in W.
    q_ref : float
        Reactive-power set-point in var (> 0: current lags the voltage).
    theta : float
        Phase of the voltage in rad (``v = v_rms sqrt(2) sin(theta)``).
    v_rms : float
        RMS voltage in V (> 0).
    """
    return SQRT2 * math.hypot(p_ref, q_ref) / v_rms * math.sin(theta - math.atan2(q_ref, p_ref))


class ReferenceGenerator:
    """Holds the P/Q set-point, validates it against the current limit, and makes ``i_ref`` per step.

    Parameters
    ----------
    params : inverter_plant.SystemParameters, optional
        Rated values (``v_rms``, ``s_rated`` -> ``i_rated_peak``, ``ts``); ``inverter_plant.load_parameters()``
        if omitted.
    settings : ReferenceSettings, optional
        ``current_limit_pu`` and ``v_floor_pu`` (``load_config().reference``); the shipped defaults if omitted.

    Notes
    -----
    The limit applies to the set-point: ``sqrt(2) |S| / v_nominal <= current_limit_pu * i_rated_peak``, checked
    when the set-point is set; nothing is clipped afterwards.  At run time the amplitude is
    ``sqrt(2) |S| / max(V, v_floor)``, so it exceeds the nominal-voltage amplitude during a sag (as the paper's
    CASE-1, 150 % at 0.8 pu, needs) and is bounded by ``i_limit * v_nominal / v_floor``.
    """

    def __init__(self, params: SystemParameters | None = None, settings: ReferenceSettings | None = None) -> None:
        params = params if params is not None else load_parameters()
        settings = settings if settings is not None else ReferenceSettings()
        if not (math.isfinite(settings.current_limit_pu) and settings.current_limit_pu > 0.0):
            raise ValueError(f"current_limit_pu must be a finite value > 0, got {settings.current_limit_pu!r}")
        if not (math.isfinite(settings.v_floor_pu) and 0.0 < settings.v_floor_pu <= 1.0):
            raise ValueError(f"v_floor_pu must be in (0, 1], got {settings.v_floor_pu!r}")
        self.ts = params.ts
        self.v_nominal = params.v_rms
        self.i_rated_peak = params.i_rated_peak
        self.current_limit_pu = settings.current_limit_pu
        self.i_limit = settings.current_limit_pu * params.i_rated_peak
        self.v_floor = settings.v_floor_pu * params.v_rms
        self._two_pi_ts = TWO_PI * params.ts
        self.set_power(0.0, 0.0)

    def check_power(self, p_ref: float, q_ref: float) -> float:
        """Validate a set-point without applying it.

        Parameters
        ----------
        p_ref : float
            Active power in W.
        q_ref : float
            Reactive power in var.

        Returns
        -------
        float
            The current amplitude (A, peak) the set-point needs at nominal voltage.

        Raises
        ------
        SetpointError
            If a value is not finite, or the amplitude exceeds :attr:`i_limit`.
        """
        for name, value in (("p_ref", p_ref), ("q_ref", q_ref)):
            if not math.isfinite(value):
                raise SetpointError(f"'{name}' must be finite, got {value!r}")
        amplitude = SQRT2 * math.hypot(p_ref, q_ref) / self.v_nominal
        if amplitude > self.i_limit * (1.0 + _LIMIT_ROUNDING):
            s_max = self.i_limit * self.v_nominal / SQRT2
            raise SetpointError(
                f"set-point p_ref={p_ref:g} W, q_ref={q_ref:g} var needs a current amplitude of {amplitude:.4g} A at "
                f"the nominal {self.v_nominal:g} V, beyond the limit {self.i_limit:.4g} A ({self.current_limit_pu:g} x "
                f"rated peak {self.i_rated_peak:.4g} A); keep sqrt(p_ref^2 + q_ref^2) <= {s_max:.6g} VA or raise "
                "reference.current_limit_pu"
            )
        return amplitude

    def set_power(self, p_ref: float, q_ref: float) -> None:
        """Validate (see :meth:`check_power`) and apply a set-point: ``p_ref`` in W, ``q_ref`` in var.

        A rejected set-point leaves the previous one in force.
        """
        amplitude = self.check_power(p_ref, q_ref)
        self.p_ref = float(p_ref)
        self.q_ref = float(q_ref)
        self.amplitude_nominal = amplitude
        self.phase_lag = math.atan2(q_ref, p_ref)
        self._sqrt2_s = SQRT2 * math.hypot(p_ref, q_ref)

    def amplitude(self, v_rms: float) -> float:
        """Return the current amplitude in A (peak) at the RMS voltage ``v_rms`` (V), with the voltage floor applied."""
        return self._sqrt2_s / (v_rms if v_rms > self.v_floor else self.v_floor)

    def i_ref(self, theta: float, v_rms: float) -> float:
        """``i_ref`` in A for the sample whose phase is ``theta`` (rad) and RMS voltage ``v_rms`` (V)."""
        return self._sqrt2_s / (v_rms if v_rms > self.v_floor else self.v_floor) * math.sin(theta - self.phase_lag)

    def theta_next(self, theta: float, freq: float) -> float:
        """Return the phase of the next sample in rad, in [0, 2 pi): ``theta + 2 pi freq Ts`` (``freq`` in Hz)."""
        return (theta + self._two_pi_ts * freq) % TWO_PI

    def i_ref_next(self, theta: float, v_rms: float, freq: float) -> float:
        """``i_ref`` in A for step ``k + 1`` from the PLL outputs of step ``k``.

        Parameters
        ----------
        theta : float
            PLL phase of step ``k`` in rad.
        v_rms : float
            PLL RMS voltage of step ``k`` in V.
        freq : float
            PLL frequency of step ``k`` in Hz; the phase is advanced by ``2 pi freq Ts``.
        """
        v = v_rms if v_rms > self.v_floor else self.v_floor
        return self._sqrt2_s / v * math.sin(theta + self._two_pi_ts * freq - self.phase_lag)
