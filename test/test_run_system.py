"""One system file selects the inverter: the scenario, the nodes, the run directory and the analysis all use it."""

from __future__ import annotations

import dataclasses
import json
import math
import re
from pathlib import Path

import numpy as np
import pytest
from rclpy.parameter import Parameter, parameter_dict_from_yaml_file

from gfvsi_bringup.design_range import controller_file, range_warnings
from gfvsi_bringup.runner import run_scenario
from gfvsi_bringup.scenario import ScenarioError
from gfvsi_bringup.scenario_file import load_scenario_file
from gfvsi_tools.analysis import analyse_bag, build_report
from gfvsi_tools.analysis.bag_reader import read_run
from hinf_controller.design_file import default_design_path, load_design, save_design
from inverter_plant import load_parameters
from inverter_plant.identity import plant_stamp
from inverter_plant.parameters import default_parameters_path

# Another inverter on the same switching frequency: 230 V, 5.5 kVA (a different grid voltage and rating).
V_RMS, S_RATED = 230.0, 5500.0
SCENARIO = """duration_s: 0.06
controller: hinf_paper
warmup_s: 0.02
system: other_system.yaml
initial:
  inverter_plant: {l_th: 1.0e-4}
  pll_refgen: {p_ref: 2000.0, q_ref: 0.0}
  hinf_controller: {design_file: designs/for_other.yaml}
events:
  - {t_s: 0.03, node: pll_refgen, parameter: p_ref, value: 4000.0}
"""


def _other_system(folder: Path) -> Path:
    text = default_parameters_path().read_text()
    for key, value in (("v_rms", V_RMS), ("s_rated", S_RATED)):
        text, count = re.subn(rf"^{key}:[^#\n]*", f"{key}: {value} ", text, flags=re.MULTILINE)
        assert count == 1
    path = folder / "other_system.yaml"
    path.write_text(text)
    return path


def _scenario(folder: Path, with_design: bool = True) -> Path:
    """The scenario, its system file and (``with_design``) a design file stamped for that system."""
    other = load_parameters(_other_system(folder))
    if with_design:
        # The paper's design, made out as made for this inverter: what is checked here is which file runs where.
        design = load_design(default_design_path("hinf_paper"))
        save_design(folder / "designs" / "for_other.yaml", dataclasses.replace(design, plant=plant_stamp(other)))
    path = folder / "scenario.yaml"
    path.write_text(SCENARIO if with_design else re.sub(r"  hinf_controller: .*\n", "", SCENARIO))
    return path


def test_a_scenario_on_another_inverter_takes_the_design_beside_its_system_or_says_how_to_make_one(
        tmp_path: Path) -> None:
    # Table I's shipped design is never taken for another inverter: with none beside its system file, one line
    # names the file looked for and the tool that makes it.
    with pytest.raises(ScenarioError) as refused:
        load_scenario_file(_scenario(tmp_path, with_design=False))
    message = str(refused.value)
    own = tmp_path / "other_system" / "hinf_paper_design.yaml"
    assert message.count("\n") == 0
    assert re.search(rf"scenario\.yaml:4: system: hinf_paper: .*other_system\.yaml has no hinf_paper_design\.yaml "
                     rf"\(looked for {re.escape(str(own))}\); make it: hinf_design --system .*other_system\.yaml",
                     message), message
    # Beside it, the design of that inverter is taken; one made for Table I there is refused, naming what differs.
    design = load_design(default_design_path("hinf_paper"))
    other = load_parameters(tmp_path / "other_system.yaml")
    save_design(own, dataclasses.replace(design, plant=plant_stamp(other)))
    scenario = load_scenario_file(tmp_path / "scenario.yaml")
    assert range_warnings(scenario) == []  # its box read from the file beside the system
    assert controller_file(scenario, "hinf_paper") == own
    own.write_text(Path(default_design_path("hinf_paper")).read_text())
    with pytest.raises(ScenarioError, match=r"scenario\.yaml:4: system: hinf_paper's file cannot run on this system: "
                                            r".*v_rms 240 \(here 230\), s_rated 11000 \(here 5500\)"):
        load_scenario_file(tmp_path / "scenario.yaml")
    # A design file for another inverter, named in the scenario, is refused at its line.
    scenario = _scenario(tmp_path)
    (tmp_path / "designs" / "for_other.yaml").write_text(Path(default_design_path("hinf_paper")).read_text())
    with pytest.raises(ScenarioError, match=r"scenario\.yaml:8: initial\.hinf_controller\.design_file: .*"
                                            r"was made for another inverter: v_rms 240 \(here 230\)"):
        load_scenario_file(scenario)


def test_the_scenarios_system_and_files_resolve_beside_it_and_the_runners_override_wins(tmp_path: Path) -> None:
    scenario = load_scenario_file(_scenario(tmp_path))
    assert scenario.system == tmp_path / "other_system.yaml"
    assert scenario.initial["hinf_controller"]["design_file"] == str(tmp_path / "designs" / "for_other.yaml")
    # --system replaces the scenario's: the shipped system refuses the design stamped for the other one.
    with pytest.raises(ScenarioError, match="was made for another inverter"):
        load_scenario_file(tmp_path / "scenario.yaml", params=load_parameters())


@pytest.mark.graph
def test_a_run_on_another_inverter_runs_every_node_on_it_and_is_analysed_with_its_ratings(tmp_path: Path) -> None:
    result = run_scenario(_scenario(tmp_path), tmp_path / "run", show=lambda _line: None, udp_only=True)
    run_dir = result.out
    copied = (run_dir / "system.yaml").read_text()
    assert copied.endswith((tmp_path / "other_system.yaml").read_text())  # verbatim, after a line of origin
    file = str(run_dir / "parameters.yaml")
    for node in ("/inverter_plant", "/pll_refgen", "/hinf_controller"):
        started = {key: Parameter.from_parameter_msg(message).value
                   for key, message in parameter_dict_from_yaml_file(file, target_nodes=[node]).items()}
        assert started["system_file"] == str((run_dir / "system.yaml").resolve()), node
    # The plant ran the other grid voltage: the PCC voltage's peak over the last two cycles is 230 sqrt(2) V
    # (the grid is stiff, L_Th 0.1 mH, and the 4 kW it takes drop the PCC by well under 1 %).
    run = read_run(run_dir / "bag")
    last = run.t >= run.t[-1] - 2 / 60.0
    assert np.max(np.abs(run.v_pcc[last])) == pytest.approx(V_RMS * math.sqrt(2), rel=0.01)

    analysis = analyse_bag(run_dir)
    assert not [note for note in analysis.notes if "records no system file" in note]
    files = build_report([analysis], tmp_path / "analysis")
    summary = json.loads(files.summary_json.read_text())
    assert summary["rated"] == {"i_rms_a": S_RATED / V_RMS, "s_va": S_RATED, "v_rms_v": V_RMS, "f0_hz": 60.0}
    for segment in summary["runs"][0]["segments"]:
        assert segment["tracking_rms_pct"] == pytest.approx(100 * segment["tracking_rms_a"] / (S_RATED / V_RMS))
    # The scenario beside the bag names the run's copy, so the run can be analysed and run again as it ran.
    assert "system: system.yaml" in (run_dir / "scenario.yaml").read_text()


def test_a_bag_without_a_system_file_is_analysed_with_the_shipped_ratings_and_says_so(tmp_path: Path) -> None:
    from gfvsi_tools.analysis.synthetic import write_run_bag

    params = load_parameters()
    t = np.arange(2000) * params.ts
    i = params.i_rated_peak * np.sin(params.omega0 * t)
    write_run_bag(tmp_path / "run" / "bag", i_inv=i, v_pcc=np.sqrt(2) * params.v_rms * np.sin(params.omega0 * t),
                  i_ref=i, controller=0, ts=params.ts)
    analysis = analyse_bag(tmp_path / "run")
    assert [note for note in analysis.notes if note.startswith("the run records no system file")]
    other = load_parameters(_other_system(tmp_path))
    assert analyse_bag(tmp_path / "run", params=other).params.s_rated == S_RATED
