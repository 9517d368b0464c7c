"""PR controller gains (``config/pr.yaml``): loading and validation."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from gfvsi_common.config import read_yaml, shipped_config

from .resonator import METHODS

HARMONICS = (1, 3, 5, 7)
_KEYS = {"kp", "resonant_gains", "cutoff", "discretisation", "active_damping", "feedforward"}


class GainsError(ValueError):
    """The PR gains file is missing or malformed; the message names the key and the problem."""


@dataclass(frozen=True)
class PRGains:
    """Gains of the PR current controller, SI units.

    Attributes
    ----------
    kp : float
        Proportional gain in Ohm (V of ``v_inv`` per A of error).
    resonant_gains : dict[int, float]
        Peak gain in Ohm of the resonator at ``h * omega0`` for each harmonic order ``h`` in (1, 3, 5, 7).
    cutoff : float
        Resonator cut-off ``omega_c`` in rad/s (damping ratio ``omega_c / (h omega0)``).
    discretisation : str
        ``"prewarp"`` (Tustin prewarped at each resonance), ``"tustin"`` or ``"impulse"``.
    active_damping : float
        Capacitor-current feedback gain in Ohm (``v_inv -= active_damping * i_C``, ``i_C = i_l - i_inv``); 0 = off.
    feedforward : bool
        Add the measured PCC voltage to the command.
    """

    kp: float
    resonant_gains: dict[int, float] = field(default_factory=lambda: {h: 0.0 for h in HARMONICS})
    cutoff: float = 5.0
    discretisation: str = "prewarp"
    active_damping: float = 0.0
    feedforward: bool = True

    def with_changes(self, **changes: Any) -> PRGains:
        """A copy with some fields replaced, validated."""
        return gains_from_dict({**self.as_dict(), **changes})

    def as_dict(self) -> dict[str, Any]:
        return {
            "kp": self.kp,
            "resonant_gains": dict(self.resonant_gains),
            "cutoff": self.cutoff,
            "discretisation": self.discretisation,
            "active_damping": self.active_damping,
            "feedforward": self.feedforward,
        }


def _number(where: str, key: str, value: Any, minimum: float, strict: bool) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise GainsError(f"{where}: '{key}' must be a finite number, got {value!r}")
    if value < minimum or (strict and value == minimum):
        raise GainsError(f"{where}: '{key}' must be {'>' if strict else '>='} {minimum}, got {value!r}")
    return float(value)


def gains_from_dict(data: Any, where: str = "<dict>") -> PRGains:
    """Validate a mapping (the YAML content) and return :class:`PRGains`; raises :class:`GainsError`."""
    if not isinstance(data, dict):
        raise GainsError(f"{where}: expected a mapping with keys {sorted(_KEYS)}")
    unknown = sorted(set(data) - _KEYS)
    if unknown:
        raise GainsError(f"{where}: unknown key(s) {unknown}; known: {sorted(_KEYS)}")
    if "kp" not in data:
        raise GainsError(f"{where}: missing key 'kp'")
    table = data.get("resonant_gains", {})
    if not isinstance(table, dict):
        raise GainsError(f"{where}: 'resonant_gains' must map harmonic order (1, 3, 5, 7) to a peak gain in Ohm")
    bad = sorted(set(table) - set(HARMONICS), key=str)
    if bad:
        raise GainsError(f"{where}: 'resonant_gains' has order(s) {bad}; only {HARMONICS} are supported")
    resonant = {h: _number(where, f"resonant_gains.{h}", table.get(h, 0.0), 0.0, False) for h in HARMONICS}
    method = data.get("discretisation", "prewarp")
    if method not in METHODS:
        raise GainsError(f"{where}: 'discretisation' must be one of {METHODS}, got {method!r}")
    feedforward = data.get("feedforward", True)
    if not isinstance(feedforward, bool):
        raise GainsError(f"{where}: 'feedforward' must be true or false, got {feedforward!r}")
    return PRGains(
        kp=_number(where, "kp", data["kp"], 0.0, True),
        resonant_gains=resonant,
        cutoff=_number(where, "cutoff", data.get("cutoff", 5.0), 0.0, True),
        discretisation=method,
        active_damping=_number(where, "active_damping", data.get("active_damping", 0.0), 0.0, False),
        feedforward=feedforward,
    )


#: preset -> shipped gains file (config/): ``pr`` PR with active damping, ``pr_paper`` the paper's recipe
PRESETS = {"pr": "pr.yaml", "pr_paper": "pr_paper.yaml"}


def default_gains_path(preset: str = "pr") -> Path:
    """The shipped gains file of ``preset`` (a key of :data:`PRESETS`)."""
    return shipped_config("pr_baseline", PRESETS[preset])


def load_gains(path: str | Path | None = None) -> PRGains:
    """Load and validate PR gains from ``path`` (the shipped ``config/pr.yaml`` if omitted)."""
    file = Path(path) if path is not None else default_gains_path()
    return gains_from_dict(read_yaml(file, "PR gains file", GainsError), where=str(file))

