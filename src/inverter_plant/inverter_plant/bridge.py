"""H-bridge models: the averaged bridge and unipolar sinusoidal PWM with a symmetric triangular carrier.

The averaged bridge applies the saturated command over the whole switching period ``ts``; unipolar PWM turns it
into constant-voltage sub-intervals ``((duration, v_inv), ...)``, two pulses at fixed centres, which the plant
integrates in closed form.
"""

from __future__ import annotations

BRIDGE_MODELS = ("averaged", "switched")


def saturate(v_command: float, v_dc: float) -> float:
    """Clip the command to what the bridge can produce, ``[-v_dc, v_dc]`` (V)."""
    return max(-v_dc, min(v_dc, v_command))


def unipolar_intervals(v_command: float, v_dc: float, ts: float) -> tuple[tuple[float, float], ...]:
    """Unipolar SPWM, regular sampled: the sub-intervals of one carrier period.

    Leg A switches on while the carrier is below ``m = v_command / v_dc``, leg B while it is below ``-m``; the
    carrier falls from +1 at the start of the period to -1 at its middle and rises back to +1 at its end.
    The bridge output ``v_dc (S_A - S_B)`` then has two pulses of width ``|m| ts / 2`` placed symmetrically around
    the middle of the period, so its average is ``m v_dc`` and its ripple is at twice the carrier frequency.

    Returns
    -------
    tuple of (duration in s, v_inv in V)
        Five intervals ``0, +-v_dc, 0, +-v_dc, 0`` whose durations sum to ``ts`` (zero-length ones are kept so the
        pattern always has the same shape).
    """
    level, pulse = unipolar_pulse(v_command, v_dc, ts)
    edge = 0.25 * ts - 0.5 * pulse  # zero state at each end of the period
    middle = ts - 2.0 * edge - 2.0 * pulse  # both legs on: zero state around the carrier valley
    return ((edge, 0.0), (pulse, level), (middle, 0.0), (pulse, level), (edge, 0.0))


def unipolar_pulse(v_command: float, v_dc: float, ts: float) -> tuple[float, float]:
    """Level (V, ``+-v_dc``) and width (s, ``|m| ts / 2``) of each of the two pulses of :func:`unipolar_intervals`.

    The pulses are centred at ``ts / 4`` and ``3 ts / 4`` whatever the command, which is what lets the plant
    integrate a PWM period in closed form (:meth:`inverter_plant.simulator.ExactPropagator.pwm_period`).
    """
    m = saturate(v_command, v_dc) / v_dc
    return (v_dc if m >= 0.0 else -v_dc), 0.5 * ts * abs(m)


