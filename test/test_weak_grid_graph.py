"""The weak-grid scenarios through real node processes over DDS: case4 with the default H-infinity design runs to
the end without a trip, and case6 swaps PR -> H-infinity from the scenario; both bags equal the in-process loop."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from gfvsi_bringup.runner import run_scenario
from gfvsi_bringup.scenario import shipped_scenario
from gfvsi_bringup.scenario_file import load_scenario_file
from gfvsi_tools.analysis.bag_reader import read_run
from gfvsi_tools.analysis.pipeline import analyse_bag
from gfvsi_tools.in_process import simulate_scenario
from inverter_plant import load_parameters

pytestmark = pytest.mark.graph
PARAMS = load_parameters()
SCENARIOS = shipped_scenario("case1.yaml").parent
# Both sides run the same float64 code on the same inputs; only the DDS round trip of float64 values lies between.
EXACT_A = 1e-9


def test_case4_with_hinf_over_dds_rides_through_without_a_trip(tmp_path: Path, shipped_in_process) -> None:
    scenario = SCENARIOS / "case4_weak_grid.yaml"
    result = run_scenario(scenario, tmp_path / "run", "hinf", show=lambda _line: None, udp_only=True)
    analysis = analyse_bag(result.bag)
    assert not analysis.trips and not any(segment.tripped for segment in analysis.segments)
    bag = read_run(result.bag)
    # simulate_scenario(load_scenario_file(scenario, "hinf")), shared with test_in_process_comparison (conftest.py)
    _, simulated = shipped_in_process("case4_weak_grid", "hinf")
    reference = simulated.data
    assert bag.n_steps == reference.step.size
    assert np.max(np.abs(bag.i_inv - reference.i_inv)) <= EXACT_A


def test_case6_swaps_pr_to_hinf_at_its_step_and_recovers(tmp_path: Path) -> None:
    scenario = SCENARIOS / "case6_swap.yaml"
    lines: list[str] = []
    result = run_scenario(scenario, tmp_path / "run", show=lines.append, udp_only=True)
    # The run log warns once, right after the jump, that the PR in charge runs outside its design box (the paper's
    # L_Th <= 0.53 mH); the H-infinity design that takes over is designed for 4.6 mH: no second warning.
    warnings = [i for i, line in enumerate(lines) if "warning:" in line]
    assert len(warnings) == 1 and "L_Th = 4.6 mH" in lines[warnings[0]] and " pr " in lines[warnings[0]]
    assert "l_th = 0.0046" in lines[warnings[0] - 1] and result.warnings == [lines[warnings[0]].split("warning: ")[1]]
    bag = read_run(result.bag)
    loaded = load_scenario_file(scenario)
    swap_step = round((0.15 + loaded.warmup) / PARAMS.ts)
    assert bag.controller == "hinf+pr"
    in_process = simulate_scenario(loaded)
    assert in_process.active[swap_step - 1] == "pr" and in_process.active[swap_step] == "hinf"
    assert np.max(np.abs(bag.i_inv - in_process.data.i_inv)) <= EXACT_A
    assert np.max(np.abs(bag.v_inv - in_process.data.v_inv)) <= 1e-9 * PARAMS.v_dc
    # The PR oscillates on the weak grid before the swap; the H-infinity design has recovered 0.1 s after it.
    error = bag.i_ref - bag.i_inv
    before = error[swap_step - round(2 / 60 / PARAMS.ts):swap_step]
    tail = error[-round(2 / 60 / PARAMS.ts):]
    rms = [100.0 * float(np.sqrt(np.mean(part**2))) / PARAMS.i_rated_rms for part in (before, tail)]
    print(f"case6: RMS error over the two cycles before the swap {rms[0]:.2f} %, over the last two {rms[1]:.3f} %")
    assert rms[0] > 10.0 and rms[1] < 0.5
