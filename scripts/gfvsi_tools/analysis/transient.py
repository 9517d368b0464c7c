"""Step response of the current after an event: settling time to a band around the new steady state, overshoot.

The new steady state is the waveform the current settles to, not a constant: a least-squares fit of dc plus harmonics
1..H of f0 over the last cycles of the segment, extrapolated back to the event. The deviation d = i_inv - i_ss must
stay within a band of ``band_pct`` % of a scale; the scale is the new steady-state peak, or the change of peak if that
is larger (so that a step to zero current still has a finite band). The settling time is measured from the event to
the first sample after which |d| never leaves the band again.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np


@dataclass(frozen=True)
class StepResponse:
    """Settling after one event.

    Attributes
    ----------
    settling_s : dict of float to (float or None)
        Band in % -> settling time (s) after the event; None when the current did not settle within the segment.
    overshoot_pct : float or None
        Peak |i_inv| above both the old and the new steady-state peak, in % of the scale; None when not measurable.
    peak_ss_a : float or None
        Peak of the new steady-state waveform, A.
    scale_a : float or None
        The band's 100 % value, A.
    note : str
        Why a value is missing, or empty.
    """

    settling_s: dict[float, float | None] = field(default_factory=dict)
    overshoot_pct: float | None = None
    peak_ss_a: float | None = None
    scale_a: float | None = None
    note: str = ""


def steady_state_fit(
    t: np.ndarray, y: np.ndarray, fit: slice, f0: float, max_order: int
) -> np.ndarray:
    """Least-squares periodic fit (dc + harmonics 1..max_order of f0) of ``y[fit]``, evaluated at every ``t``.

    Parameters
    ----------
    t, y : ndarray, shape (n,)
        Times (s) and signal.
    fit : slice
        Samples to fit.
    f0 : float
        Fundamental, Hz.
    max_order : int
        Highest harmonic in the fit.

    Returns
    -------
    ndarray, shape (n,)
    """
    orders = np.arange(1, max_order + 1)
    phase = 2.0 * np.pi * f0 * np.outer(t - t[0], orders)
    basis = np.column_stack([np.ones_like(t), np.cos(phase), np.sin(phase)])
    coef, *_ = np.linalg.lstsq(basis[fit], y[fit], rcond=None)
    fitted: np.ndarray = basis @ coef
    return fitted


def step_response(
    t: np.ndarray,
    y: np.ndarray,
    prev_peak_a: float,
    f0: float,
    *,
    bands_pct: tuple[float, ...],
    steady_cycles: int,
    max_order: int,
    min_step_a: float,
) -> StepResponse:
    """Settling times and overshoot of ``y`` over one segment, which starts at its event.

    Parameters
    ----------
    t, y : ndarray, shape (n,)
        Segment samples from the event on: times (s), current (A).
    prev_peak_a : float
        Steady-state peak before the event (0 for the start of a run), A.
    f0 : float
        Fundamental, Hz.
    bands_pct : tuple of float
        Bands, % (5 and 2 by default).
    steady_cycles : int
        Cycles at the end of the segment that define the new steady state.
    max_order : int
        Highest harmonic in the steady-state fit.
    min_step_a : float
        If both old and new steady-state peaks are below this (A), there is no step to settle from.

    Returns
    -------
    StepResponse
    """
    if t.size < 2:
        return StepResponse(note="segment has fewer than two samples")
    ts = (t[-1] - t[0]) / (t.size - 1)
    n_fit = round(steady_cycles / (f0 * ts))
    if t.size < 2 * n_fit:
        return StepResponse(note=f"segment shorter than {2 * steady_cycles} cycles: no steady state to settle to")
    fit_start = t.size - n_fit
    y_ss = steady_state_fit(t, y, slice(fit_start, None), f0, max_order)
    peak_ss = float(np.max(np.abs(y_ss[fit_start:])))
    scale = max(peak_ss, abs(peak_ss - prev_peak_a))
    if max(peak_ss, prev_peak_a) < min_step_a:
        return StepResponse(peak_ss_a=peak_ss, note="no current before or after the event: nothing to settle")
    deviation = np.abs(y - y_ss)
    settling: dict[float, float | None] = {}
    for band in bands_pct:
        outside = np.flatnonzero(deviation > band / 100.0 * scale)
        if outside.size == 0:
            settling[band] = 0.0
        elif outside[-1] >= fit_start:
            settling[band] = None
        else:
            settling[band] = float(t[outside[-1] + 1] - t[0])
    overshoot = 100.0 * max(0.0, float(np.max(np.abs(y))) - max(peak_ss, prev_peak_a)) / scale
    note = "" if all(v is not None for v in settling.values()) else "did not settle within the segment"
    return StepResponse(settling, overshoot, peak_ss, scale, note)
