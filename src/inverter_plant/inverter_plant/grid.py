"""Thevenin grid emf: fundamental plus 3rd/5th/7th harmonics, with a sag scale and a settable frequency."""

from __future__ import annotations

import math
from collections.abc import Mapping
from types import MappingProxyType

from .parameters import HARMONIC_ORDERS, Harmonic, ParameterError

TWO_PI = 2.0 * math.pi
# Valid ranges of the settable grid quantities, inclusive; the plant node declares them as its parameter ranges.
FREQUENCY_RANGE_HZ = (1.0, 1000.0)
SCALE_RANGE = (0.0, 2.0)
HARMONIC_AMPLITUDE_RANGE = (0.0, 1.0)  # fraction of the fundamental


class GridSource:
    """``v_th(t) = sqrt(2) v_rms scale [sin(theta) + sum_h a_h sin(h theta + phi_h)]`` with ``dtheta/dt = 2 pi f``.

    The phase is accumulated, so a frequency step leaves the waveform continuous. The emf at the current time is
    kept, and so is the last value asked ahead of it, which :meth:`advance` by the same interval takes over: a plant
    step evaluates the waveform once, not three times. Every setter refreshes both.

    Parameters
    ----------
    v_rms : float
        Nominal RMS voltage of the fundamental in V.
    frequency : float
        Grid frequency in Hz.
    scale : float
        Sag/swell factor applied to the whole waveform (1.0 = nominal, 0.8 = 20 % sag).
    harmonics : mapping, optional
        Harmonic order -> :class:`Harmonic` (amplitude as a fraction of the fundamental, phase in rad); orders left
        out are zero.
    theta : float
        Phase of the fundamental at the current time, in rad.
    """

    _now: float  # the emf at the current time (V)
    _ahead: tuple[float, float]  # (delay (s), the emf that far ahead (V)), the last value asked ahead

    def __init__(self, v_rms: float, frequency: float, scale: float = 1.0,
                 harmonics: Mapping[int, Harmonic] | None = None, theta: float = 0.0) -> None:
        self.v_rms = float(v_rms)
        self._frequency = 0.0
        self._scale = 1.0
        self._harmonics = {order: Harmonic() for order in HARMONIC_ORDERS}
        self._theta = float(theta) % TWO_PI
        for order, harmonic in (harmonics or {}).items():
            self.set_harmonic(order, harmonic.amplitude, harmonic.phase)
        self.set_frequency(frequency)
        self.set_scale(scale)

    @property
    def frequency(self) -> float:
        """Grid frequency in Hz (:meth:`set_frequency`)."""
        return self._frequency

    @property
    def scale(self) -> float:
        """Sag/swell factor (:meth:`set_scale`)."""
        return self._scale

    @property
    def harmonics(self) -> Mapping[int, Harmonic]:
        """Harmonic order -> :class:`Harmonic`, read-only (:meth:`set_harmonic`)."""
        return MappingProxyType(self._harmonics)

    @property
    def theta(self) -> float:
        """Phase of the fundamental at the current time, rad, in [0, 2 pi)."""
        return self._theta

    def set_frequency(self, frequency: float) -> None:
        """Set the grid frequency (Hz); :class:`ParameterError` unless finite and in ``FREQUENCY_RANGE_HZ``."""
        low, high = FREQUENCY_RANGE_HZ
        if not math.isfinite(frequency) or not low <= frequency <= high:
            raise ParameterError(f"'grid_frequency' must be in [{low:g}, {high:g}] Hz, got {frequency!r}")
        self._frequency = frequency
        self._refresh()

    def set_scale(self, scale: float) -> None:
        """Set the sag/swell factor; :class:`ParameterError` unless finite and in ``SCALE_RANGE``."""
        low, high = SCALE_RANGE
        if not math.isfinite(scale) or not low <= scale <= high:
            raise ParameterError(f"'grid_voltage_scale' must be in [{low:g}, {high:g}], got {scale!r}")
        self._scale = scale
        self._refresh()

    def set_harmonic(self, order: int, amplitude: float, phase: float) -> None:
        """Set harmonic ``order``: amplitude (fraction of the fundamental) and phase (rad); checked like the rest."""
        if order not in HARMONIC_ORDERS:
            raise ParameterError(f"harmonic order {order} is not modelled; use one of {HARMONIC_ORDERS}")
        low, high = HARMONIC_AMPLITUDE_RANGE
        if not math.isfinite(amplitude) or not low <= amplitude <= high:
            raise ParameterError(f"'harmonic_{order}_amplitude' must be in [{low:g}, {high:g}], got {amplitude!r}")
        if not math.isfinite(phase):
            raise ParameterError(f"'harmonic_{order}_phase' must be finite, got {phase!r}")
        self._harmonics[order] = Harmonic(amplitude=amplitude, phase=phase)
        self._refresh()

    def value(self, delay: float = 0.0) -> float:
        """Return the emf in V at ``delay`` seconds after the current time (the phase is not advanced)."""
        if delay == 0.0:
            return self._now
        self._ahead = (delay, self._at(self._theta + self._omega * delay))
        return self._ahead[1]

    def advance(self, dt: float) -> None:
        """Move the current time on by ``dt`` seconds."""
        self._theta = (self._theta + self._omega * dt) % TWO_PI
        delay, ahead = self._ahead
        self._now = ahead if delay == dt else self._at(self._theta)
        self._ahead = (0.0, self._now)

    def _refresh(self) -> None:
        """Recompute what :meth:`value` reads after a setting changed."""
        self._omega = TWO_PI * self._frequency
        self._peak = math.sqrt(2.0) * self.v_rms * self._scale
        self._terms = tuple((order, h.amplitude, h.phase) for order, h in self._harmonics.items() if h.amplitude)
        self._now = self._at(self._theta)
        self._ahead = (0.0, self._now)

    def _at(self, theta: float) -> float:
        v = math.sin(theta)
        for order, amplitude, phase in self._terms:
            v += amplitude * math.sin(order * theta + phase)
        return self._peak * v
