"""What the launch description runs: the installed ``run_scenario`` with the launch arguments, scenario names
resolved to the shipped files. (``launch_ros`` is not on PyPI; ``test_colcon_build`` executes these processes from
a colcon install.)"""

from __future__ import annotations

from importlib.metadata import distribution

import pytest

from gfvsi_bringup.launch_graph import ARGUMENTS, scenario_processes
from gfvsi_bringup.nodes import NODES
from gfvsi_bringup.scenario import shipped_scenario


def console_scripts(package: str) -> set[str]:
    return {ep.name for ep in distribution(package).entry_points if ep.group == "console_scripts"}


def test_every_node_and_the_launched_runner_are_executables_of_their_packages() -> None:
    for spec in NODES.values():
        assert spec.executable in console_scripts(spec.package), f"{spec.package} has no executable {spec.executable}"
    for process in scenario_processes(ARGUMENTS["scenario"][0]):
        assert process.executable in console_scripts(process.package)


def test_a_shipped_scenario_name_resolves_and_arguments_pass_through() -> None:
    [process] = scenario_processes("case4_weak_grid.yaml", controller="pr", out="runs/x", namespace="/inv1")
    assert process.arguments[0] == str(shipped_scenario("case4_weak_grid.yaml"))
    assert shipped_scenario("case4_weak_grid.yaml").is_file()
    assert process.arguments[1:] == ("--bridge", "averaged", "--controller", "pr", "--out", "runs/x",
                                     "--namespace", "/inv1")


def test_empty_arguments_leave_the_runner_defaults() -> None:
    [process] = scenario_processes("case3.yaml")
    assert "--controller" not in process.arguments and "--out" not in process.arguments
    assert "--composed" not in process.arguments


def test_composed_true_runs_the_graph_in_one_process_and_a_typo_is_refused() -> None:
    assert scenario_processes("case3.yaml", composed="true")[0].arguments[-1] == "--composed"
    assert "--composed" not in scenario_processes("case3.yaml", composed="False")[0].arguments
    with pytest.raises(ValueError, match="composed:= must be true or false"):
        scenario_processes("case3.yaml", composed="yes")


@pytest.mark.parametrize("name", ["case1.yaml", "case6_swap.yaml"])
def test_a_path_is_taken_as_given(name: str) -> None:
    path = shipped_scenario(name)
    assert scenario_processes(str(path))[0].arguments[0] == str(path)
