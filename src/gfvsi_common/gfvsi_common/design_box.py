"""The grid a current controller was designed for: ranges of the plant's grid parameters.

A controller's design file (H-infinity) or gains file (PR) says, under ``design_box``, the Thevenin grid it was
designed and verified for::

    design_box: {l_th_h: [0.0, 5.0e-3], r_th_ohm: [0.0, 0.05]}

The keys are the plant node's parameter names (``l_th``, ``r_th``) with their unit. A run may take the grid outside
the box (the plant allows it); the runner and the report then warn that the controller runs off its design.
"""

from __future__ import annotations

from typing import Annotated

from pydantic import AfterValidator, Field

from .config import ConfigModel, FromList

__all__ = ["BOUNDED", "DesignBox", "Range"]


def _ordered(value: tuple[float, float]) -> tuple[float, float]:
    if not 0.0 <= value[0] <= value[1]:
        raise ValueError(f"must be [min, max] with 0 <= min <= max, got {list(value)}")
    return value


#: [min, max] of a grid-impedance range, 0 <= min <= max (a two-item list in YAML)
Range = Annotated[tuple[float, float], FromList, AfterValidator(_ordered)]

#: plant parameter -> (symbol, unit, scale to the unit of the message): how a range is written for a reader
_SHOWN = {"l_th": ("L_Th", "mH", 1e3), "r_th": ("R_Th", "Ohm", 1.0)}


class DesignBox(ConfigModel):
    """Closed ranges of the Thevenin grid inductance ``l_th`` (H; key ``l_th_h``) and resistance ``r_th`` (Ohm)."""

    l_th: Range = Field(alias="l_th_h")
    r_th: Range = Field(alias="r_th_ohm")

    def contains(self, parameter: str, value: float) -> bool:
        """Whether the plant parameter ``parameter`` (``l_th`` or ``r_th``) at ``value`` lies in the box."""
        bounds: Range = getattr(self, parameter)
        lo, hi = bounds
        return lo <= value <= hi

    @staticmethod
    def show(parameter: str, value: float) -> str:
        """Return ``value`` of ``parameter`` as a reader wants it, e.g. ``L_Th = 4.6 mH``."""
        symbol, unit, scale = _SHOWN[parameter]
        return f"{symbol} = {value * scale:.4g} {unit}"

    def range_text(self, parameter: str) -> str:
        """Return the range of ``parameter`` as text, e.g. ``L_Th in [0, 5 mH]``."""
        symbol, unit, scale = _SHOWN[parameter]
        lo, hi = getattr(self, parameter)
        return f"{symbol} in [{lo * scale:.4g}, {hi * scale:.4g} {unit}]"

    def as_dict(self) -> dict[str, list[float]]:
        """Return the box as the content of a ``design_box`` key."""
        return {"l_th_h": list(self.l_th), "r_th_ohm": list(self.r_th)}


#: the plant parameters a DesignBox bounds
BOUNDED = tuple(DesignBox.model_fields)
