"""Protection trips and growing oscillations (instability) in a recorded run."""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import numpy as np

from .bag_reader import LogLine
from .power import cycle_bounds

#: Samples before a trip searched for the over-current that caused it (the plant trips on the sample that exceeded).
TRIP_LOOKBACK_STEPS = 3


@dataclass(frozen=True)
class Trip:
    """A protection trip: first step with ``tripped`` = 1, its time (s) and why."""

    step: int
    t: float
    reason: str


def find_trips(
    step: np.ndarray,
    t: np.ndarray,
    tripped: np.ndarray,
    currents: dict[str, np.ndarray],
    trip_current_a: float,
    log: list[LogLine],
) -> list[Trip]:
    """Trips (rising edges of ``tripped``) with a reason.

    The reason is the plant's ``/rosout`` line about the trip when the bag has one; otherwise it is inferred: an
    over-current if any of ``currents`` reached ``trip_current_a`` in the last samples before the trip, else a
    watchdog or external trip.

    Parameters
    ----------
    step, t, tripped : ndarray, shape (n,)
        Step index, time (s), protection state.
    currents : dict of str to ndarray
        Name -> current samples (A) that the over-current protection watches (``i_inv``, ``i_l``).
    trip_current_a : float
        Over-current trip level, A.
    log : list of LogLine
        Log lines that mention a trip.

    Returns
    -------
    list of Trip
    """
    flag = np.asarray(tripped, dtype=bool)
    edges = np.flatnonzero(flag & ~np.concatenate([[False], flag[:-1]]))
    trips = []
    for k in edges:
        window = slice(max(0, k - TRIP_LOOKBACK_STEPS), k + 1)
        logged = [line for line in log if abs(line.t - t[k]) <= 0.05] or (log if len(edges) == 1 else [])
        peaks = {name: float(np.max(np.abs(x[window]))) for name, x in currents.items()}
        over = {name: value for name, value in peaks.items() if value >= trip_current_a}
        if logged:
            reason = f"{logged[0].node}: {logged[0].text}"
        elif over:
            name, value = max(over.items(), key=lambda kv: kv[1])
            reason = f"over-current: |{name}| = {value:.1f} A >= trip level {trip_current_a:.1f} A"
        elif k == 0:
            reason = "tripped from the first recorded step (no cause in the bag)"
        else:
            reason = "no over-current in the recorded samples: watchdog (command timeout) or an external trip"
        trips.append(Trip(int(step[k]), float(t[k]), reason))
    return trips


@dataclass(frozen=True)
class Oscillation:
    """Result of the growing-oscillation check of one segment.

    Attributes
    ----------
    growing : bool
        A growing oscillation was found.
    growth_per_cycle : float or None
        Fitted growth ratio of the per-cycle RMS tracking error over the growing stretch.
    freq_hz : float or None
        Dominant frequency of the tracking error over that stretch, Hz.
    final_error_pct : float or None
        RMS tracking error of the last cycle, % of rated RMS current.
    description : str
        Human-readable verdict.
    """

    growing: bool
    growth_per_cycle: float | None
    freq_hz: float | None
    final_error_pct: float | None
    description: str


def per_cycle_rms(error: np.ndarray, samples_per_cycle: float) -> np.ndarray:
    """RMS of ``error`` over each whole cycle, ignoring NaN samples; shape (n_cycles,)."""
    bounds = cycle_bounds(error.size, samples_per_cycle)
    return np.array(
        [np.sqrt(np.nanmean(error[a:b] ** 2)) if np.any(~np.isnan(error[a:b])) else np.nan
         for a, b in itertools.pairwise(bounds)]
    )


def detect_growing_oscillation(
    error: np.ndarray,
    ts: float,
    f0: float,
    i_rated_rms: float,
    *,
    min_cycles: int,
    growth_per_cycle: float,
    min_error_pct: float,
) -> Oscillation:
    """Look for a tracking error that grows cycle after cycle (an unstable loop).

    From the cycle with the smallest RMS error to the end, the log of the per-cycle RMS error is fitted by a line;
    the segment is unstable when that stretch spans at least ``min_cycles`` cycles, the fitted ratio per cycle is at
    least ``growth_per_cycle`` and the last cycle's error exceeds ``min_error_pct`` of rated current.

    Parameters
    ----------
    error : ndarray, shape (n,)
        Tracking error i_ref - i_inv (A), NaN where unknown, up to (not past) any trip.
    ts, f0 : float
        Sample period (s) and fundamental (Hz).
    i_rated_rms : float
        Rated RMS current, A.
    min_cycles, growth_per_cycle, min_error_pct
        Detection thresholds (``config/analysis.yaml``, section ``oscillation``).

    Returns
    -------
    Oscillation
    """
    spc = 1.0 / (f0 * ts)
    rms = per_cycle_rms(error, spc)
    rms = rms[~np.isnan(rms)]
    if rms.size < min_cycles:
        return Oscillation(False, None, None, None, f"fewer than {min_cycles} cycles: not checked")
    final_pct = 100.0 * float(rms[-1]) / i_rated_rms
    start = int(np.argmin(rms))
    stretch = rms[start:]
    if stretch.size < min_cycles:
        return Oscillation(False, None, None, final_pct, "no growth")
    slope = np.polyfit(np.arange(stretch.size), np.log(np.maximum(stretch, 1e-12)), 1)[0]
    ratio = float(np.exp(slope))
    if ratio < growth_per_cycle or final_pct < min_error_pct:
        return Oscillation(False, ratio, None, final_pct, "no growth")
    tail = error[round(start * spc) :]
    tail = tail[~np.isnan(tail)]
    spectrum = np.abs(np.fft.rfft((tail - tail.mean()) * np.hanning(tail.size)))
    freqs = np.fft.rfftfreq(tail.size, ts)
    freq = float(freqs[1 + int(np.argmax(spectrum[1:]))])
    return Oscillation(
        True,
        ratio,
        freq,
        final_pct,
        f"growing oscillation at {freq:.0f} Hz, x{ratio:.2f} per cycle, "
        f"tracking error {final_pct:.1f} % of rated in the last cycle",
    )
