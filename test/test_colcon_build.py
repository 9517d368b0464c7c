"""``colcon build`` of the workspace installs every node executable where ``ros2 run`` looks for it, and the
processes of the installed scenario launch description run a scenario with recording."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from importlib.metadata import distribution
from pathlib import Path

import pytest

from gfvsi_bringup.nodes import NODES
from gfvsi_tools.analysis.bag_reader import read_run

pytestmark = pytest.mark.graph

WORKSPACE = Path(__file__).resolve().parents[1]
PACKAGES = ("gfvsi_interfaces", "gfvsi_common", "inverter_plant", "pll_refgen", "hinf_controller", "pr_baseline",
            "gfvsi_bringup", "gfvsi_testing")
SHORT = """duration_s: 0.02
controller: pr
initial:
  pll_refgen: {p_ref: 10450.0, q_ref: 0.0}
events:
  - {t_s: 0.01, node: inverter_plant, parameter: l_th, value: 1.0e-3}
"""


def console_scripts(package: str) -> list[str]:
    """The executables a package declares (its setup.py entry points, as installed in the venv)."""
    return sorted(ep.name for ep in distribution(package).entry_points if ep.group == "console_scripts")


def test_colcon_build_installs_the_executables_and_one_runs(tmp_path: Path) -> None:
    colcon = Path(sys.executable).with_name("colcon")
    result = subprocess.run(
        [str(colcon), "--log-base", str(tmp_path / "log"), "build", "--base-paths", str(WORKSPACE / "src"),
         "--build-base", str(tmp_path / "build"), "--install-base", str(tmp_path / "install")],
        cwd=tmp_path, capture_output=True, text=True, timeout=300,
    )
    assert result.returncode == 0, result.stdout + result.stderr
    install = tmp_path / "install"
    for package in PACKAGES:
        assert (install / package / "share" / package / "package.xml").is_file()
        assert (install / package / "share" / "ament_index" / "resource_index" / "packages" / package).is_file()
        for executable in console_scripts(package):
            path = install / package / "lib" / package / executable
            assert path.is_file() and os.access(path, os.X_OK), f"{path} missing or not executable"
    assert "plant_node" in console_scripts("inverter_plant")
    for spec in NODES.values():  # each node's params file, where ros2 launch finds it
        package = spec.config_package or spec.package
        assert (install / package / "share" / package / "config" / spec.params_file.name).is_file()
    # the second shipped inverter's own files, beside its system file, where the preset lookup searches
    config = install / "inverter_plant" / "share" / "inverter_plant" / "config"
    assert {f.name for f in (config / "system_5kva_230v_50hz").glob("*.yaml")} >= {
        "hinf_design.yaml", "hinf_paper_design.yaml", "pr.yaml", "pr_paper.yaml", "pr_paper_il.yaml"}

    # What `source install/setup.bash` provides: the installed packages first on the path and in the index.
    site = [str(p) for p in sorted(install.glob("*/lib/python3.11/site-packages"))]
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join(site)
    env["AMENT_PREFIX_PATH"] = os.pathsep.join([*(str(install / p) for p in PACKAGES), sys.prefix])
    where = subprocess.run(
        [sys.executable, "-c", "import inverter_plant.parameters as m; print(m.__file__, m.default_parameters_path())"],
        cwd=tmp_path, env=env, capture_output=True, text=True, timeout=60,
    )
    module_file, config_file = where.stdout.split()
    assert module_file.startswith(str(install)) and config_file.startswith(str(install)), where.stdout + where.stderr

    run = subprocess.run(
        [str(install / "inverter_plant" / "lib" / "inverter_plant" / "plant_open_loop"), "--duration", "0.1"],
        cwd=tmp_path, env=env, capture_output=True, text=True, timeout=120,
    )
    assert run.returncode == 0, run.stdout + run.stderr
    assert "i_inv amplitude, A" in run.stdout and "tripped: False" in run.stdout

    # The scenario launch description's processes, as launch_ros would start them: ``lib/<package>/<executable>``
    # of the install with the arguments. A shipped scenario name resolves to the installed share directory.
    scenario = tmp_path / "short.yaml"
    scenario.write_text(SHORT)
    out = str(tmp_path / "run")
    query = ("import json; from gfvsi_bringup.launch_graph import scenario_processes as s; "
             "print(json.dumps([[p.package, p.executable, p.arguments] "
             f"for p in s('case3.yaml') + s({str(scenario)!r}, out={out!r})]))")
    listed = subprocess.run([sys.executable, "-c", query], cwd=tmp_path, env=env, capture_output=True, text=True,
                            timeout=60)
    assert listed.returncode == 0, listed.stderr
    shipped, *processes = json.loads(listed.stdout)
    assert shipped[2][0] == str(install / "gfvsi_bringup" / "share" / "gfvsi_bringup" / "scenarios" / "case3.yaml")
    for package, executable, arguments in processes:
        launched = subprocess.run([str(install / package / "lib" / package / executable), *arguments], cwd=tmp_path,
                                  env={**env, "FASTDDS_BUILTIN_TRANSPORTS": "UDPv4"}, capture_output=True, text=True,
                                  timeout=300)
        assert launched.returncode == 0, launched.stdout + launched.stderr
    run_data = read_run(tmp_path / "run")
    assert run_data.step.size == round(0.02 / run_data.ts)  # every step recorded, no warm-up
    assert run_data.controller == "pr"
    assert (tmp_path / "run" / "scenario.yaml").is_file() and (tmp_path / "run" / "parameters.yaml").is_file()
