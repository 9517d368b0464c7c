"""What started a segment, in a reader's words: ``L_Th 0.53 mH``, ``150 % load``, ``grid 80 %``."""

from __future__ import annotations

import math

from gfvsi_bringup.scenario import Event, SegmentPlan
from gfvsi_interfaces import schema

__all__ = ["event_text", "segment_text"]


def event_text(event: Event) -> str:
    """Return one event as a short phrase with its unit (set-points are combined by :func:`segment_text`)."""
    name, value = event.parameter, event.value
    if event.node == schema.PLANT_NODE:
        if name == "l_th":
            return f"L_Th {float(value) * 1e3:.3g} mH"
        if name == "r_th":
            return f"R_Th {float(value):.3g} Ω"
        if name == "grid_voltage_scale":
            return f"grid {float(value) * 100:.3g} %"
        if name == "grid_frequency":
            return f"f_grid {float(value):.4g} Hz"
        if name.startswith("harmonic_") and name.endswith("_amplitude"):
            return f"h{name.split('_')[1]} {float(value) * 100:.3g} %"
        if name == "breaker":  # a unit of a fleet (gfvsi_tools.fleet) closing its breaker
            return "connects" if value == "closed" else f"breaker {value}"
    if name == "active" and value is True:
        return f"{event.node} active"
    if name == "active" and value is False:
        return ""
    return event.describe()


def segment_text(plan: SegmentPlan, s_rated_va: float) -> str:
    """Return what started a segment: its events as phrases, a changed P/Q set-point as the load in % of rated S.

    Parameters
    ----------
    plan : SegmentPlan
        The segment.
    s_rated_va : float
        Rated apparent power, VA: ``150 % load`` is sqrt(P_ref^2 + Q_ref^2) = 1.5 S_rated.
    """
    if plan.warmup or not plan.events:
        return plan.label
    phrases: list[str] = []
    load = False
    for event in plan.events:
        if event.node == schema.REFGEN_NODE and event.parameter in ("p_ref", "q_ref"):
            load = True
            continue
        text = event_text(event)
        if text:
            phrases.append(text)
    if load and plan.p_ref_w is not None and plan.q_ref_var is not None:
        s_pct = 100.0 * math.hypot(plan.p_ref_w, plan.q_ref_var) / s_rated_va
        phrases.append("no load" if s_pct == 0.0 else f"{s_pct:.3g} % load")
    return ", ".join(phrases) or plan.label
