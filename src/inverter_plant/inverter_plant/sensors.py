"""The measurement chain of each measured signal, as on hardware: lag, gain and offset, noise, the ADC.

Per step and signal, from the plant's true value ``x_k`` (in this order)::

    y_k  = a y_{k-1} + (1 - a) x_{k-1} + h (x_k - x_{k-1})          # first-order anti-aliasing lag (lag_s > 0),
           a = exp(-ts / lag_s),  h = 1 - lag_s (1 - a) / ts      #   tau dy/dt = x - y, x linear between samples
    y_k  = (1 + gain_error_pu) y_k + offset                        # the sensor's gain error and offset
    y_k += noise_rms n_k,  n_k ~ N(0, 1), seeded                   # white noise ahead of the converter
    s_k  = q clip(round(y_k / q), -2^(bits-1), 2^(bits-1) - 1)     # mid-tread ADC over +-full_scale, q = 2 fs / 2^bits

The lag is the exact sampled response of ``tau dy/dt = x - y`` to the signal taken linear between its samples
(first-order-hold equivalent): exact for a ramp, within ``(w ts)^2 / 12`` relative of the analog filter for a
sinusoid of w rad/s (3e-5 at 60 Hz and 20 kHz); what the signal does between samples (PWM ripple) is not filtered as
an analog filter would. (Holding the signal over each period instead would delay it a whole period for a short
lag.) It starts settled at the first sample.
Every stage is off unless set (no ``bits``: no quantisation); a signal without an entry is measured exactly.
Each signal's noise has its own stream, ``numpy.random.default_rng([seed, index of the signal])``, drawn in blocks.
"""

from __future__ import annotations

import math

import numpy as np
from pydantic import Field, model_validator

from gfvsi_common.config import ConfigModel

__all__ = ["SENSED_SIGNALS", "SensorChain", "SensorSpec", "SensorsSpec"]

#: The signals a sensor measures, in :class:`gfvsi_interfaces.schema.Measurement` (v_th, l_th, r_th are the
#: plant's truth, no sensor's reading).
SENSED_SIGNALS = ("i_inv", "v_pcc", "i_l", "v_c")
_BLOCK = 4096  # noise samples drawn at a time


class SensorSpec(ConfigModel):
    """One signal's sensor; values in the signal's unit (A or V) unless the key says otherwise."""

    bits: int | None = Field(None, ge=1, le=32)
    full_scale: float | None = Field(None, gt=0.0)  # +-full_scale is the ADC's range (A or V)
    offset: float = 0.0
    gain_error_pu: float = Field(0.0, gt=-1.0, lt=1.0)
    noise_rms: float = Field(0.0, ge=0.0)
    lag_s: float = Field(0.0, ge=0.0)

    @model_validator(mode="after")
    def _range_with_bits(self) -> SensorSpec:
        if self.bits is not None and self.full_scale is None:
            raise ValueError("'bits' needs 'full_scale', the ADC's range +-full_scale in the signal's unit")
        return self

    @property
    def lsb(self) -> float | None:
        """The ADC's step q = 2 full_scale / 2^bits, None without an ADC."""
        if self.bits is None or self.full_scale is None:
            return None
        return 2.0 * self.full_scale / 2.0**self.bits


class SensorsSpec(ConfigModel):
    """The ``sensors`` section of a system file: a :class:`SensorSpec` per measured signal and the noise seed."""

    seed: int = Field(0, ge=0)
    i_inv: SensorSpec | None = None
    v_pcc: SensorSpec | None = None
    i_l: SensorSpec | None = None
    v_c: SensorSpec | None = None


class _Channel:
    """One signal's chain and its state (the lag's output and input, the noise block)."""

    def __init__(self, spec: SensorSpec, ts: float, seed: int, index: int) -> None:
        self.spec = spec
        self._a = math.exp(-ts / spec.lag_s) if spec.lag_s > 0.0 else 0.0
        self._h = 1.0 - spec.lag_s * (1.0 - self._a) / ts
        self._lagged: float | None = None  # y_{k-1}; None before the first sample
        self._held = 0.0  # x_{k-1}
        self._gain = 1.0 + spec.gain_error_pu
        self._rng = np.random.default_rng([seed, index])
        self._noise: list[float] = []
        self._lsb = spec.lsb
        bits = spec.bits or 1
        self._codes = (-(2 ** (bits - 1)), 2 ** (bits - 1) - 1)

    def sense(self, x: float, noise_scale: float) -> float:
        spec = self.spec
        y = x
        if self.spec.lag_s > 0.0:
            if self._lagged is not None:
                a, held = self._a, self._held
                y = a * self._lagged + (1.0 - a) * held + self._h * (x - held)
            self._lagged, self._held = y, x
        y = self._gain * y + spec.offset
        if spec.noise_rms:
            if not self._noise:
                self._noise = self._rng.standard_normal(_BLOCK).tolist()[::-1]
            y += noise_scale * spec.noise_rms * self._noise.pop()
        if self._lsb is not None:
            low, high = self._codes
            y = self._lsb * min(max(round(y / self._lsb), low), high)
        return y


class SensorChain:
    """The measurement chains of :data:`SENSED_SIGNALS` (``spec`` from the system file), stepped once per sample.

    ``noise_scale`` multiplies every sensor's ``noise_rms`` (0 silences the noise; the plant node's
    ``sensor_noise_scale``).
    """

    def __init__(self, spec: SensorsSpec, ts: float) -> None:
        self.spec = spec
        self.noise_scale = 1.0
        self._channels = {name: _Channel(s, ts, spec.seed, index) for index, name in enumerate(SENSED_SIGNALS)
                          if (s := getattr(spec, name)) is not None}
        self.active = bool(self._channels)

    def sense(self, values: dict[str, float]) -> dict[str, float]:
        """Return the readings of the true ``values`` (signal -> A or V); a signal without a sensor passes as given."""
        return {name: (channel.sense(values[name], self.noise_scale) if (channel := self._channels.get(name))
                       else values[name]) for name in values}
