"""The exported C controller closes the loop over DDS: the hinf node with ``backend: c`` (float32, gcc, ctypes) runs a
weak-grid scenario as the Python runtime does, within issue #28's 0.05 V (command) and 0.01 A (currents)."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest

from gfvsi_bringup.runner import run_scenario
from gfvsi_tools.analysis.bag_reader import read_run
from inverter_plant import load_parameters

pytestmark = pytest.mark.graph
PARAMS = load_parameters()
TS = PARAMS.ts

# On L_Th = 4.6 mH the estimator reads the weak grid within the first 90 ms; the set-point step then switches the
# feed-forward to the weak-grid realisation (step 1801) and saturates the command for a step: the schedule, the
# estimator and the clamp all act in both runs.
SCENARIO = """duration_s: 0.12
controller: hinf
initial:
  inverter_plant: {l_th: 4.6e-3, r_th: 0.0}
  pll_refgen: {p_ref: 5000.0, q_ref: 0.0}
events:
  - {t_s: 0.09, node: pll_refgen, parameter: p_ref, value: 10450.0}
"""
SWITCH = re.compile(r"step (\d+): weak-grid feed-forward from here")


def test_the_c_backend_runs_the_scenario_as_the_python_runtime(tmp_path: Path,
                                                               monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("GFVSI_CACHE_DIR", str(tmp_path / "cache"))  # the node builds the library itself, here
    scenario = tmp_path / "weak.yaml"
    scenario.write_text(SCENARIO)
    runs, switches = {}, {}
    for backend in ("python", "c"):
        result = run_scenario(scenario, tmp_path / backend, show=lambda _line: None, udp_only=True, backend=backend)
        runs[backend] = read_run(result.bag)
        log = (result.out / "logs" / "hinf_controller.log").read_text()
        built = "CStateSpaceController" if backend == "c" else "StateSpaceController"
        assert f", {built} reading " in log and f"backend {backend}, c_real float32;" in log
        switches[backend] = [int(step) for step in SWITCH.findall(log)]
    assert list((tmp_path / "cache" / "c_backend").glob("*/libhinf_controller_float32_*.so")), "built in the cache"
    python, c = runs["python"], runs["c"]
    assert c.n_steps == python.n_steps == round(0.12 / TS)
    assert switches["c"] == switches["python"] == [1801]
    assert python.i_l is not None and c.i_l is not None
    dv = float(np.max(np.abs(c.v_inv - python.v_inv)))
    di = float(max(np.max(np.abs(c.i_inv - python.i_inv)), np.max(np.abs(c.i_l - python.i_l))))
    print(f"C float32 vs Python over DDS: |dv_inv| <= {dv:.4f} V, |di| <= {di:.5f} A; max |v_inv| "
          f"{np.max(np.abs(python.v_inv)):.1f} V")
    assert np.max(np.abs(python.v_inv)) == np.max(np.abs(c.v_inv)) == PARAMS.v_dc  # the clamp acted in both
    assert not np.array_equal(c.v_inv, python.v_inv), "float32 must differ from float64, or the C did not run"
    assert dv <= 0.05 and di <= 0.01
