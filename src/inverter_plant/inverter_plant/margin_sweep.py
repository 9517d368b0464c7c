"""Loop margins along the grid-strength axis: where a controller's sampled-data loop loses robustness and stability.

For a discrete controller (any python-control system whose inputs :mod:`inverter_plant.sampled_loop` knows) and each
grid impedance on a log-spaced L_Th axis at given R_Th values (by default both ends of the system file's
``r_th_range_ohm``): :func:`inverter_plant.sampled_loop.analyse_loop`
(stability with the one-sample delay and the ZOH, peak |S_i|, gain and phase margins, slowest loop-mode damping).
Per R_Th, the L_Th where |S_i| first exceeds :data:`SI_LIMIT` and where stability is lost, each refined by bisection
between grid points.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import asdict
from typing import Any

import control
import numpy as np

from .parameters import SystemParameters
from .sampled_loop import LoopPoint, analyse_loop

__all__ = ["SI_LIMIT", "boundary", "l_th_axis", "margin_sweep", "scr"]

SI_LIMIT = 2.0  # |S_i| above this: modulus margin below 0.5, the usual robustness floor
_BISECTIONS = 30  # halvings of the bracketing interval: about 1e-9 of its width, far below any L_Th that matters


def l_th_axis(l_th_max: float = 1e-2, points: int = 41) -> np.ndarray:
    """0 and ``points - 1`` log-spaced values from 10 uH to ``l_th_max`` (H)."""
    return np.concatenate([[0.0], np.logspace(-5.0, math.log10(l_th_max), points - 1)])


def scr(params: SystemParameters, l_th: float) -> float:
    """Short-circuit ratio of the grid behind ``l_th`` (H): ``V^2 / (w0 L_Th) / S_rated`` (inf for 0)."""
    return math.inf if l_th <= 0.0 else params.v_rms**2 / (params.omega0 * l_th) / params.s_rated


def boundary(condition: Callable[[float], bool], l_th: np.ndarray, holds: Sequence[bool]) -> float | None:
    """Find the first L_Th (H) on the axis where ``condition`` stops holding, refined by bisection; None if never."""
    for k in range(1, len(l_th)):
        if holds[k - 1] and not holds[k]:
            low, high = float(l_th[k - 1]), float(l_th[k])
            for _ in range(_BISECTIONS):
                middle = 0.5 * (low + high)
                low, high = (middle, high) if condition(middle) else (low, middle)
            return high
        if not holds[k - 1]:
            return float(l_th[k - 1])
    return None


def margin_sweep(params: SystemParameters, controller: control.StateSpace, l_th: np.ndarray,
                   r_th_values: Sequence[float] | None = None) -> dict[str, Any]:
    """Grid results and boundaries of one controller (see the module docstring).

    ``r_th_values`` (Ohm): None for both ends of ``params.r_th_range`` (resistance only damps: the ends bound it).

    Returns
    -------
    dict
        ``points``: one :class:`LoopPoint` as a dict (plus ``scr``) per L_Th and R_Th; ``boundaries``: per R_Th (key
        ``f"{r_th:g}"``) ``l_th_unstable_h``, ``scr_unstable``, ``l_th_si_above_2_h``, ``scr_si_above_2`` (None:
        not on the axis; 0: already at its start) and ``si_peak_max``.
    """
    result: dict[str, Any] = {"points": [], "boundaries": {}}
    for r_th in (tuple(dict.fromkeys(params.r_th_range)) if r_th_values is None else r_th_values):
        points: list[LoopPoint] = [analyse_loop(params, controller, float(value), r_th) for value in l_th]
        result["points"] += [asdict(p) | {"scr": scr(params, p.l_th)} for p in points]

        def stable(value: float, r_th: float = r_th) -> bool:
            return analyse_loop(params, controller, value, r_th).stable

        def robust(value: float, r_th: float = r_th) -> bool:
            point = analyse_loop(params, controller, value, r_th)
            return point.stable and point.si_peak <= SI_LIMIT

        lost = boundary(stable, l_th, [p.stable for p in points])
        fragile = boundary(robust, l_th, [p.stable and p.si_peak <= SI_LIMIT for p in points])
        result["boundaries"][f"{r_th:g}"] = {
            "l_th_unstable_h": lost, "scr_unstable": None if lost is None else scr(params, lost),
            "l_th_si_above_2_h": fragile, "scr_si_above_2": None if fragile is None else scr(params, fragile),
            "si_peak_max": max(p.si_peak for p in points),
        }
    return result
