"""Thevenin grid emf: fundamental plus 3rd/5th/7th harmonics, with a sag scale and a settable frequency."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from .parameters import HARMONIC_ORDERS, Harmonic, ParameterError

TWO_PI = 2.0 * math.pi


@dataclass
class GridSource:
    """``v_th(t) = sqrt(2) v_rms scale [sin(theta) + sum_h a_h sin(h theta + phi_h)]`` with ``dtheta/dt = 2 pi f``.

    The phase is accumulated, so a frequency step leaves the waveform continuous.

    Attributes
    ----------
    v_rms : float
        Nominal RMS voltage of the fundamental in V.
    frequency : float
        Grid frequency in Hz.
    scale : float
        Sag/swell factor applied to the whole waveform (1.0 = nominal, 0.8 = 20 % sag).
    harmonics : dict
        Harmonic order -> :class:`Harmonic` (amplitude as a fraction of the fundamental, phase in rad).
    theta : float
        Phase of the fundamental at the current time, in rad, kept in [0, 2 pi).
    """

    v_rms: float
    frequency: float
    scale: float = 1.0
    harmonics: dict[int, Harmonic] = field(default_factory=lambda: {h: Harmonic() for h in HARMONIC_ORDERS})
    theta: float = 0.0

    def __post_init__(self) -> None:
        self.set_frequency(self.frequency)
        self.set_scale(self.scale)

    def set_frequency(self, frequency: float) -> None:
        if not math.isfinite(frequency) or not 1.0 <= frequency <= 1000.0:
            raise ParameterError(f"'grid_frequency' must be in [1, 1000] Hz, got {frequency!r}")
        self.frequency = frequency

    def set_scale(self, scale: float) -> None:
        if not math.isfinite(scale) or not 0.0 <= scale <= 2.0:
            raise ParameterError(f"'grid_voltage_scale' must be in [0, 2], got {scale!r}")
        self.scale = scale

    def set_harmonic(self, order: int, amplitude: float, phase: float) -> None:
        if order not in HARMONIC_ORDERS:
            raise ParameterError(f"harmonic order {order} is not modelled; use one of {HARMONIC_ORDERS}")
        if not math.isfinite(amplitude) or not 0.0 <= amplitude <= 1.0:
            raise ParameterError(f"'harmonic_{order}_amplitude' must be in [0, 1], got {amplitude!r}")
        if not math.isfinite(phase):
            raise ParameterError(f"'harmonic_{order}_phase' must be finite, got {phase!r}")
        self.harmonics[order] = Harmonic(amplitude=amplitude, phase=phase)

    def value(self, delay: float = 0.0) -> float:
        """The emf in V at ``delay`` seconds after the current time (the phase is not advanced)."""
        theta = self.theta + TWO_PI * self.frequency * delay
        v = math.sin(theta)
        for order, harmonic in self.harmonics.items():
            if harmonic.amplitude:
                v += harmonic.amplitude * math.sin(order * theta + harmonic.phase)
        return math.sqrt(2.0) * self.v_rms * self.scale * v

    def advance(self, dt: float) -> None:
        """Move the current time on by ``dt`` seconds."""
        self.theta = (self.theta + TWO_PI * self.frequency * dt) % TWO_PI
