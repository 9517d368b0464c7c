"""The second shipped inverter (5 kVA, 230 V / 50 Hz, 10 kHz) through real nodes over DDS: the paper's CASE-1..3
and the weak grid of case4, each per unit of Table I (``written_for``), with its own shipped ``hinf`` design, and
each judged by the analysis on this inverter's rated values.

Facts checked, per run: every node ran the 5 kVA system (the run's copy) and the hinf design found beside it; the
analysis reports this inverter's ratings (5000 / 230 A RMS, 230 V, 50 Hz) and computes each tracking error on its
rated current; the PCC voltage is 230 sqrt(2) V; each segment's steady P and Q are its set-points per unit of 5 kVA
(0.95 + j 0.31225 pu at rated load); no trip; the tails (the last two cycles of each segment) are within 0.1 % of
rated current but CASE-1's last (measured 0.19 %: two cycles after the step from rated to no load the 10 kHz loop
is still settling; Table I's 20 kHz one reaches 0.09 %). case4's jump is to SCR 3 of this inverter (its L_Th
computed from the rating), outside the system's 0-3 mH box and inside the 0-12.1 mH box its hinf design was
tuned for.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from rclpy.parameter import Parameter, parameter_dict_from_yaml_file

from gfvsi_bringup.runner import run_scenario
from gfvsi_bringup.scenario import shipped_scenario
from gfvsi_tools.analysis import analyse_bag, build_report
from gfvsi_tools.analysis.bag_reader import read_run
from hinf_controller.design_file import default_design_path, load_design
from inverter_plant import load_parameters
from inverter_plant.parameters import default_parameters_path

pytestmark = pytest.mark.graph
SYSTEM = default_parameters_path().with_name("system_5kva_230v_50hz.yaml")
PARAMS = load_parameters(SYSTEM)
#: the steady P, Q (mean of the last cycles) against the set-point, % of rated power: the tails' 0.1 % of rated
#: current moves the power by about as much, and the PLL's angle of the measured voltage by ~0.01 %
POWER_TOL_PCT = 0.5
TAIL_LIMIT_PCT = 0.1
#: CASE-1's step to no load, the one tail above the target (0.189 % measured in process, which the bag equals)
NO_LOAD_TAIL_PCT = 0.2
#: the PCC voltage from the segment's measured P, Q behind its grid impedance: 1e-5 to 5e-5 measured (the P, Q are
#: the mean of the last cycles, the RMS is over the last two)
PCC_TOL = 1e-3


def _pcc_rms(e_rms: float, z_th: complex, s_va: complex) -> float:
    """|V| (V RMS) at the PCC: ``V = E + Z_th I`` with ``I = conj(S / V)`` the current delivering S there."""
    v = complex(e_rms)
    for _ in range(100):  # a contraction: |Z_th S| / V^2 is below 0.4 on these grids
        v = e_rms + z_th * (s_va / v).conjugate()
    return abs(v)


@pytest.mark.parametrize("case", ["case1", "case2", "case3", "case4_weak_grid"])
def test_the_second_inverter_runs_the_papers_cases_and_is_judged_on_its_ratings(tmp_path: Path, case: str) -> None:
    result = run_scenario(shipped_scenario(f"{case}.yaml"), tmp_path / "run", "hinf", show=lambda _line: None,
                          composed=True, system=SYSTEM)
    run_dir = result.out
    started = {key: Parameter.from_parameter_msg(message).value for key, message in parameter_dict_from_yaml_file(
        str(run_dir / "parameters.yaml"), target_nodes=["/hinf_controller"]).items()}
    assert started["system_file"] == str((run_dir / "system.yaml").resolve())
    assert Path(started["design_file"]) == Path(default_design_path("hinf", SYSTEM))
    assert load_design(started["design_file"], plant=PARAMS).design_box is not None

    run = read_run(run_dir / "bag")
    assert run.ts == PARAMS.ts
    last = run.t >= run.t[-1] - 2.0 / PARAMS.f0
    analysis = analyse_bag(run_dir)
    assert analysis.params.s_rated == PARAMS.s_rated and not analysis.trips
    rated = json.loads(build_report([analysis], tmp_path / "analysis").summary_json.read_text())["rated"]
    assert rated == {"i_rms_a": PARAMS.s_rated / PARAMS.v_rms, "s_va": PARAMS.s_rated, "v_rms_v": PARAMS.v_rms,
                     "f0_hz": PARAMS.f0}
    # the PCC voltage of this inverter's 230 V grid behind the last segment's impedance, at the power it carries
    end = analysis.segments[-1]
    z_th = (end.plan.r_th_ohm or 0.0) + 1j * PARAMS.omega0 * (end.plan.l_th_h or 0.0)
    v_rms = float(np.sqrt(np.mean(run.v_pcc[last] ** 2)))
    assert v_rms == pytest.approx(_pcc_rms(PARAMS.v_rms, z_th, end.p_w + 1j * end.q_var), rel=PCC_TOL)
    for segment in analysis.segments:
        if segment.plan.warmup:
            continue
        assert not segment.tripped
        assert segment.tracking_rms_pct == pytest.approx(100.0 * segment.tracking_rms_a / PARAMS.i_rated_rms)
        limit = NO_LOAD_TAIL_PCT if case == "case1" and segment.plan.p_ref_w == 0.0 and segment.plan.events else \
            TAIL_LIMIT_PCT
        assert segment.tail_rms_pct is not None and segment.tail_rms_pct <= limit, segment.plan.label
        if segment.plan.p_ref_w is not None and segment.p_w is not None:
            # no load, rated (0.95 pu at pf 0.95) or 150 % of it: Table I's watts per unit of this rating
            assert round(segment.plan.p_ref_w / PARAMS.s_rated, 9) in (0.0, 0.95, 1.425), segment.plan.label
            for measured, wanted in ((segment.p_w, segment.plan.p_ref_w), (segment.q_var, segment.plan.q_ref_var)):
                assert abs(measured - wanted) <= POWER_TOL_PCT / 100.0 * PARAMS.s_rated, segment.plan.label
    if case == "case4_weak_grid":
        l_th = max(s.plan.l_th_h for s in analysis.segments if s.plan.l_th_h is not None)
        scr = PARAMS.l_base / l_th  # the short-circuit ratio of an inductive grid
        assert scr == pytest.approx(3.0, rel=0.01) and l_th > PARAMS.l_th_range[1]
