"""Weighting functions W_S, W_CS, W_d of the paper (Sec. IV-B), built as cascades of well-scaled sections.

A weight written as one big transfer-function product has coefficients spanning many decades (``||A|| ~ 4e7``
measured) and makes the H-infinity solver claim a gamma its controller does not reach; each section here is a
realisation whose matrix entries are of the order of its own corner frequency, and sections are cascaded in
state space. All frequencies are in rad/s, all damping ratios must be > 0 (a pole on the imaginary axis makes
the synthesis hang).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import control
import numpy as np


class WeightError(ValueError):
    """A weight parameter is out of range; the message names it."""


def _positive(name: str, value: float) -> None:
    if not math.isfinite(value) or value <= 0.0:
        raise WeightError(f"weight parameter '{name}' must be a finite number > 0, got {value!r}")


def peak_section(omega: float, depth: float, zeta: float) -> control.StateSpace:
    """``(s^2 + 2 depth zeta omega s + omega^2) / (s^2 + 2 zeta omega s + omega^2)``: gain ``depth`` at ``omega``.

    Parameters
    ----------
    omega : float
        Centre frequency in rad/s.
    depth : float
        Gain at ``omega`` (> 1 is a peak, < 1 a notch); the gain far from ``omega`` is 1.
    zeta : float
        Damping ratio of the poles (> 0); it sets the width of the peak.
    """
    for name, value in (("omega", omega), ("depth", depth), ("zeta", zeta)):
        _positive(name, value)
    # H = 1 + 2 (depth - 1) zeta omega s / (s^2 + 2 zeta omega s + omega^2); x2 carries s u / den.
    residue = 2.0 * (depth - 1.0) * zeta * omega
    b = math.sqrt(abs(residue)) if residue != 0.0 else 1.0
    a = np.array([[0.0, omega], [-omega, -2.0 * zeta * omega]])
    return control.ss(a, [[0.0], [b]], [[0.0, residue / b]], [[1.0]])


def lowpass2_section(gain: float, omega: float, zeta: float) -> control.StateSpace:
    """``gain omega^2 / (s^2 + 2 zeta omega s + omega^2)``, a second-order roll-off at ``omega`` (rad/s)."""
    for name, value in (("gain", gain), ("omega", omega), ("zeta", zeta)):
        _positive(name, value)
    b = math.sqrt(omega)
    a = np.array([[0.0, omega], [-omega, -2.0 * zeta * omega]])
    return control.ss(a, [[0.0], [b]], [[gain * omega / b, 0.0]], [[0.0]])


def lowpass1_section(gain: float, omega: float) -> control.StateSpace:
    """``gain omega / (s + omega)``, a first-order roll-off at ``omega`` (rad/s)."""
    _positive("gain", gain)
    _positive("omega", omega)
    b = math.sqrt(omega)
    return control.ss([[-omega]], [[b]], [[gain * omega / b]], [[0.0]])


def lead_lag_section(gain: float, zero: float, pole: float) -> control.StateSpace:
    """``gain (s + zero) / (s + pole)`` with ``zero``, ``pole`` in rad/s."""
    for name, value in (("gain", gain), ("zero", zero), ("pole", pole)):
        _positive(name, value)
    residue = gain * (zero - pole)
    b = math.sqrt(abs(residue)) if residue != 0.0 else 1.0
    return control.ss([[-pole]], [[b]], [[residue / b]], [[gain]])


def cascade(sections: Sequence[control.StateSpace], inputs: str, outputs: str) -> control.StateSpace:
    """Series connection of SISO sections, first section at the input, with signal names."""
    system = sections[0]
    for section in sections[1:]:
        system = control.series(system, section)
    return control.ss(system.A, system.B, system.C, system.D, inputs=inputs, outputs=outputs)


@dataclass(frozen=True)
class SensitivityWeight:
    """W_S = k_S1(s) * peak(w0) * peak(w_r): ``k_S1`` a second-order low-pass of dc gain ``gain``."""

    gain: float
    rolloff: float  # rad/s
    rolloff_zeta: float
    peak_w0: float
    zeta_w0: float
    peak_wr: float
    zeta_wr: float

    def system(self, omega0: float, omega_r: float) -> control.StateSpace:
        """W_S as state space, input ``e`` (A), output ``z_s``."""
        return cascade(
            [
                lowpass2_section(self.gain, self.rolloff, self.rolloff_zeta),
                peak_section(omega0, self.peak_w0, self.zeta_w0),
                peak_section(omega_r, self.peak_wr, self.zeta_wr),
            ],
            inputs="e",
            outputs="z_s",
        )


@dataclass(frozen=True)
class ControlWeight:
    """W_CS = k_CS (s + k_CS1 w0) / (s + k_CS2 w0), a high-pass shelf with its upper corner at ``k_CS2 w0``."""

    gain: float
    k1: float
    k2: float

    def system(self, omega0: float) -> control.StateSpace:
        """W_CS as state space, input ``v_inv`` (V), output ``z_cs``."""
        if not self.k1 < self.k2:
            raise WeightError(f"w_cs: need k1 < k2 for a high-pass, got k1={self.k1!r}, k2={self.k2!r}")
        return cascade([lead_lag_section(self.gain, self.k1 * omega0, self.k2 * omega0)], "v_inv", "z_cs")


@dataclass(frozen=True)
class DisturbanceWeight:
    """W_d = k_d(s) prod_h peak(h w0): ``k_d`` a first-order low-pass, peaks of gain ``peaks[h]``."""

    gain: float
    lowpass: float  # rad/s
    zeta: float
    peaks: dict[int, float]

    def system(self, omega0: float) -> control.StateSpace:
        """W_d as state space, input ``v_th_hat`` (normalised), output ``v_th`` (V)."""
        sections = [lowpass1_section(self.gain, self.lowpass)]
        sections += [peak_section(h * omega0, depth, self.zeta) for h, depth in sorted(self.peaks.items())]
        return cascade(sections, inputs="v_th_hat", outputs="v_th")
