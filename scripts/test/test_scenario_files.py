"""Scenario files: the paper's cases as shipped, and bad files rejected with file, line and problem."""

from __future__ import annotations

import math
from pathlib import Path

import pytest

from gfvsi_bringup.nodes import PRESETS
from gfvsi_bringup.scenario import ScenarioError, shipped_scenario
from gfvsi_bringup.scenario_file import load_scenario_file

SCENARIOS = shipped_scenario("case1.yaml").parent
RATED_P, RATED_Q = 11000.0 * 0.95, 11000.0 * math.sin(math.acos(0.95))
# every registered preset, as the schema lists them: 'hinf', 'hinf_paper', ... or 'pr_paper_il'
KNOWN = ", ".join(map(repr, PRESETS[:-1])) + f" or {PRESETS[-1]!r}"


def times(scenario, node: str, parameter: str) -> list[tuple[float, float]]:
    return [(e.t, e.value) for e in scenario.events if e.node == node and e.parameter == parameter]


def test_case1_is_the_papers_load_and_voltage_sequence() -> None:
    s = load_scenario_file(SCENARIOS / "case1.yaml")
    assert s.duration == 0.42 and s.controller == "hinf" and s.warmup == 0.5
    assert s.initial["pll_refgen"] == {"p_ref": 0.0, "q_ref": 0.0}
    p = times(s, "pll_refgen", "p_ref")
    assert p == [(0.03, pytest.approx(RATED_P)), (0.20, pytest.approx(1.5 * RATED_P)), (0.28, pytest.approx(RATED_P)),
                 (0.36, 0.0)]
    assert [(t, q) for t, q in times(s, "pll_refgen", "q_ref")] == [
        (0.03, pytest.approx(RATED_Q, rel=1e-6)), (0.20, pytest.approx(1.5 * RATED_Q, rel=1e-6)),
        (0.28, pytest.approx(RATED_Q, rel=1e-6)), (0.36, 0.0)]
    assert times(s, "inverter_plant", "grid_voltage_scale") == [(0.12, 0.8), (0.28, 1.0)]


def test_case2_and_case3_are_the_grid_inductance_jumps() -> None:
    case2 = load_scenario_file(SCENARIOS / "case2.yaml")
    assert case2.duration == 0.30 and case2.initial["inverter_plant"]["l_th"] == 0.0
    assert times(case2, "inverter_plant", "l_th") == [(0.10, 5.3e-4)]
    case3 = load_scenario_file(SCENARIOS / "case3.yaml", controller="pr")
    assert case3.controller == "pr" and case3.initial["inverter_plant"]["l_th"] == 1.0e-4
    assert times(case3, "inverter_plant", "l_th") == [(0.10, 5.3e-4)]
    assert times(case3, "pll_refgen", "p_ref") == [(0.19, pytest.approx(1.5 * RATED_P))]


GOOD = """duration_s: 0.1
controller: hinf
initial:
  inverter_plant: {l_th: 1.0e-4}
  pll_refgen: {p_ref: 10450.0, q_ref: 3434.75}
events:
  - {t_s: 0.02, node: inverter_plant, parameter: l_th, value: 5.3e-4}
  - {t_s: 0.05, node: pll_refgen, parameter: p_ref, value: 5000.0}
"""


@pytest.mark.parametrize(
    ("old", "new", "line", "message"),
    [
        ("duration_s: 0.1", "duraton_s: 0.1", 1, "unknown key 'duraton_s'"),
        ("controller: hinf", "controller: lqr", 2, f"controller: must be one of {KNOWN}, got 'lqr'"),
        ("controller: hinf", "controller: hinf\nwarmup_s: -0.5", 3, "warmup_s: must be in [0, 60], got -0.5"),
        ("node: pll_refgen, parameter: p_ref", "node: pll, parameter: p_ref", 8, "unknown node 'pll'"),
        ("parameter: l_th, value: 5.3e-4", "parameter: l_grid, value: 5.3e-4", 7,
         "unknown parameter 'inverter_plant.l_grid'"),
        ("t_s: 0.05", "t_s: 0.01", 8, "is before the previous event (0.02 s)"),
        ("t_s: 0.05", "t_s: 0.5", 8, "is beyond the duration (0.1 s)"),
        ("t_s: 0.05", "t_s: 0.050001", 8, "is not on a control step"),
        ("value: 5.3e-4", "value: -5.3e-4", 7, "'l_th' must be a finite value >= 0"),
        ("value: 5000.0", "value: 17600.0", 8, "beyond the limit 97.23 A"),
        ("{l_th: 1.0e-4}", "{l_th: 1.0e-4, run_until_step: 5}", 4, "is set by the runner"),
        ("parameter: p_ref, value: 5000.0}", "parameter: p_ref}", 8, "events[1].value: missing key"),
    ],
)
def test_bad_scenario_is_rejected_naming_file_line_and_problem(
    tmp_path: Path, old: str, new: str, line: int, message: str
) -> None:
    assert old in GOOD
    file = tmp_path / "bad.yaml"
    file.write_text(GOOD.replace(old, new))
    with pytest.raises(ScenarioError) as error:
        load_scenario_file(file)
    assert str(error.value).startswith(f"{file}:{line}: "), str(error.value)
    assert message in str(error.value)


def test_good_template_validates_and_bad_yaml_is_named(tmp_path: Path) -> None:
    file = tmp_path / "good.yaml"
    file.write_text(GOOD)
    assert len(load_scenario_file(file).events) == 2
    file.write_text("duration_s: [0.1\n")
    with pytest.raises(ScenarioError, match="not valid YAML"):
        load_scenario_file(file)
    with pytest.raises(ScenarioError, match="cannot read"):
        load_scenario_file(tmp_path / "absent.yaml")
