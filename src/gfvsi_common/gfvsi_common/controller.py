"""The current-controller protocol, ROS-free: what a controller may sense, what it computes, how a step is applied.

Per control step k, the node (:mod:`gfvsi_bringup.controller_node`) and the in-process loop alike call
:func:`apply_step`::

    v         = controller.compute(sensed_k)          # unsaturated command (V); changes nothing
    v_applied = clip(v, -V_dc, V_dc)                  # active: what the bridge can realise
              | the active controller's command       # inactive: what the bridge got instead (bumpless swap)
    controller.update(v_applied)                      # commit step k with what the bridge actually got

so saturation with anti-windup and the tracking of another controller's command are one mechanism: ``update``
conditions the controller's state on the applied command, whatever made it differ from its own.

A controller sees :class:`Sensed` only: the measurements a control board has and the reference. The simulation's
:class:`GroundTruth` (the Thevenin emf and impedance in force, whether the bridge tripped) is for the plant, the
recorder and the analysis; a controller that needs the grid impedance has to estimate it, as ``hinf``'s schedule does.
The ``inverter/measurement`` record (:class:`gfvsi_interfaces.schema.Measurement`) carries both: each of its fields
is in exactly one of the two (``test_controller_protocol`` checks that).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, NamedTuple, Protocol, runtime_checkable

if TYPE_CHECKING:
    from gfvsi_interfaces.schema import Measurement

    from .design_box import DesignBox

__all__ = ["Controller", "GroundTruth", "Sensed", "apply_step"]


class Sensed(NamedTuple):
    """What a controller may see of step k, SI units.

    Attributes: ``step`` (control step k), ``t`` (s, t_k), ``i_inv`` (A, grid-side current), ``v_pcc`` (V, PCC
    voltage), ``i_l`` (A, bridge-side current), ``v_c`` (V, filter capacitor), ``i_ref`` (A, the grid-current reference
    for step k; 0 at step 0, which has none). With the system file's sensors these are their readings.
    """

    step: int
    t: float
    i_inv: float
    v_pcc: float
    i_l: float
    v_c: float
    i_ref: float

    @classmethod
    def of(cls, sample: Measurement, i_ref: float) -> Sensed:
        """Return the sensed part of a measurement with the reference ``i_ref`` (A) for its step."""
        return cls(sample.step, sample.t, sample.i_inv, sample.v_pcc, sample.i_l, sample.v_c, i_ref)


class GroundTruth(NamedTuple):
    """What only the simulation knows of a step, for the plant, the recorder and the analysis, never a controller.

    Attributes: ``v_th`` (V, Thevenin emf), ``l_th`` (H) and ``r_th`` (Ohm) in force, ``tripped`` (the bridge is off).
    """

    v_th: float
    l_th: float
    r_th: float
    tripped: bool

    @classmethod
    def of(cls, sample: Measurement) -> GroundTruth:
        """Return the ground-truth part of a measurement."""
        return cls(sample.v_th, sample.l_th, sample.r_th, sample.tripped)


@runtime_checkable
class Controller(Protocol):
    """A discrete current controller ``Sensed -> v_inv``, one call pair per control period.

    A controller may also define ``notice() -> str | None``: a line for the node's log about the step just committed
    (e.g. that it changed its running realisation), None when there is nothing to say; it is read after each update.
    """

    #: the :class:`Sensed` fields it reads (documentation, and checked against Sensed's fields)
    inputs: tuple[str, ...]
    #: the grid the controller was designed for (None: its file does not say)
    design_box: DesignBox | None

    def compute(self, sensed: Sensed) -> float:
        """Return the unsaturated command ``v`` (V) of step ``sensed.step``; changes no state.

        Calling it twice with the same samples gives the same value (it may cache the pending step).
        """
        ...

    def update(self, v_applied: float) -> None:
        """Commit the step last computed, with the command ``v_applied`` (V) the bridge actually got.

        The clip to +-V_dc when this controller is active, the active controller's command when it is not.
        """
        ...

    def reset(self) -> None:
        """Return to the state before the first step."""
        ...


def apply_step(controller: Controller, sensed: Sensed, v_limit: float, forced: float | None = None) -> float:
    """Run one step of ``controller``; return the command the bridge gets (V).

    Parameters
    ----------
    controller : Controller
    sensed : Sensed
        The samples and reference of this step.
    v_limit : float
        The bridge's limit, V (the dc-bus voltage V_dc).
    forced : float, optional
        The command another (the active) controller put on the bridge, V; this controller then tracks it.

    Returns
    -------
    float
        ``clip(compute(sensed), v_limit)``, or ``forced``; the controller is updated with it.
    """
    v = controller.compute(sensed)
    if forced is None:  # the clip, inline: this runs once per controller and step
        forced = v_limit if v > v_limit else (-v_limit if v < -v_limit else v)
    controller.update(forced)
    return forced
