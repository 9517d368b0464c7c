"""Shaping the reference feed-forward of the observer design so that a set-point step does not ring the LCL filter.

``l_ff (i_ref[k] - i_ref[k-1]) / Ts`` in one sample is an impulse: it moves the inverter-side current at once and
leaves the LCL resonance to carry it over to the grid side, ringing (1.5-1.8 kHz on a stiff grid, where the loop
damps it least). Spread over ``M`` samples with taps ``w`` (``ObserverGains.ff_taps``),
``v_ff[k] = l_ff / Ts sum_m w_m (i_ref[k-m] - i_ref[k-m-1])``, the feed-forward can move the current without
exciting that mode, as a posicast / zero-vibration input shaper does, while keeping its low-frequency inductance
(``sum w = 1``). The feed-forward is outside the loop, so the taps change no |S_i| and no closed-loop pole.

:func:`shaped_taps` chooses the taps by linear least squares on the sampled loop
(:func:`inverter_plant.sampled_loop.closed_loop`): after reference steps (sinusoids switched on at several phases),
the tracking error everywhere on an L_Th grid plus the grid current's content above ``highpass_hz`` where the grid
is stiff. The loop's response is linear in the taps and a tap ``m`` is tap 0 delayed by ``m`` samples, so one
design with the single tap and one without the feed-forward give every column.

Where it is weighed follows from the tuning's grid box and the plant (:func:`shaping_grid`): the L_Th points are
the tuning box's (or the tuning file's own list), R_Th the middle of its R_Th range, the ringing counts on the
plant's own grid box (the system file's ``l_th_range_h``: the stiff grids, where the loop damps the resonance least),
the weak-grid weight from the schedule's ``weak_from_h`` (without a schedule: beyond the plant's box), and the
high-pass sits at half the LCL resonance at the stiff limit, the lowest the ringing term watches.

On a weak grid the shaped feed-forward tracks a set-point step more slowly (case4's 150 % step: 3.1 % against
2.7 % with the single tap, the bridge near its limit), so :func:`scheduled_design` keeps the single tap as the
design's weak-grid realisation, which :mod:`hinf_controller.runtime` runs while the online L_Th estimate reads a
weak grid.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, replace
from typing import Any

import numpy as np
import scipy.signal

from inverter_plant import SystemParameters, resonance_frequency
from inverter_plant.sampled_loop import LOOP_INPUTS, LOOP_OUTPUTS, closed_loop

from ..design_file import Design, Schedule, ScheduleSettings
from .observer_design import ObserverGains, build_design

__all__ = ["ShapingGrid", "scheduled_design", "shaped_taps", "shaping_grid", "step_responses"]


@dataclass(frozen=True)
class ShapingGrid:
    """Where :func:`shaped_taps` weighs the taps.

    ``l_th`` (H) points at ``r_th`` (Ohm); the ringing term up to ``stiff_below`` (H) above ``highpass_hz`` (Hz), the
    error weighed ``weak_weight`` times from ``weak_from`` (H).
    """

    l_th: tuple[float, ...]
    r_th: float
    stiff_below: float
    weak_from: float
    highpass_hz: float


def shaping_grid(params: SystemParameters, l_th_box: Sequence[float], r_th_box: Sequence[float], *,
                 weak_from: float | None = None, l_th: Sequence[float] | None = None,
                 highpass_hz: float | None = None) -> ShapingGrid:
    """Return the :class:`ShapingGrid` of a tuning box (H, Ohm) on the plant ``params`` (the module docstring's rule).

    ``weak_from`` (H) is the schedule's threshold, None without one (then the top of the plant's grid box);
    ``l_th`` (H) and ``highpass_hz`` (Hz) replace the derived points and corner when given.
    """
    stiff_below = float(params.l_th_range[1])
    return ShapingGrid(
        l_th=tuple(float(v) for v in (l_th if l_th is not None else sorted(set(l_th_box)))),
        r_th=0.5 * (min(r_th_box) + max(r_th_box)),
        stiff_below=stiff_below,
        weak_from=stiff_below if weak_from is None else weak_from,
        highpass_hz=(highpass_hz if highpass_hz is not None
                     else 0.5 * resonance_frequency(params, stiff_below)))


def step_responses(params: SystemParameters, design: Design, l_th: float, r_th: float, horizon_s: float,
                   phases: int) -> tuple[np.ndarray, np.ndarray]:
    """``(e, i_inv)``, each shape (phases, n): the loop of ``design`` answering ``sin(w0 t + phi)`` from t = 0, A.

    From rest, for ``phi = pi j / phases``; ``e = i_ref - i_inv``. Superposed on any steady state this is the
    response to a step of the reference's amplitude (the internal model makes the steady state the same).
    """
    loop = closed_loop(params, design.to_statespace(), l_th, r_th)
    a, b, c, d = (np.asarray(m) for m in (loop.A, loop.B, loop.C, loop.D))
    column = LOOP_INPUTS.index("i_ref")
    rows = [LOOP_OUTPUTS.index("e"), LOOP_OUTPUTS.index("i_inv")]
    t = np.arange(round(horizon_s / params.ts)) * params.ts
    out = np.empty((2, phases, t.size))
    for j in range(phases):
        u = np.sin(params.omega0 * t + math.pi * j / phases)
        _, y, _ = scipy.signal.dlsim((a, b[:, [column]], c[rows], d[rows][:, [column]], params.ts), u)
        out[:, j] = y.T
    return out[0], out[1]


def shaped_taps(params: SystemParameters, gains: ObserverGains, grid: ShapingGrid, *, n_taps: int = 12,
                ring_weight: float = 2.0, weak_weight: float = 2.0, ridge: float = 10.0, horizon_cycles: float = 1.8,
                phases: int = 8) -> tuple[float, ...]:
    """Taps of the reference feed-forward of ``gains`` (its feedback and ``l_ff``) that minimise ringing and error.

    Minimises, over the reference steps of :func:`step_responses` (``horizon_cycles`` cycles of f0 long) at every
    ``grid.l_th`` (H; ``grid.r_th`` Ohm), ``sum |w_e e|^2 + sum |ring_weight HP(i_inv)|^2 + ridge^2 |w|^2`` subject
    to ``sum w = 1``: ``w_e`` is ``weak_weight`` from ``grid.weak_from`` on, else 1; the ringing term (``HP``:
    4th-order Butterworth high-pass at ``grid.highpass_hz``) counts only up to ``grid.stiff_below``, where the loop
    leaves the LCL resonance lightly damped; the ridge keeps the taps small, so that a large step does not ask the
    bridge for more than it has.

    Returns
    -------
    tuple of float, length ``n_taps``
        ``ObserverGains.ff_taps``; they sum to 1.

    Raises
    ------
    ValueError
        ``gains`` has no feed-forward (``l_ff`` = 0) or shapes it with ``tau_ff``, or ``n_taps`` < 1.
    """
    if gains.l_ff == 0.0 or gains.tau_ff != 0.0:
        raise ValueError("shaped_taps needs gains with a reference feed-forward (l_ff > 0) and no tau_ff low-pass")
    if n_taps < 1:
        raise ValueError(f"n_taps must be at least 1, not {n_taps}")
    if n_taps == 1:
        return (1.0,)
    highpass = scipy.signal.butter(4, grid.highpass_hz, "highpass", fs=1.0 / params.ts, output="sos")
    horizon_s = horizon_cycles / params.f0
    base_rows, tap_rows = [], []
    # without the feed-forward, and with its single tap: every column follows from these two (built once)
    designs = [build_design(params, replace(gains, l_ff=0.0, ff_taps=())),
               build_design(params, replace(gains, ff_taps=()))]
    for l_value in grid.l_th:
        weights = (weak_weight if l_value >= grid.weak_from else 1.0,
                   ring_weight if l_value <= grid.stiff_below else 0.0)
        without, single = (step_responses(params, d, l_value, grid.r_th, horizon_s, phases) for d in designs)
        for weight, signal0, signal1, filtered in ((weights[0], without[0], single[0], False),
                                                    (weights[1], without[1], single[1], True)):
            if weight == 0.0:
                continue
            if filtered:
                signal0, signal1 = (scipy.signal.sosfilt(highpass, s, axis=1) for s in (signal0, signal1))
            delta = signal1 - signal0  # the response to tap 0; tap m is it delayed by m samples
            columns = np.stack([np.pad(delta, ((0, 0), (m, 0)))[:, :delta.shape[1]] for m in range(n_taps)], axis=-1)
            base_rows.append(weight * signal0.ravel())
            tap_rows.append(weight * columns.reshape(-1, n_taps))
    matrix = np.vstack([*tap_rows, ridge * np.eye(n_taps)])
    rhs = -np.concatenate([*base_rows, np.zeros(n_taps)])
    # sum w = 1: w = e_last + N v with N the differences to the last tap
    null = np.vstack([np.eye(n_taps - 1), -np.ones((1, n_taps - 1))])
    last = np.zeros(n_taps)
    last[-1] = 1.0
    v, *_ = np.linalg.lstsq(matrix @ null, rhs - matrix @ last, rcond=None)
    return tuple(float(w) for w in last + null @ v)


def scheduled_design(params: SystemParameters, gains: ObserverGains, settings: ScheduleSettings,
                     provenance: dict[str, Any] | None = None) -> Design:
    """Build the design of ``gains`` (shaped ``ff_taps``) with the single-tap feed-forward as its weak-grid variant.

    Both realisations have the same states (the single tap is written as ``(1, 0, ..., 0)``), the same feedback and
    anti-windup: they differ only in the command's dependence on the reference and its delay line, which no
    feedback reaches, so the closed loop's poles and |S_i| are the same for both.

    Raises
    ------
    ValueError
        ``gains`` has fewer than two ``ff_taps`` (nothing to schedule).
    """
    if len(gains.ff_taps) < 2:
        raise ValueError("scheduled_design needs gains with shaped ff_taps (at least two); see shaped_taps")
    design = build_design(params, gains, provenance)
    single = build_design(params, replace(gains, ff_taps=(1.0,) + (0.0,) * (len(gains.ff_taps) - 1)))
    if not np.array_equal(np.asarray(design.antiwindup), np.asarray(single.antiwindup)):
        raise AssertionError("the two realisations' anti-windup columns differ; they must share the feedback")
    return replace(design, schedule=Schedule(settings, single.a, single.b, single.c, single.d))
