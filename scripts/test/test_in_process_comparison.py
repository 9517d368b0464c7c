"""The default H-infinity design against PR with active damping on the in-process loop (no ROS; the same plant, PLL,
reference and controller code as the nodes), per scenario segment, with the physical limit of each segment.

Targets (the H-infinity issue): CASE-3 and case4 ``hinf`` <= ``pr`` in every segment; CASE-1 <= 1.5 x ``pr``, and
<= ``pr`` in its load steps; case4 within 3 %, no trip and its tails <= 0.1 % (the issue's 0.2 % for case4, 0.1 % for
every steady tail); case5's injected current within IEEE 519 (TDD and the individual limits) for both; the tracking
limit of every segment (the least error reachable from the run's own state at the segment's start) below each
controller's figure.

The six runs are the root conftest's ``shipped_in_process`` (case4 with ``hinf`` is shared with test_weak_grid_graph).
Marked slow: six runs and a sparse QP per segment (:mod:`gfvsi_tools.analysis.limit`), a few seconds in all.
"""

from __future__ import annotations

from collections.abc import Callable

import pytest

from gfvsi_bringup.scenario import Scenario
from gfvsi_tools.analysis.limit import segment_limit_pct
from gfvsi_tools.analysis.pipeline import analyse_run
from gfvsi_tools.in_process import InProcessRun
from inverter_plant import load_parameters

pytestmark = pytest.mark.slow
PARAMS = load_parameters()
TAIL_S = 2.0 / 60.0  # the last two cycles of a segment


def segments(in_process: Callable[[str, str], tuple[Scenario, InProcessRun]], case: str, preset: str) -> list[dict]:
    """Per segment after t = 0: RMS error %, tail RMS error % (last two cycles), tripped."""
    scenario, simulated = in_process(case, preset)
    run = simulated.data
    analysis = analyse_run(run, scenario, params=PARAMS)
    rows = []
    for segment in analysis.segments:
        if segment.plan.warmup:
            continue
        tail = (run.t >= segment.t_end - TAIL_S - 1e-9) & (run.t < segment.t_end - 1e-9)
        error = run.i_ref[tail] - run.i_inv[tail]
        rows.append({"t": segment.t_start, "rms": segment.tracking_rms_pct, "tripped": segment.tripped,
                     "tail": 100.0 * float((error**2).mean() ** 0.5) / PARAMS.i_rated_rms,
                     "plan": segment.plan, "run": run})
    return rows


@pytest.fixture(scope="module")
def results(shipped_in_process) -> dict[tuple[str, str], list[dict]]:
    return {(case, preset): segments(shipped_in_process, case, preset) for case in ("case1", "case3", "case4_weak_grid")
            for preset in ("hinf", "pr")}


def _table(results: dict, case: str) -> str:
    hinf, pr = results[(case, "hinf")], results[(case, "pr")]
    return "\n".join(f"  {case} t = {h['t']:.2f} s: hinf {h['rms']:.2f} % (tail {h['tail']:.3f}), "
                     f"pr {p['rms']:.2f} % (tail {p['tail']:.3f})" for h, p in zip(hinf, pr, strict=True))


@pytest.mark.parametrize("case", ["case3", "case4_weak_grid"])
def test_hinf_beats_pr_in_every_segment(results: dict, case: str) -> None:
    print("\n" + _table(results, case))
    for h, p in zip(results[(case, "hinf")], results[(case, "pr")], strict=True):
        assert h["rms"] <= p["rms"], f"{case} segment at {h['t']} s"


def test_case1_hinf_within_one_and_a_half_pr(results: dict) -> None:
    print("\n" + _table(results, "case1"))
    for h, p in zip(results[("case1", "hinf")], results[("case1", "pr")], strict=True):
        assert h["rms"] <= 1.5 * p["rms"], f"case1 segment at {h['t']} s"


def test_case4_hinf_rides_through_the_weak_grid(results: dict) -> None:
    rows = results[("case4_weak_grid", "hinf")]
    assert not any(row["tripped"] for row in rows)
    assert max(row["tail"] for row in rows) <= 0.1


def test_steady_tails_of_case3(results: dict) -> None:
    """The internal model at w0: the last two cycles of every CASE-3 segment within 0.1 % of rated RMS (the
    estimator's 10 mA probe at 500 Hz included: 0.02 %)."""
    assert max(row["tail"] for row in results[("case3", "hinf")]) <= 0.1


@pytest.mark.parametrize("case", ["case3", "case4_weak_grid"])
def test_the_limit_is_below_every_controller(results: dict, case: str) -> None:
    """The solver's optimum is never above what the run itself did (dv = 0 is feasible; the interior-point solver
    does not start there, so a wrong solver fails here)."""
    for preset in ("hinf", "pr"):
        for row in results[(case, preset)]:
            run, plan = row["run"], row["plan"]
            limit = segment_limit_pct(PARAMS, run.t, run.i_ref, run.i_inv, run.v_inv, plan.t_start, plan.t_end,
                                      plan.l_th_h, plan.r_th_ohm)
            print(f"  {case} {preset} t = {row['t']:.2f} s: limit {limit:.4f} %, run {row['rms']:.4f} %")
            assert limit is not None and limit <= row["rms"] * (1.0 + 1e-9)


def test_case4_hinf_within_three_percent(results: dict) -> None:
    """The weak-grid target of the H-infinity issue: every case4 segment within 3 % of rated RMS."""
    assert max(row["rms"] for row in results[("case4_weak_grid", "hinf")]) <= 3.0


def test_case1_hinf_at_most_pr_in_the_load_steps(results: dict) -> None:
    """The set-point steps of CASE-1 with the grid steady (0 -> full at 0.03 s, 150 % at 0.20 s, no load at 0.36 s)
    are tracked at least as well as by pr. Not the 20 % sag (0.12 s: pr's unit v_pcc feed-forward rejects it
    faster, a gain the S_i bound over the weak-grid box does not allow here) and not the step back to rated load
    with the voltage (0.28 s): the shaped feed-forward that keeps case5 within IEEE 519 moves the current more
    slowly on this stiff grid (about 1.2 x and 1.1 x pr; README, the trade-off table)."""
    for h, p in zip(results[("case1", "hinf")], results[("case1", "pr")], strict=True):
        if min(abs(h["t"] - t) for t in (0.03, 0.20, 0.36)) < 1e-9:
            assert h["rms"] <= p["rms"], f"case1 segment at {h['t']} s"


@pytest.mark.parametrize("preset", ["hinf", "pr"])
def test_case5_injected_current_within_ieee519(shipped_in_process, preset: str) -> None:
    """The distorted grid (emf 3rd/5th/7th at 4.5/4/3 %) with a load step: TDD <= 5 % and every harmonic group
    within its IEEE 519 limit (I_sc / I_L < 20) in every window of both segments, the load step's included."""
    scenario, simulated = shipped_in_process("case5_distorted_grid", preset)
    for segment in analyse_run(simulated.data, scenario, params=PARAMS).segments:
        if segment.plan.warmup:
            continue
        harmonics = segment.harmonics
        print(f"  case5 {preset} t = {segment.t_start:.2f} s: TDD {harmonics.tdd_max_pct:.2f} %, "
              f"limits {'pass' if harmonics.limits_pass else 'FAIL'}")
        assert harmonics.tdd_pass and harmonics.tdd_max_pct <= 5.0
        assert harmonics.limits_pass, f"case5 {preset} segment at {segment.t_start} s"
