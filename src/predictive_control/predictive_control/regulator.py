"""What the deadbeat and the MPC controller share: the exosystem states from the samples, the step's bookkeeping.

Both compute the command from the error coordinates of :mod:`.model` (``e_z = z - Pi w``) and differ only in the
feedback ``e_v = f(e_z, w)``. Per step: :meth:`RegulatorController.compute` forms ``z`` and ``w`` from the sensed
values, the PCC estimator's prior and the previous reference sample, and changes nothing;
:meth:`RegulatorController.update` commits that step with the command the bridge got (``v_d`` of the next step is
exactly it: saturation, another controller's command during a swap and this controller's own are one case, so
there is nothing to wind up and a swap is bumpless).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, NamedTuple

import numpy as np

from gfvsi_common.controller import Sensed
from gfvsi_common.design_box import DesignBox

from .model import PccEstimator, PredictionModel

if TYPE_CHECKING:
    import control

__all__ = ["RegulatorController", "linear_law"]

INPUTS = ("i_inv", "v_pcc", "i_l", "v_c", "i_ref")  # the Sensed fields read


class _Pending(NamedTuple):
    w_pcc: np.ndarray
    i_ref: float
    error: np.ndarray
    w: np.ndarray


class RegulatorController:
    """Base of the model-based controllers: subclasses implement :meth:`feedback`.

    Parameters
    ----------
    model : PredictionModel
    pcc_bandwidth_hz : float
        Bandwidth of the PCC estimator (:class:`.model.PccEstimator`), Hz.
    design_box : DesignBox or None
        The grid the tuning was checked for.
    """

    inputs: tuple[str, ...] = INPUTS

    def __init__(self, model: PredictionModel, pcc_bandwidth_hz: float, design_box: DesignBox | None) -> None:
        self.model = model
        self.design_box: DesignBox | None = design_box
        self._pcc = PccEstimator(model.rotation, pcc_bandwidth_hz, model.ts)
        self._v_d = 0.0  # the command applied over the present period, V
        self._i_ref_previous = 0.0  # A
        self._pending: _Pending | None = None

    def feedback(self, error: np.ndarray, w: np.ndarray) -> float:
        """Return the error command ``e_v`` (V) for the error state ``error`` (shape (4,)) and exosystem ``w``."""
        raise NotImplementedError

    def compute(self, sensed: Sensed) -> float:
        """Return the command (V, not yet limited) for the sensed values of this step; changes no state."""
        w_pcc = self._pcc.posterior(sensed.v_pcc)
        w_ref = self.model.from_samples @ (sensed.i_ref, self._i_ref_previous)
        w = np.concatenate([w_pcc, w_ref])
        z = np.array([sensed.i_l, sensed.v_c, sensed.i_inv, self._v_d])
        error = z - self.model.pi @ w
        self._pending = _Pending(w_pcc, sensed.i_ref, error, w)
        return float(self.model.gamma @ w) + self.feedback(error, w)

    @property
    def last_step(self) -> tuple[np.ndarray, np.ndarray]:
        """``(e_z, w)`` of the step last computed, shapes (4,) and (4,)."""
        if self._pending is None:
            raise RuntimeError("no step computed since the last update()")
        return self._pending.error, self._pending.w

    def update(self, v_applied: float) -> None:
        """Commit the step last computed: ``v_applied`` (V) is what the bridge applies over the next period."""
        if self._pending is None:
            raise RuntimeError("update() needs a compute() of the step first")
        self._pcc.commit(self._pending.w_pcc)
        self._i_ref_previous = self._pending.i_ref
        self._v_d = float(v_applied)
        self._pending = None

    def reset(self) -> None:
        """Forget every state: the PCC estimate, the previous reference and command."""
        self._pcc.reset()
        self._v_d = 0.0
        self._i_ref_previous = 0.0
        self._pending = None


def linear_law(model: PredictionModel, gain: np.ndarray, pcc_bandwidth_hz: float) -> control.StateSpace:
    """Return ``e_v = gain e_z`` with the PCC estimator as a discrete LTI system (no limit on the command).

    Inputs ``i_ref, i_inv, v_pcc, i_l, v_c`` (A, A, V, A, V), output ``v_inv`` (V); states the command applied
    over the period (V), the estimator's prior (V, 2) and the previous reference (A), as the controller holds them.
    For :func:`inverter_plant.sampled_loop.closed_loop`.
    """
    import control  # here: the controllers' per-step path must not load python-control

    estimator = PccEstimator(model.rotation, pcc_bandwidth_hz, model.ts)
    # v = K z + G w with G = gamma - K Pi; w_pcc = M prior + L v_pcc, w_ref = T [i_ref, i_ref_prev]
    g = model.gamma - gain @ model.pi
    m_prior = np.eye(2) - np.outer(estimator.gain, [1.0, 0.0])
    g_ref = g[2:] @ model.from_samples
    d = np.array([[g_ref[0], gain[2], g[:2] @ estimator.gain, gain[0], gain[1]]])
    c = np.array([[gain[3], *(g[:2] @ m_prior), g_ref[1]]])
    a = np.zeros((4, 4))
    b = np.zeros((4, 5))
    a[0], b[0] = c[0], d[0]  # v_d[k+1] = v[k]
    a[1:3, 1:3], b[1:3, 2] = model.rotation @ m_prior, model.rotation @ estimator.gain
    b[3, 0] = 1.0  # i_ref[k] is the next step's previous reference
    return control.ss(a, b, c, d, model.ts, inputs=["i_ref", "i_inv", "v_pcc", "i_l", "v_c"], outputs="v_inv",
                      states=["v_d", "w_pcc_prior_1", "w_pcc_prior_2", "i_ref_previous"])
