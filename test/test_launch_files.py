"""The ROS 2 launch files (they cannot run here: launch_ros is not on PyPI) parse and name real executables."""

from __future__ import annotations

import ast
from importlib.metadata import distribution
from pathlib import Path

import pytest

from inverter_plant.launch_graph import NODES, initial_parameters

WORKSPACE = Path(__file__).resolve().parents[1]
LAUNCH = WORKSPACE / "src" / "inverter_plant" / "launch"


@pytest.mark.parametrize("controller", ["hinf", "pr"])
def test_launch_file_parses_and_asks_for_its_controller(controller: str) -> None:
    tree = ast.parse((LAUNCH / f"gfvsi_{controller}.launch.py").read_text())
    functions = {node.name for node in tree.body if isinstance(node, ast.FunctionDef)}
    assert "generate_launch_description" in functions
    calls = [n for n in ast.walk(tree) if isinstance(n, ast.Call) and getattr(n.func, "id", "") == "generate"]
    assert [ast.literal_eval(call.args[0]) for call in calls] == [controller]


def test_launched_executables_exist_and_initial_parameters_come_from_the_scenario() -> None:
    for package, executable, _ in NODES.values():
        scripts = {ep.name for ep in distribution(package).entry_points if ep.group == "console_scripts"}
        assert executable in scripts, f"{package} has no executable {executable}"
    initial = initial_parameters(WORKSPACE / "scripts" / "scenarios" / "case3.yaml")
    assert initial["inverter_plant"]["l_th"] == 1.0e-4
    assert initial["pll_refgen"]["p_ref"] == 10450.0
