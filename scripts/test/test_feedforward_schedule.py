"""The default H-infinity design's feed-forward schedule on the in-process loop (the nodes' own code, no ROS).

The design runs its shaped reference feed-forward on a stiff grid and the single-tap one on a weak grid, from the
online L_Th estimate of :mod:`hinf_controller.grid_estimate` (probe at 500 Hz). Facts checked per shipped scenario:
the estimate reads the plant's L_Th (to 5 %) once a window is clear of the last event (to 10 % over a load step,
whose transient leaks a little into the probe's bin); case4's weak grid
(4.6 mH) is recognised before its 150 % step, and the weak-grid realisation takes over exactly at that step (a
reference change), not in the steady state between; on the stiff grids of CASE-1, CASE-3 and case5 it never runs.
"""

from __future__ import annotations

import numpy as np
import pytest

import gfvsi_tools.in_process as in_process
from gfvsi_bringup.scenario import shipped_scenario
from gfvsi_bringup.scenario_file import load_scenario_file
from gfvsi_common.controller import Sensed
from hinf_controller.runtime import StateSpaceController
from inverter_plant import load_parameters

pytestmark = pytest.mark.slow
PARAMS = load_parameters()


class _Recording:
    """Preset ``hinf``'s controller, recording per step the running realisation and the estimate (H, or NaN)."""

    def __init__(self, controller: StateSpaceController) -> None:
        self.controller, self.weak, self.l_th = controller, [], []
        self.inputs, self.design_box = controller.inputs, controller.design_box

    def compute(self, sensed: Sensed) -> float:
        return self.controller.compute(sensed)

    def update(self, v_applied: float) -> None:
        self.controller.update(v_applied)
        self.weak.append(self.controller.weak_variant)
        estimate = self.controller.estimator.l_th_h
        self.l_th.append(np.nan if estimate is None else estimate)

    def reset(self) -> None:
        self.controller.reset()


def _run(case: str, monkeypatch: pytest.MonkeyPatch) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(t, weak realisation running, L_Th estimate) per step of ``case`` with ``hinf``, from t = 0."""
    recorded: dict[str, _Recording] = {}
    original = in_process.build_controller

    def recording(name: str, params: object, system: object = None) -> object:
        backend = original(name, params, system)
        if name == "hinf":
            recorded[name] = _Recording(backend)
            return recorded[name]
        return backend

    monkeypatch.setattr(in_process, "build_controller", recording)
    scenario = load_scenario_file(shipped_scenario(f"{case}.yaml"), "hinf")
    run = in_process.simulate_scenario(scenario).data
    after = run.t >= 0.0
    return run.t[after], np.array(recorded["hinf"].weak)[after], np.array(recorded["hinf"].l_th)[after]


def test_case4_switches_to_the_weak_grid_feedforward_at_its_step(monkeypatch: pytest.MonkeyPatch) -> None:
    t, weak, l_th = _run("case4_weak_grid", monkeypatch)
    assert np.allclose(l_th[t < 0.1], 1.0e-4, rtol=0.05)
    assert np.allclose(l_th[(t >= 0.16) & (t < 0.19)], 4.6e-3, rtol=0.05)  # 50 ms window, clear of the transient
    # windows over the 150 % step: its transient leaks a little into the probe's bin (4.3-4.9 mH measured)
    assert np.allclose(l_th[t >= 0.19], 4.6e-3, rtol=0.1) and l_th[-1] == pytest.approx(4.6e-3, rel=0.05)
    first = t[np.argmax(weak)]
    print(f"case4: weak-grid realisation from t = {first:.5f} s; estimate {l_th[t < 0.19][-1] * 1e3:.3f} mH")
    assert not weak[t < 0.19].any() and weak[t >= first].all()
    assert 0.19 <= first < 0.19 + 2 * PARAMS.ts  # at the set-point step (the reference changes at 0.19 s)


@pytest.mark.parametrize(("case", "l_th_end"), [("case1", 2.65e-4), ("case3", 5.3e-4),
                                                ("case5_distorted_grid", 2.65e-4)])
def test_a_stiff_grid_keeps_the_shaped_feedforward(case: str, l_th_end: float,
                                                   monkeypatch: pytest.MonkeyPatch) -> None:
    _, weak, l_th = _run(case, monkeypatch)
    print(f"{case}: estimate {np.nanmin(l_th) * 1e3:.3f} .. {np.nanmax(l_th) * 1e3:.3f} mH")
    assert not weak.any()
    assert np.nanmin(l_th) >= 0.0  # a passive grid: no window read as one is kept (a sag's are refused)
    assert l_th[-1] == pytest.approx(l_th_end, rel=0.05)
