"""Thevenin grid emf: fundamental plus 3rd/5th/7th harmonics, with a sag scale and a settable frequency."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from .parameters import HARMONIC_ORDERS, Harmonic, ParameterError

TWO_PI = 2.0 * math.pi
# Valid ranges of the settable grid quantities, inclusive; the plant node declares them as its parameter ranges.
FREQUENCY_RANGE_HZ = (1.0, 1000.0)
SCALE_RANGE = (0.0, 2.0)
HARMONIC_AMPLITUDE_RANGE = (0.0, 1.0)  # fraction of the fundamental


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
        """Check the initial frequency and scale as the setters do."""
        self.set_frequency(self.frequency)
        self.set_scale(self.scale)

    def set_frequency(self, frequency: float) -> None:
        """Set the grid frequency (Hz); :class:`ParameterError` unless finite and in ``FREQUENCY_RANGE_HZ``."""
        low, high = FREQUENCY_RANGE_HZ
        if not math.isfinite(frequency) or not low <= frequency <= high:
            raise ParameterError(f"'grid_frequency' must be in [{low:g}, {high:g}] Hz, got {frequency!r}")
        self.frequency = frequency

    def set_scale(self, scale: float) -> None:
        """Set the sag/swell factor; :class:`ParameterError` unless finite and in ``SCALE_RANGE``."""
        low, high = SCALE_RANGE
        if not math.isfinite(scale) or not low <= scale <= high:
            raise ParameterError(f"'grid_voltage_scale' must be in [{low:g}, {high:g}], got {scale!r}")
        self.scale = scale

    def set_harmonic(self, order: int, amplitude: float, phase: float) -> None:
        """Set harmonic ``order``: amplitude (fraction of the fundamental) and phase (rad); checked like the rest."""
        if order not in HARMONIC_ORDERS:
            raise ParameterError(f"harmonic order {order} is not modelled; use one of {HARMONIC_ORDERS}")
        low, high = HARMONIC_AMPLITUDE_RANGE
        if not math.isfinite(amplitude) or not low <= amplitude <= high:
            raise ParameterError(f"'harmonic_{order}_amplitude' must be in [{low:g}, {high:g}], got {amplitude!r}")
        if not math.isfinite(phase):
            raise ParameterError(f"'harmonic_{order}_phase' must be finite, got {phase!r}")
        self.harmonics[order] = Harmonic(amplitude=amplitude, phase=phase)

    def value(self, delay: float = 0.0) -> float:
        """Return the emf in V at ``delay`` seconds after the current time (the phase is not advanced)."""
        theta = self.theta + TWO_PI * self.frequency * delay
        v = math.sin(theta)
        for order, harmonic in self.harmonics.items():
            if harmonic.amplitude:
                v += harmonic.amplitude * math.sin(order * theta + harmonic.phase)
        return math.sqrt(2.0) * self.v_rms * self.scale * v

    def advance(self, dt: float) -> None:
        """Move the current time on by ``dt`` seconds."""
        self.theta = (self.theta + TWO_PI * self.frequency * dt) % TWO_PI
