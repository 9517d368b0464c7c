"""Set-points per unit of the run's rating: ``p_ref_pu`` / ``q_ref_pu`` are converted with the system the scenario
is loaded for (Table I: 11 kVA; the 5 kVA unit: 5 kVA), are checked against that system's current limit, run the
same loop in process as the same set-point in W, and may not be given beside the SI key."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import yaml

from gfvsi_bringup.scenario import ScenarioError, shipped_scenario
from gfvsi_bringup.scenario_file import load_scenario_file
from gfvsi_tools.in_process import simulate_scenario
from inverter_plant import SystemParameters, load_parameters
from inverter_plant.identity import plant_stamp
from inverter_plant.parameters import default_parameters_path
from pr_baseline.gains import default_gains_path

OTHER = Path(default_parameters_path()).with_name("system_5kva_230v_50hz.yaml")
# CASE-3's set-points per unit: 0.95 + j 0.31225 pu, then 150 % load
PER_UNIT = {"duration_s": 0.1, "controller": "pr", "initial": {"pll_refgen": {"p_ref_pu": 0.95, "q_ref_pu": 0.31225}},
            "events": [{"t_s": 0.05, "node": "pll_refgen", "parameter": "p_ref_pu", "value": 1.425}]}


def _write(path: Path, document: dict) -> Path:
    path.write_text(yaml.safe_dump(document, sort_keys=False))
    return path


@pytest.mark.parametrize("system", [None, OTHER], ids=["table_i", "5kva"])
def test_per_unit_set_points_are_converted_with_the_runs_system(tmp_path: Path, system: Path | None) -> None:
    params = load_parameters(system)
    document = dict(PER_UNIT)
    if system is not None:  # the scenario names the inverter, and a gains file stamped for it (the shipped: Table I)
        gains = yaml.safe_load(Path(default_gains_path("pr")).read_text()) | {"plant": plant_stamp(params)}
        _write(tmp_path / "gains.yaml", gains)
        document |= {"system": str(system), "initial": {**PER_UNIT["initial"],
                                                        "pr_baseline": {"gains_file": "gains.yaml"}}}
    scenario = load_scenario_file(_write(tmp_path / "pu.yaml", document))
    refgen = scenario.initial["pll_refgen"]
    assert refgen == {"p_ref": pytest.approx(0.95 * params.s_rated, rel=1e-15),
                      "q_ref": pytest.approx(0.31225 * params.s_rated, rel=1e-15)}
    [event] = scenario.events
    assert (event.parameter, event.value) == ("p_ref", pytest.approx(1.425 * params.s_rated, rel=1e-15))


def test_a_per_unit_set_point_is_checked_and_not_given_twice(tmp_path: Path) -> None:
    too_much = PER_UNIT | {"events": [{"t_s": 0.05, "node": "pll_refgen", "parameter": "p_ref_pu", "value": 3.0}]}
    with pytest.raises(ScenarioError, match=r"events\[0\]: pll_refgen set-point"):
        load_scenario_file(_write(tmp_path / "much.yaml", too_much))
    both = PER_UNIT | {"initial": {"pll_refgen": {"p_ref_pu": 0.95, "p_ref": 10450.0}}}
    with pytest.raises(ScenarioError, match="give 'p_ref_pu' or 'p_ref', not both"):
        load_scenario_file(_write(tmp_path / "both.yaml", both))


def test_per_unit_runs_the_same_loop_as_watts(tmp_path: Path) -> None:
    """CASE-3's set-points in W (its file) and per unit of 11 kVA: the in-process samples agree to rounding."""
    params = load_parameters()
    watts = PER_UNIT | {"initial": {"pll_refgen": {"p_ref": 0.95 * params.s_rated, "q_ref": 0.31225 * params.s_rated}},
                        "events": [{"t_s": 0.05, "node": "pll_refgen", "parameter": "p_ref",
                                    "value": 1.425 * params.s_rated}]}
    runs = [simulate_scenario(load_scenario_file(_write(tmp_path / f"{name}.yaml", document)))
            for name, document in (("pu", PER_UNIT), ("w", watts))]
    assert np.array_equal(runs[0].data.i_inv, runs[1].data.i_inv)
    assert np.max(np.abs(runs[0].data.i_inv)) > 0.9 * params.i_rated_peak


@pytest.mark.parametrize("case", ["case1", "case2", "case3", "case4_weak_grid"])
def test_the_papers_cases_run_per_unit_of_table_i_on_another_inverter(case: str) -> None:
    """Written for Table I: exactly its values there; on the 5 kVA unit the same per-unit load (W and var x 5/11),
    the same grid strength (L_Th x the ratio of the base inductances V^2 / (S w0), R_Th of V^2 / S) and the same
    cycles (every time x 60/50): case4's jump is Table I's SCR (240^2 / (377 * 4.6 mH) / 11 kVA = 3.02) there.
    1e-12: a product and a quotient of rounded values."""
    table_i, other = load_parameters(), load_parameters(OTHER)
    written = yaml.safe_load(shipped_scenario(f"{case}.yaml").read_text())
    on_table_i = load_scenario_file(shipped_scenario(f"{case}.yaml"), "pr")
    on_other = load_scenario_file(shipped_scenario(f"{case}.yaml"), "pr", system=OTHER)
    assert on_other.system == OTHER
    cycles = table_i.f0 / other.f0
    assert (on_table_i.duration, on_table_i.warmup) == (written["duration_s"], written["warmup_s"])
    assert on_other.duration == pytest.approx(written["duration_s"] * cycles, rel=1e-12)
    assert on_other.warmup == pytest.approx(written["warmup_s"] * cycles, rel=1e-12)
    assert [e.t for e in on_table_i.events] == [e["t_s"] for e in written["events"]]
    assert [e.t for e in on_other.events] == pytest.approx([e["t_s"] * cycles for e in written["events"]], rel=1e-12)

    def base(params: SystemParameters, parameter: str) -> float:
        z = params.v_rms ** 2 / params.s_rated
        return {"p_ref": params.s_rated, "q_ref": params.s_rated, "r_th": z, "l_th": z / params.omega0}[parameter]

    pairs = [(node, parameter, value) for node, values in written["initial"].items()
             for parameter, value in values.items()]
    pairs += [(e["node"], e["parameter"], e["value"]) for e in written["events"]]
    n_initial = sum(len(values) for values in written["initial"].values())
    for i, (node, parameter, value) in enumerate(pairs):
        if i < n_initial:
            here, there = on_table_i.initial[node][parameter], on_other.initial[node][parameter]
        else:
            here, there = on_table_i.events[i - n_initial].value, on_other.events[i - n_initial].value
        assert here == value  # on Table I exactly as written
        if parameter in ("p_ref", "q_ref", "l_th", "r_th"):
            assert there / base(other, parameter) == pytest.approx(value / base(table_i, parameter), rel=1e-12)
        else:
            assert there == value
    if case == "case4_weak_grid":
        jump = next(e.value for e in on_other.events if e.parameter == "l_th")
        scr = other.v_rms ** 2 / (other.omega0 * jump) / other.s_rated
        assert scr == pytest.approx(3.0, rel=0.01)
