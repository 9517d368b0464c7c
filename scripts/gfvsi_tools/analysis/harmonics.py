"""Harmonic distortion of a current: IEC 61000-4-7 harmonic groups, THD, TDD and the IEEE 519 limits check.

A window spans a whole number of fundamental cycles (12 at 60 Hz = 200 ms, so the DFT bins are 5 Hz apart). The
harmonic group of order h collects the DFT bins around h*f0: with N cycles per window, bins h*N - N/2 .. h*N + N/2,
the two end bins at half weight when N is even (IEC 61000-4-7, eq. 8 for N = 12).

THD = sqrt(sum_{h=2}^{H} G_h^2) / G_1 and TDD = sqrt(sum_{h=2}^{H} G_h^2) / I_L, with I_L the rated RMS current
(IEEE 519 / IEEE 1547 use the maximum demand current; for an inverter that is its rating).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .config import AnalysisConfig

#: Below this fraction of rated current the fundamental is too small for THD to mean anything (IEEE 519 uses TDD).
MIN_FUNDAMENTAL_FRACTION = 0.005


@dataclass(frozen=True)
class HarmonicWindow:
    """Harmonic analysis of one window.

    Attributes
    ----------
    t_start, t_end : float
        Window bounds, s.
    cycles : int
        Fundamental cycles in the window.
    compliant : bool
        True when ``cycles`` equals the configured IEC 61000-4-7 window (12 at 60 Hz).
    groups_a : ndarray, shape (max_order + 1,)
        RMS current of harmonic group h at index h (index 0 unused, 0.0), A.
    thd_pct : float or None
        THD in % of the fundamental group; None when the fundamental is below 0.5 % of rated.
    tdd_pct : float
        TDD in % of rated RMS current.
    limits_pass : bool
        Every individual harmonic h = 2..max_order within its IEEE 519 limit.
    worst_order : int
        Harmonic closest to (or furthest over) its limit.
    worst_pct, worst_limit_pct : float
        That harmonic in % of rated current, and its limit.
    """

    t_start: float
    t_end: float
    cycles: int
    compliant: bool
    groups_a: np.ndarray
    thd_pct: float | None
    tdd_pct: float
    limits_pass: bool
    worst_order: int
    worst_pct: float
    worst_limit_pct: float


def harmonic_groups(x: np.ndarray, cycles: int, max_order: int) -> np.ndarray:
    """RMS values of the IEC 61000-4-7 harmonic groups of windows of a signal.

    Parameters
    ----------
    x : ndarray, shape (n_windows, n_samples) or (n_samples,)
        Samples of whole windows of exactly ``cycles`` fundamental cycles each.
    cycles : int
        Fundamental cycles per window, so DFT bin k is at k / cycles times the fundamental.
    max_order : int
        Highest harmonic order; needs ``(max_order + 0.5) * cycles < n_samples / 2``.

    Returns
    -------
    ndarray, shape (n_windows, max_order + 1) or (max_order + 1,)
        Group RMS values in the unit of ``x``; column h is order h, column 0 is 0.
    """
    windows = np.atleast_2d(np.asarray(x, dtype=np.float64))
    n = windows.shape[1]
    half = cycles // 2
    if max_order * cycles + half >= n / 2:
        raise ValueError(f"a {n}-sample window cannot resolve harmonic {max_order} with {cycles} cycles")
    spectrum = np.fft.rfft(windows, axis=1) / n
    # RMS^2 of the sinusoid in bin k (0 < k < n/2) is 2 |X_k|^2.
    power = 2.0 * np.abs(spectrum) ** 2
    weights = np.ones(2 * half + 1)
    if cycles % 2 == 0:
        weights[0] = weights[-1] = 0.5
    groups = np.zeros((windows.shape[0], max_order + 1))
    for order in range(1, max_order + 1):
        centre = order * cycles
        groups[:, order] = np.sqrt(power[:, centre - half : centre + half + 1] @ weights)
    return groups if np.ndim(x) > 1 else groups[0]


def window_cycles_for(n_samples: int, samples_per_cycle: float, config: AnalysisConfig) -> int | None:
    """Largest window length in cycles that fits ``n_samples`` and spans a whole number of samples.

    Returns None when even ``config.min_window_cycles`` does not fit. Windows must hold an integer number of samples
    for the bins to fall on the harmonics (at 20 kHz / 60 Hz that means multiples of 3 cycles).
    """
    for cycles in range(config.window_cycles, config.min_window_cycles - 1, -1):
        length = cycles * samples_per_cycle
        if abs(length - round(length)) < 1e-6 and round(length) <= n_samples:
            return cycles
    return None


def analyse_windows(
    t: np.ndarray, i_inv: np.ndarray, f0: float, i_rated_rms: float, config: AnalysisConfig
) -> list[HarmonicWindow]:
    """Tile a segment with harmonic windows, backwards from its end, and analyse each.

    Tiling from the end keeps the most settled part; the remainder right after the segment's event (shorter than one
    window) is left out, as it holds the transient.

    Parameters
    ----------
    t : ndarray, shape (n,)
        Sample times, s, uniformly spaced.
    i_inv : ndarray, shape (n,)
        Current, A.
    f0 : float
        Fundamental frequency, Hz.
    i_rated_rms : float
        Rated RMS current (TDD and limit base), A.
    config : AnalysisConfig

    Returns
    -------
    list of HarmonicWindow
        Empty when the segment is shorter than the shortest allowed window.
    """
    if t.size < 2:
        return []
    ts = (t[-1] - t[0]) / (t.size - 1)
    samples_per_cycle = 1.0 / (f0 * ts)
    cycles = window_cycles_for(t.size, samples_per_cycle, config)
    if cycles is None:
        return []
    length = round(cycles * samples_per_cycle)
    n_windows = t.size // length
    first = t.size - n_windows * length
    blocks = i_inv[first:].reshape(n_windows, length)
    groups = harmonic_groups(blocks, cycles, config.max_order)
    limits = np.array([config.harmonic_limit_pct(h) for h in range(2, config.max_order + 1)])
    out = []
    for w in range(n_windows):
        g = groups[w]
        distortion = float(np.sqrt(np.sum(g[2:] ** 2)))
        thd = 100.0 * distortion / g[1] if g[1] >= MIN_FUNDAMENTAL_FRACTION * i_rated_rms else None
        ratio_pct = 100.0 * g[2:] / i_rated_rms
        worst = int(np.argmax(ratio_pct / limits))
        start = first + w * length
        out.append(
            HarmonicWindow(
                t_start=float(t[start]),
                t_end=float(t[start] + length * ts),
                cycles=cycles,
                compliant=cycles == config.window_cycles,
                groups_a=g,
                thd_pct=thd,
                tdd_pct=100.0 * distortion / i_rated_rms,
                limits_pass=bool(np.all(ratio_pct <= limits)),
                worst_order=worst + 2,
                worst_pct=float(ratio_pct[worst]),
                worst_limit_pct=float(limits[worst]),
            )
        )
    return out


@dataclass(frozen=True)
class HarmonicSummary:
    """Harmonics of a segment aggregated over its windows (RMS of each group over windows, IEC 61000-4-30 style).

    Attributes
    ----------
    groups_a : ndarray, shape (max_order + 1,)
        Aggregated group RMS values, A.
    thd_pct : float or None
        THD of the aggregated groups, %.
    tdd_pct : float
        TDD of the aggregated groups, % of rated.
    thd_max_pct : float or None
        Largest per-window THD, %.
    tdd_max_pct : float
        Largest per-window TDD, %.
    limits_pass : bool
        Every window passes the individual-harmonic limits.
    tdd_pass : bool
        Every window's TDD within the configured TDD limit.
    """

    groups_a: np.ndarray
    thd_pct: float | None
    tdd_pct: float
    thd_max_pct: float | None
    tdd_max_pct: float
    limits_pass: bool
    tdd_pass: bool


def summarise_windows(
    windows: list[HarmonicWindow], i_rated_rms: float, config: AnalysisConfig
) -> HarmonicSummary | None:
    """Aggregate per-window results; None for no windows."""
    if not windows:
        return None
    groups = np.sqrt(np.mean([w.groups_a**2 for w in windows], axis=0))
    distortion = float(np.sqrt(np.sum(groups[2:] ** 2)))
    thd = 100.0 * distortion / groups[1] if groups[1] >= MIN_FUNDAMENTAL_FRACTION * i_rated_rms else None
    thds = [w.thd_pct for w in windows if w.thd_pct is not None]
    return HarmonicSummary(
        groups_a=groups,
        thd_pct=thd,
        tdd_pct=100.0 * distortion / i_rated_rms,
        thd_max_pct=max(thds) if thds else None,
        tdd_max_pct=max(w.tdd_pct for w in windows),
        limits_pass=all(w.limits_pass for w in windows),
        tdd_pass=all(w.tdd_pct <= config.tdd_limit_pct for w in windows),
    )
