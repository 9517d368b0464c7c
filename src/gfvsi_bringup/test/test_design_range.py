"""The design-box warnings: each controller preset names the grid it was designed for, and a scenario that takes
the controller in charge outside it is warned about once per excursion, at the time it happens."""

from __future__ import annotations

from pathlib import Path

import pytest

from gfvsi_bringup.design_range import design_box, range_warnings
from gfvsi_bringup.scenario import parse_scenario, shipped_scenario
from gfvsi_bringup.scenario_file import load_scenario_file
from gfvsi_common.config import ParameterError
from gfvsi_common.design_box import DesignBox
from hinf_controller.design.tune_cli import load_tuning
from hinf_controller.design_file import Design, default_design_path, load_design, save_design
from inverter_plant import load_parameters

PARAMS = load_parameters()


def _scenario(events: list[dict], initial_l_th: float = 1.0e-4, controllers: tuple[str, ...] = ("hinf",)):
    return parse_scenario({
        "duration_s": 0.3, "controllers": list(controllers), "warmup_s": 0.1,
        "initial": {"inverter_plant": {"l_th": initial_l_th, "r_th": 0.0}},
        "events": [{"t_s": t, "node": node, "parameter": name, "value": value} for t, node, name, value in events],
    })


def test_each_preset_names_the_box_it_was_designed_for() -> None:
    # hinf: the span of the tuning's box (hinf_tuning.yaml); hinf_paper: the paper's LFT box (system.yaml, Table I);
    # the PR gains were designed and checked over the paper's box.
    tuning = load_tuning()
    assert design_box("hinf") == tuning.design_box == DesignBox(l_th_h=(0.0, 5e-3), r_th_ohm=(0.0, 0.05))
    paper = DesignBox(l_th_h=PARAMS.l_th_range, r_th_ohm=PARAMS.r_th_range)
    assert design_box("hinf_paper") == paper
    assert design_box("pr") == design_box("pr_paper") == design_box("pr_paper_il") == paper


def test_the_weak_grid_warns_for_the_paper_designs_only() -> None:
    case4 = shipped_scenario("case4_weak_grid.yaml")
    assert range_warnings(load_scenario_file(case4, "hinf")) == []
    for preset in ("pr", "hinf_paper"):
        (warning,) = range_warnings(load_scenario_file(case4, preset))
        assert (warning.t_s, warning.controller, warning.parameter, warning.value) == (0.10, preset, "l_th", 4.6e-3)
        assert "L_Th = 4.6 mH" in warning.message and "L_Th in [0, 0.53 mH]" in warning.message
    for case in ("case1", "case2", "case3", "case5_distorted_grid"):
        for preset in ("hinf", "hinf_paper", "pr", "pr_paper", "pr_paper_il"):
            assert range_warnings(load_scenario_file(shipped_scenario(f"{case}.yaml"), preset)) == []


def test_one_warning_per_excursion_at_its_time() -> None:
    plant = "inverter_plant"
    scenario = _scenario([(0.05, plant, "l_th", 1.0), (0.1, plant, "l_th", 2.0),   # out, still out: one warning
                          (0.15, plant, "l_th", 1.0e-3), (0.2, plant, "l_th", 6e-3),  # back in, out again
                          (0.25, plant, "r_th", 0.5)])
    found = [(w.t_s, w.parameter, w.value) for w in range_warnings(scenario)]
    assert found == [(0.05, "l_th", 1.0), (0.2, "l_th", 6e-3), (0.25, "r_th", 0.5)]
    initial = range_warnings(_scenario([], initial_l_th=1.0))
    assert [(w.t_s, w.value) for w in initial] == [(-0.1, 1.0)]  # from the warm-up on


def test_only_the_controller_in_charge_is_warned_about() -> None:
    # case6: PR in charge when L_Th jumps to 4.6 mH (outside its box); the H-infinity design that takes over at
    # 0.15 s is designed for it. Swapping back to the PR on the weak grid warns again.
    case6 = load_scenario_file(shipped_scenario("case6_swap.yaml"))
    assert [(w.t_s, w.controller) for w in range_warnings(case6)] == [(0.05, "pr")]
    back = _scenario([(0.05, "inverter_plant", "l_th", 4.6e-3),
                      (0.1, "pr_baseline", "active", True), (0.1, "hinf_controller", "active", False)],
                     controllers=("hinf", "pr"))
    assert [(w.t_s, w.controller) for w in range_warnings(back)] == [(0.1, "pr")]


def test_a_design_file_keeps_its_box_and_refuses_a_bad_one(tmp_path: Path) -> None:
    design = load_design(default_design_path("hinf_paper"))
    file = save_design(tmp_path / "d.yaml", design)
    assert load_design(file).design_box == design.design_box
    bare = save_design(tmp_path / "bare.yaml", Design(design.ts, design.a, design.b, design.c, design.d))
    assert load_design(bare).design_box is None
    text = file.read_text().replace("  - 0.00053\n", "  - -0.001\n")
    (tmp_path / "bad.yaml").write_text(text)
    with pytest.raises(ParameterError, match=r"design_box\.l_th_h.*0 <= min <= max"):
        load_design(tmp_path / "bad.yaml")
