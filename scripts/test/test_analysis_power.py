"""P and Q per cycle from v_pcc and i_inv against the scenario's set-points."""

from __future__ import annotations

import numpy as np
import pytest

from gfvsi_tools.analysis import analyse_bag
from gfvsi_tools.analysis.synthetic import write_run_bag, write_scenario
from inverter_plant import load_parameters

P = load_parameters()
W = 2 * np.pi * P.f0


@pytest.mark.parametrize(("p_w", "q_var"), [(11000.0, 0.0), (6000.0, 3000.0), (8000.0, -4000.0)])
def test_known_p_and_q_recovered(tmp_path, p_w, q_var):
    # Current from the paper's reference law, i = sqrt(2) S/V sin(theta - atan(Q/P)), plus 3 % of 5th in i and
    # 2 % of 3rd in v; fundamental P and Q must come back within 0.1 % of the apparent power.
    n = 2000
    t = np.arange(n) * P.ts
    s = np.hypot(p_w, q_var)
    v = np.sqrt(2) * P.v_rms * (np.sin(W * t + 0.4) + 0.02 * np.sin(3 * W * t))
    i_amp = np.sqrt(2) * s / P.v_rms
    i = i_amp * np.sin(W * t + 0.4 - np.arctan2(q_var, p_w)) + 0.03 * i_amp * np.sin(5 * W * t)
    run = tmp_path / "run"
    write_run_bag(run / "bag", i_inv=i, v_pcc=v, i_ref=i, ts=P.ts)
    write_scenario(run, {"duration_s": n * P.ts, "initial": {"pll_refgen": {"p_ref": p_w, "q_ref": q_var}},
                         "events": []})
    (segment,) = analyse_bag(run / "bag").segments
    assert segment.p_w == pytest.approx(p_w, abs=1e-3 * s)
    assert segment.q_var == pytest.approx(q_var, abs=1e-3 * s)
    assert abs(segment.p_err_w) <= 1e-3 * s and abs(segment.q_err_var) <= 1e-3 * s
    # Every cycle, not only the steady-state mean.
    assert np.allclose(segment.power.p_w, p_w, atol=1e-3 * s)
    assert np.allclose(segment.power.q_var, q_var, atol=1e-3 * s)
