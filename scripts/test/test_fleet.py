"""A fleet on the in-process loop: N identical units behind Z each run as one unit on N Z, closed loop."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from gfvsi_bringup.scenario import shipped_scenario
from gfvsi_bringup.scenario_file import load_scenario_file
from gfvsi_interfaces.schema import PLANT_NODE
from gfvsi_tools.fleet import simulate_fleet
from gfvsi_tools.in_process import simulate_scenario
from inverter_plant.network import FeederLine

pytestmark = pytest.mark.slow
N = 3


def _scaled(scenario, factor: float):
    """The scenario with every grid impedance (initial and events) times ``factor``."""
    def scale(node: str, parameter: str, value):
        return factor * value if node == PLANT_NODE and parameter in ("l_th", "r_th") else value

    initial = {node: {p: scale(node, p, v) for p, v in values.items()} for node, values in scenario.initial.items()}
    events = tuple(e.model_copy(update={"value": scale(e.node, e.parameter, e.value)}) for e in scenario.events)
    return dataclasses.replace(scenario, initial=initial, events=events)


@pytest.mark.parametrize(("case", "preset"), [("case3", "hinf"), ("case3", "pr"), ("case1", "hinf")])
def test_n_identical_units_each_run_as_one_unit_on_n_times_the_grid(case: str, preset: str) -> None:
    # CASE-3's jump to 0.53 mH is 1.59 mH for each of three; CASE-1's sag acts on the shared emf.
    scenario = load_scenario_file(shipped_scenario(f"{case}.yaml"), preset)
    fleet = simulate_fleet(scenario, [preset] * N, duration=0.2)
    alone = simulate_scenario(_scaled(scenario, N), duration=0.2).data
    assert not alone.tripped.any() and all(not run.trip_reason for run in fleet)
    for run in fleet:
        for signal in ("i_inv", "i_l", "i_ref"):
            assert np.max(np.abs(getattr(run.data, signal) - getattr(alone, signal))) <= 1e-9, signal
        assert np.max(np.abs(run.data.v_pcc - alone.v_pcc)) <= 1e-7
        assert np.max(np.abs(run.data.v_inv - alone.v_inv)) <= 1e-7


def test_a_line_to_the_units_bus_adds_to_the_impedance_each_unit_sees() -> None:
    scenario = load_scenario_file(shipped_scenario("case2.yaml"), "hinf")
    line = FeederLine(-1, 0.2e-3, 0.02)
    fleet = simulate_fleet(scenario, ["hinf"] * 2, lines=[line], buses=[0, 0], duration=0.15)
    shifted = _scaled(scenario, 2)
    plant = dict(shifted.initial[PLANT_NODE])
    plant["l_th"] += 2 * line.l_h
    plant["r_th"] = plant.get("r_th", 0.0) + 2 * line.r_ohm
    events = tuple(e.model_copy(update={"value": e.value + 2 * line.l_h}) if e.parameter == "l_th" else e
                   for e in shifted.events)
    alone = simulate_scenario(dataclasses.replace(shifted, initial={**shifted.initial, PLANT_NODE: plant},
                                                  events=events), duration=0.15).data
    for run in fleet:
        assert np.max(np.abs(run.data.i_inv - alone.i_inv)) <= 1e-9


PLUGIN = """duration_s: 0.3
controller: hinf
warmup_s: 0.2
initial:
  inverter_plant: {l_th: 1.15e-3, r_th: 0.0}
  pll_refgen: {p_ref: 10450.0, q_ref: 3434.75}
events:
  - {t_s: 0.1, node: pll_refgen, parameter: p_ref, value: 15675.0}
"""


def test_a_feeder_stiff_for_one_unit_is_too_weak_for_three_pr_units_and_not_for_four_hinf(tmp_path) -> None:
    # 1.15 mH is SCR 12 for one 11 kVA unit; N units driven alike each see N x 1.15 mH. The sampled-data loop
    # analysis (an independent, linear computation) says where PR stops being stable; the fleet must agree.
    from gfvsi_tools.analysis.pipeline import analyse_run
    from gfvsi_tools.presets import controller_system
    from inverter_plant import load_parameters
    from inverter_plant.sampled_loop import analyse_loop

    params = load_parameters()
    (tmp_path / "plugin.yaml").write_text(PLUGIN)
    tails = {}
    for preset, sizes in (("pr", (2, 3)), ("hinf", (4,))):
        scenario = load_scenario_file(tmp_path / "plugin.yaml", preset)
        law = controller_system(preset, params)
        for n in sizes:
            run = simulate_fleet(scenario, [preset] * n)[0]
            segments = [s for s in analyse_run(run.data, scenario, params=params).segments if not s.plan.warmup]
            tails[preset, n] = max(s.tail_rms_pct for s in segments)
            assert analyse_loop(params, law, n * 1.15e-3, 0.0).stable == (tails[preset, n] <= 1.0), (preset, n)
    assert tails["pr", 2] <= 1.0 < 10.0 < tails["pr", 3]  # measured 0.82 % and 25 %: a saturated limit cycle
    assert tails["hinf", 4] <= 0.1  # measured 0.018 %


def test_units_plugging_in_one_by_one_make_the_feeder_too_weak_for_pr_from_the_third(tmp_path) -> None:
    # Four units on the 1.15 mH feeder, connecting every 0.1 s (the feeder_plugin): each unit's tail over
    # the last 50 ms of each stretch. PR turns into a saturated limit cycle once three share the feeder.
    from inverter_plant import load_parameters

    rated_rms = load_parameters().i_rated_rms
    plugin = PLUGIN.replace("duration_s: 0.3", "duration_s: 0.4").split("events:")[0] + "events: []\n"
    (tmp_path / "plugin.yaml").write_text(plugin)  # rated set-points throughout
    worst = {}
    for preset in ("pr", "hinf"):
        scenario = load_scenario_file(tmp_path / "plugin.yaml", preset)
        runs = simulate_fleet(scenario, [preset] * 4, connect_at_s=[None, 0.1, 0.2, 0.3])
        assert all(not run.trip_reason for run in runs)
        t = runs[0].data.t
        for connected, end in ((2, 0.2), (3, 0.3), (4, 0.4)):
            window = (t >= end - 0.05) & (t < end)
            errors = [np.sqrt(np.mean((r.data.i_ref[window] - r.data.i_inv[window]) ** 2)) for r in runs[:connected]]
            worst[preset, connected] = 100 * max(errors) / rated_rms
    assert worst["pr", 2] <= 1.0 and worst["pr", 3] > 10.0  # stable with two, not with three
    assert max(worst["hinf", n] for n in (2, 3, 4)) <= 0.1  # measured: pr 0.67 % / 26 %, hinf <= 0.081 %


@pytest.mark.parametrize(("text", "problem"), [
    ("source: {l_th_h: 1.0e-3}\nlines: [{parent: 0, l_h: 1.0e-4}]\nunits: [{preset: hinf}]\n",
     r"feeder\.yaml:1: .*lines\[0\]\.parent is 0"),
    ("source: {l_th_h: 1.0e-3}\nunits: [{preset: hinf, bus: 2}]\n", r"units\[0\]\.bus is 2"),
    ("source: {l_th_h: 1.0e-3}\nunits: [{preset: hinf, connect_at_s: 0.1}]\n", "at least one must be connected"),
    ("source: {l_th_h: 1.0e-3}\nunits: [{preset: pi}]\n", r"feeder\.yaml:2: units\[0\]\.preset"),
    ("source: {l_th_h: -1.0e-3}\nunits: [{preset: hinf}]\n", r"feeder\.yaml:1: source\.l_th_h"),
    ("source: {l_th_h: 1.0e-3}\nunits: [{preset: hinf, system: missing.yaml}]\n", r"units\[0\]\.system: .*missing"),
])
def test_a_bad_feeder_file_is_refused_naming_file_line_and_key(tmp_path, text: str, problem: str) -> None:
    from gfvsi_bringup.feeder import FeederError, load_feeder

    (tmp_path / "feeder.yaml").write_text(text)
    with pytest.raises(FeederError, match=problem):
        load_feeder(tmp_path / "feeder.yaml")


def test_the_fleet_tool_runs_a_feeder_and_its_margins_say_where_a_pr_fleet_stops_being_stable(tmp_path) -> None:
    import json

    from gfvsi_bringup.feeder import load_feeder, shipped_feeder
    from gfvsi_tools.fleet import main

    shipped = load_feeder(shipped_feeder("feeder_plugin"))
    assert shipped.presets == ("hinf",) * 4 and shipped.connect_at_s == (None, 0.1, 0.2, 0.3)
    (tmp_path / "pr.yaml").write_text(shipped_feeder("feeder_plugin").read_text().replace("preset: hinf", "preset: pr"))
    assert main([str(tmp_path / "pr.yaml"), "fleet_rated", "--out", str(tmp_path / "out")]) == 1  # unstable
    stages = json.loads((tmp_path / "out" / "margins.json").read_text())["stages"]
    assert [s["connected"] for s in stages] == [[0], [0, 1], [0, 1, 2], [0, 1, 2, 3]]
    assert [s["stable"] for s in stages] == [True, True, False, False]
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert [run["label"] for run in summary["runs"]] == [f"unit{k}-pr" for k in range(4)]
    # the unit connecting at 0.1 s has a segment of its own from then, and no current before
    unit1 = summary["runs"][1]["segments"]
    assert [round(s["t_start"], 3) for s in unit1][:3] == [-0.2, 0.0, 0.1] and unit1[1]["tracking_rms_a"] == 0.0
