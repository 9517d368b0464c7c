"""Online estimate of the grid inductance L_Th from a small probe current (for the feed-forward schedule).

The PCC voltage obeys ``v_pcc = v_th + R_Th i_inv + L_Th di_inv/dt`` whatever the controller does. The grid emf
``v_th`` holds the fundamental and its harmonics only, so at a frequency between two harmonics the PCC voltage and
the grid current are related by the grid impedance alone: ``V(w) = (R_Th + j w L_Th) I(w)``. A probe current of
``amplitude_a`` at ``frequency_hz`` (a small sinusoid added to the controller's reference) makes ``I(w_p)`` non-zero;
the estimate is ``L_Th = Im(V / I) / w_p``.

Both DFTs run over a sliding window of ``window_cycles`` fundamental cycles, Hann-weighted. On that window every
harmonic of ``f0_hz`` falls on a bin and the probe between two, so the grid emf contributes nothing; Hann keeps the
fundamental's leakage out when its amplitude moves (a load step, the PLL after a jump), which a rectangular window
would let through as ``Z(w0) I`` instead of ``Z(w_p) I``. The Hann combination reaches the neighbouring bins: an emf
harmonic next to the probe bin would bias the estimate; the shipped scenarios have none.

The probe follows from the plant (:meth:`ProbeSpec.resolve`): ``f0_hz`` is the plant's nominal frequency (a file
giving another is refused), and a probe without ``frequency_hz`` sits at ``(h + 1 / window_cycles) f0`` with ``h``
the first even harmonic above the highest one the grid model carries (:data:`inverter_plant.HARMONIC_ORDERS`, 3, 5
and 7, so ``h`` = 8): the probe bin and the check bin two below it then fall between harmonics, the one harmonic
their Hann weights reach is even (a grid's half-wave symmetry keeps those small) and none the emf model has. Table I
(60 Hz, three cycles): 500 Hz, the check bin at 460 Hz; a 50 Hz plant: 416.7 Hz and 383.3 Hz.

A window is accepted only if it is consistent: current flows at the probe frequency (at least ``min_current`` of
the probe's amplitude: the probe's own, or any other there, e.g. another controller's oscillation), a second
non-harmonic bin two below the probe's obeys the same impedance (``R + j w L`` at that frequency) to
``consistency`` of the probe bin's voltage, and the impedance is passive (R and X not below ``-consistency |Z|``).
A window over an L_Th jump (v_pcc steps while i_inv is continuous) or over a step of the emf (a sag) fails the
second test as a rule; the windows over a sag in the closed loop that pass it see the inverter's own admittance,
smooth in frequency and active, and fail the third (CASE-1 read -0.41 mH without it). The last accepted estimate is
then kept. Evaluated every ``evaluate_every`` samples;
the sliding sums are updated every sample.
"""

from __future__ import annotations

import cmath
import math

from pydantic import Field

from gfvsi_common.config import ConfigModel
from inverter_plant.parameters import HARMONIC_ORDERS

__all__ = ["GridInductanceEstimator", "ProbeSettings", "ProbeSpec", "derived_probe_hz", "probe_window"]

#: The harmonic order the derived probe sits just above: the first even one above the grid model's highest.
PROBE_HARMONIC = max(HARMONIC_ORDERS) + 1 + (max(HARMONIC_ORDERS) + 1) % 2


def derived_probe_hz(f0_hz: float, window_cycles: int) -> float:
    """Return the frequency of a probe that names none: ``(PROBE_HARMONIC + 1 / window_cycles) f0_hz`` (Hz)."""
    return (PROBE_HARMONIC * window_cycles + 1) * f0_hz / window_cycles


class ProbeSpec(ConfigModel):
    """The probe and the estimator's window as a file gives them (SI units; YAML keys with their unit suffix).

    ``frequency_hz`` and ``f0_hz`` may be left out: :meth:`resolve` derives them from the plant.
    """

    amplitude: float = Field(0.01, gt=0.0, alias="amplitude_a")
    frequency: float | None = Field(None, gt=0.0, alias="frequency_hz")
    f0: float | None = Field(None, gt=0.0, alias="f0_hz")
    window_cycles: int = Field(3, ge=1)
    consistency: float = Field(0.2, gt=0.0)
    min_current: float = Field(0.25, gt=0.0, le=1.0)
    evaluate_every: int = Field(20, ge=1)

    def resolve(self, f0_hz: float, ts: float) -> ProbeSettings:
        """Return the settings for a plant of nominal frequency ``f0_hz`` (Hz) and control period ``ts`` (s).

        ``f0_hz`` left out is the plant's; ``frequency_hz`` left out is :func:`derived_probe_hz`.

        Raises
        ------
        ValueError
            The spec's ``f0_hz`` is not the plant's, or (as :func:`probe_window`) the probe does not fit the window.
        """
        if self.f0 is not None and not math.isclose(self.f0, f0_hz, rel_tol=1e-9):
            raise ValueError(f"f0_hz is {self.f0:g} Hz but the plant's grid is {f0_hz:g} Hz; leave f0_hz out (it "
                             "is the plant's) or design for this plant")
        frequency = self.frequency if self.frequency is not None else derived_probe_hz(f0_hz, self.window_cycles)
        settings = ProbeSettings.model_validate(
            self.model_dump(by_alias=True) | {"f0_hz": f0_hz, "frequency_hz": frequency})
        probe_window(ts, settings)
        return settings


class ProbeSettings(ProbeSpec):
    """The probe resolved for one plant (:meth:`ProbeSpec.resolve`): ``frequency`` and ``f0`` in Hz, both given."""

    frequency: float = Field(gt=0.0, alias="frequency_hz")
    f0: float = Field(gt=0.0, alias="f0_hz")


def _integer(value: float, what: str) -> int:
    rounded = round(value)
    if rounded < 1 or abs(value - rounded) > 1e-6 * max(1.0, value):
        raise ValueError(f"{what} must be a whole number, got {value:.6g}")
    return int(rounded)


def probe_window(ts: float, settings: ProbeSettings) -> tuple[int, int]:
    """Return ``(N, b)``: the window in samples and the probe's bin on it, for control period ``ts`` (s).

    Raises
    ------
    ValueError
        The window is not a whole number of samples, or the probe not on a bin between two harmonics with a second
        such bin two below it.
    """
    s = settings
    n = _integer(s.window_cycles / (s.f0 * ts), f"the window ({s.window_cycles} cycles of {s.f0} Hz, Ts {ts} s)")
    probe_bin = _integer(s.frequency * n * ts, f"frequency_hz / (f0_hz / window_cycles) ({s.frequency} Hz)")
    if probe_bin % s.window_cycles == 0 or (probe_bin - 2) % s.window_cycles == 0 or not 4 <= probe_bin < n // 2:
        check_hz = (probe_bin - 2) * s.f0 / s.window_cycles
        raise ValueError(f"frequency_hz {s.frequency} Hz: it and the bin two below ({check_hz:g} Hz) must lie "
                         f"between harmonics of {s.f0} Hz, below fs/2")
    return n, probe_bin


class GridInductanceEstimator:
    """Sliding, Hann-weighted DFT estimate of L_Th (H) and R_Th (Ohm) at the probe frequency.

    Per control step: :meth:`probe` is the probe current (A) to add to this step's reference, :meth:`update` takes
    the step's measured ``i_inv`` (A) and ``v_pcc`` (V) (or :meth:`pending` computes that step without taking it and
    :meth:`commit` takes it, as a controller's compute and update do). ``l_th_h`` / ``r_th_ohm`` hold the last
    accepted estimate (None before the first); ``accepted`` whether the last evaluated window was.

    Raises
    ------
    ValueError
        As :func:`probe_window`.
    """

    def __init__(self, ts: float, settings: ProbeSettings) -> None:
        s = settings
        n, probe_bin = probe_window(ts, s)
        self.settings = s
        self._n = n
        bins = range(probe_bin - 3, probe_bin + 2)  # rectangular bins b-3 .. b+1: Hann at b-2 and at b
        self._twiddle = [[cmath.exp(-2j * math.pi * b * k / n) for b in bins] for k in range(n)]
        self._probe = [s.amplitude * math.sin(2.0 * math.pi * probe_bin * k / n) for k in range(n)]
        self._omega = 2.0 * math.pi * probe_bin / (n * ts)
        self._check_ratio = (probe_bin - 2) / probe_bin
        self._min_current = s.min_current * s.amplitude * n / 4.0  # a sinusoid's Hann-weighted DFT: amplitude N / 4
        self.reset()

    def reset(self) -> None:
        """Forget everything: empty window, no estimate (and a step computed but not committed)."""
        n = self._n
        self._v, self._i = [0.0] * n, [0.0] * n
        self._sv, self._si = [0j] * 5, [0j] * 5
        self._sv_next, self._si_next = [0j] * 5, [0j] * 5  # the sums after the pending step
        self._k = 0
        self._filled = 0
        self.l_th_h: float | None = None
        self.r_th_ohm: float | None = None
        self.accepted = False
        self._step: tuple[float, float] | None = None  # the pending step's i_inv (A), v_pcc (V)
        self._estimate: tuple[bool, float | None, float | None] | None = None  # its evaluation, if one is due

    def probe(self) -> float:
        """Return the probe current (A) to add to this step's reference."""
        return self._probe[self._k]

    def pending(self, i_inv: float, v_pcc: float) -> float | None:
        """Compute what :meth:`update` with this step's ``i_inv`` (A) and ``v_pcc`` (V) would do, without taking it.

        Returns the L_Th estimate (H) after the step (None before the first); :meth:`commit` takes the step.
        """
        k = self._k
        dv, di = v_pcc - self._v[k], i_inv - self._i[k]
        sv, si, sv_next, si_next = self._sv, self._si, self._sv_next, self._si_next
        for j, twiddle in enumerate(self._twiddle[k]):
            sv_next[j] = sv[j] + dv * twiddle
            si_next[j] = si[j] + di * twiddle
        self._step = (i_inv, v_pcc)
        filled = self._filled + 1
        if filled >= self._n and filled % self.settings.evaluate_every == 0:
            estimate = self._evaluate(sv_next, si_next, (k + 1) % self._n)
            self._estimate = (False, self.l_th_h, self.r_th_ohm) if estimate is None else (True, *estimate)
            return self._estimate[1]
        self._estimate = None
        return self.l_th_h

    def commit(self) -> None:
        """Take the step :meth:`pending` computed last.

        Raises
        ------
        RuntimeError
            No step was computed since the last commit or reset.
        """
        if self._step is None:
            raise RuntimeError("commit() without pending(): there is no step to take")
        k = self._k
        self._i[k], self._v[k] = self._step
        self._step = None
        self._sv, self._sv_next = self._sv_next, self._sv
        self._si, self._si_next = self._si_next, self._si
        self._k = (k + 1) % self._n
        self._filled += 1
        if self._estimate is not None:
            self.accepted, self.l_th_h, self.r_th_ohm = self._estimate

    def update(self, i_inv: float, v_pcc: float) -> None:
        """Take this step's grid current (A) and PCC voltage (V); every ``evaluate_every`` samples, re-estimate."""
        self.pending(i_inv, v_pcc)
        self.commit()

    def _evaluate(self, sv: list[complex], si: list[complex], k: int) -> tuple[float, float] | None:
        """Return ``(L_Th, R_Th)`` (H, Ohm) from the window's sums ``sv``, ``si`` (sample ``k`` its first).

        None if the window is rejected.
        """
        # the sums are phased to sample 0 of the ring; rephase to the window's first sample for the Hann weights
        start = self._twiddle[k]
        v = [s * t.conjugate() for s, t in zip(sv, start, strict=True)]
        i = [s * t.conjugate() for s, t in zip(si, start, strict=True)]
        v_probe, i_probe = 0.5 * v[3] - 0.25 * (v[2] + v[4]), 0.5 * i[3] - 0.25 * (i[2] + i[4])
        v_check, i_check = 0.5 * v[1] - 0.25 * (v[0] + v[2]), 0.5 * i[1] - 0.25 * (i[0] + i[2])
        if abs(i_probe) < self._min_current:
            return None
        z = v_probe / i_probe
        tolerance = self.settings.consistency
        if min(z.real, z.imag) < -tolerance * abs(z):
            return None
        z_check = complex(z.real, z.imag * self._check_ratio)
        if abs(v_check - z_check * i_check) > tolerance * abs(v_probe):
            return None
        return z.imag / self._omega, z.real
