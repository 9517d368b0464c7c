"""PR controller gains (``config/pr.yaml``): loading and validation."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Any, Literal, get_args

from pydantic import Field, field_validator, model_validator

from gfvsi_common.config import ConfigModel, ParameterError, load_model, shipped_config, validate
from gfvsi_common.design_box import DesignBox
from inverter_plant import SystemParameters
from inverter_plant.identity import check_made_for, file_for_system

from .resonator import Method

HarmonicOrder = Literal[1, 3, 5, 7]
HARMONICS: tuple[HarmonicOrder, ...] = get_args(HarmonicOrder)


class GainsError(ParameterError):
    """The PR gains file is missing or malformed; the message names the key and the problem."""


class PRGains(ConfigModel):
    """Gains of the PR current controller, SI units; the YAML keys (``config/pr.yaml``) carry the unit.

    Attributes
    ----------
    kp : float
        Proportional gain in Ohm (V of ``v_inv`` per A of error), > 0; key ``kp_ohm``.
    resonant_gains : dict[int, float]
        Peak gain in Ohm (>= 0) of the resonator at ``h * omega0`` for each harmonic order ``h`` in (1, 3, 5, 7), an
        order left out is 0; key ``resonant_gains_ohm``.
    cutoff : float
        Resonator cut-off ``omega_c`` in rad/s (damping ratio ``omega_c / (h omega0)``), > 0; key ``cutoff_rad_s``.
    discretisation : str
        ``"prewarp"`` (Tustin prewarped at each resonance), ``"tustin"`` or ``"impulse"``.
    active_damping : float
        Capacitor-current feedback gain in Ohm (``v_inv -= active_damping * i_C``, ``i_C = i_l - i_inv``), >= 0;
        0 = off; key ``active_damping_ohm``.
    feedforward : bool
        Add the measured PCC voltage to the command.
    feedback : {'i_inv', 'i_l'}
        The current the PR loop regulates: the grid current ``i_inv`` or the inverter-side current ``i_l``.
    capacitor_correction : bool
        With ``i_l`` feedback: add the capacitor current ``C_f dv_pcc/dt`` (a backward difference of the measured
        PCC voltage) to the reference, so that ``i_l``'s reference is the grid-current reference plus the current the
        filter capacitor draws.
    design_box : DesignBox or None
        The grid the gains were designed and checked for (:mod:`gfvsi_common.design_box`); None if not said.
    plant : dict or None
        The stamp of the inverter the gains were made for (:func:`inverter_plant.identity.plant_stamp`); None if
        the file records none.
    """

    kp: float = Field(alias="kp_ohm", gt=0.0)
    resonant_gains: dict[HarmonicOrder, Annotated[float, Field(ge=0.0)]] = Field(
        default_factory=dict, alias="resonant_gains_ohm")
    cutoff: float = Field(5.0, alias="cutoff_rad_s", gt=0.0)
    discretisation: Method = "prewarp"
    active_damping: float = Field(0.0, alias="active_damping_ohm", ge=0.0)
    feedforward: bool = True
    feedback: Literal["i_inv", "i_l"] = "i_inv"
    capacitor_correction: bool = False
    design_box: DesignBox | None = None
    plant: dict[str, Any] | None = None

    @field_validator("resonant_gains")
    @classmethod
    def _every_order(cls, value: dict[int, float]) -> dict[int, float]:
        return {h: value.get(h, 0.0) for h in HARMONICS}

    @model_validator(mode="after")
    def _correction_needs_il(self) -> PRGains:
        if self.capacitor_correction and self.feedback != "i_l":
            raise ValueError("capacitor_correction corrects an i_l reference: it needs feedback: i_l")
        return self

    def with_changes(self, **changes: Any) -> PRGains:
        """Return a copy with some fields (attribute names) replaced, validated."""
        return validate(self.model_dump() | changes, PRGains, "PRGains.with_changes", error=GainsError, by_name=True)

    def as_dict(self) -> dict[str, Any]:
        """Return the gains as the content of a gains file (its keys)."""
        data = self.model_dump(by_alias=True, exclude={"design_box", "plant"})
        data |= {} if self.design_box is None else {"design_box": self.design_box.as_dict()}
        return data if self.plant is None else data | {"plant": self.plant}


def gains_from_dict(data: Any, where: str = "<dict>") -> PRGains:
    """Validate a mapping (the YAML content) and return :class:`PRGains`.

    Raises :class:`GainsError` naming every bad key.
    """
    return validate(data, PRGains, where, error=GainsError)


#: preset -> its gains file's name (Table I's in config/, another system's in its folder): ``pr`` PR with active
#: damping, ``pr_paper`` the paper's recipe, ``pr_paper_il`` the paper's recipe on the inverter-side current with
#: the capacitor-current correction; ``pr_design --recipe PRESET`` makes each
PRESETS = {"pr": "pr.yaml", "pr_paper": "pr_paper.yaml", "pr_paper_il": "pr_paper_il.yaml"}


def default_gains_path(preset: str = "pr", system: str | Path | SystemParameters | None = None) -> Path:
    """Return the gains file of ``preset`` (a key of :data:`PRESETS`) for the inverter ``system``.

    ``system`` is its system file (or its parameters; None: the shipped Table I); the file is found as
    :func:`inverter_plant.identity.file_for_system` says (for another inverter: ``<system>/<file>`` beside its
    system file).

    Raises
    ------
    inverter_plant.identity.NoFileForSystem
        No gains of ``preset`` for that inverter: one line naming the command that makes them.
    """
    def make(system_file: str, target: Path) -> str:
        return f"pr_design --system {system_file} --recipe {preset} --out {target}"

    return file_for_system(shipped_config("pr_baseline", PRESETS[preset]), PRESETS[preset], system, make)


def load_gains(path: str | Path | None = None, plant: SystemParameters | None = None) -> PRGains:
    """Load and validate PR gains from ``path`` (the shipped ``config/pr.yaml`` if omitted).

    :class:`GainsError` names the file, and the line and key of every problem. With ``plant`` (the system the
    gains are to run on), gains stamped for another inverter are refused (:class:`inverter_plant.identity.
    PlantMismatch`); a file without a stamp is accepted (:func:`inverter_plant.identity.check_made_for` says so).
    """
    file = path if path is not None else default_gains_path()
    gains = load_model(file, PRGains, "PR gains file", GainsError)
    if plant is not None:
        check_made_for(gains.plant, plant, str(file))
    return gains

