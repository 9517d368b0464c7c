"""Each package's package.xml declares exactly what its Python code imports, as rosdep keys, so rosdep installs and
colcon orders what a package needs, and nothing it does not; gfvsi_bringup also the packages of the controller
presets its shipped scenarios and feeders run (found through the registry, not imported)."""

from __future__ import annotations

import ast
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest
import yaml

from gfvsi_common import registry

SRC = Path(__file__).resolve().parents[1] / "src"
PACKAGES = sorted(path.parent.name for path in SRC.glob("*/package.xml"))
# ROS packages: the import name is the key.
ROS_PACKAGES = {"ament_index_python", "launch", "launch_ros", "rcl_interfaces", "rclpy", "rosgraph_msgs", "std_msgs",
                "std_srvs"}
# Python libraries: the rosdep key of each (ros/rosdistro rosdep/python.yaml). control, slycot, rosbags, mcap, daqp are
# on PyPI only, so their keys are rosdep's pip keys.
ROSDEP_KEYS = {
    "matplotlib": "python3-matplotlib", "numpy": "python3-numpy", "scipy": "python3-scipy", "yaml": "python3-yaml",
    "pydantic": "python3-pydantic",
    "control": "python-control-pip", "slycot": "python-slycot-pip", "rosbags": "python3-rosbags-pip",
    "mcap": "python3-mcap-pip", "daqp": "daqp-pip",
}


def imported(package: str) -> set[str]:
    """Top-level names the package's modules and launch files import (also inside functions), less the standard
    library and the package itself; its tests are not part of what it installs."""
    root = SRC / package
    names: set[str] = set()
    for file in [*(root / package).rglob("*.py"), *root.glob("launch/*.py")]:
        for node in ast.walk(ast.parse(file.read_text(), str(file))):
            if isinstance(node, ast.Import):
                names.update(alias.name.split(".")[0] for alias in node.names)
            elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
                names.add(node.module.split(".")[0])
    return {name for name in names if name not in sys.stdlib_module_names} - {package}


def scenario_packages() -> set[str]:
    """The packages of the presets gfvsi_bringup's shipped scenarios and feeders name (their rows' factories')."""
    named: set[str] = set()
    for file in (SRC / "gfvsi_bringup" / "scenarios").glob("*.yaml"):
        data = yaml.safe_load(file.read_text())
        named.update(data.get("controllers") or [data["controller"]])
    for file in (SRC / "gfvsi_bringup" / "feeders").glob("*.yaml"):
        named.update(unit["preset"] for unit in yaml.safe_load(file.read_text())["units"])
    return {registry.preset(name).factory.__module__.split(".")[0] for name in named}


def key(name: str) -> str:
    if name in PACKAGES or name in ROS_PACKAGES:
        return name
    assert name in ROSDEP_KEYS, f"import {name!r} has no rosdep key in this test's table; add it"
    return ROSDEP_KEYS[name]


@pytest.mark.parametrize("package", PACKAGES)
def test_package_xml_declares_exactly_what_the_package_imports(package: str) -> None:
    manifest = ET.parse(SRC / package / "package.xml").getroot()
    assert manifest.get("format") == "3" and manifest.findtext("name") == package
    run = {element.text for tag in ("depend", "exec_depend") for element in manifest.iter(tag)}
    data = scenario_packages() if package == "gfvsi_bringup" else set()
    assert run == {key(name) for name in imported(package)} | data
    assert "python3-pytest" in {element.text for element in manifest.iter("test_depend")}


def test_the_graph_packages_are_all_checked() -> None:
    assert {"gfvsi_interfaces", "gfvsi_common", "inverter_plant", "pll_refgen", "hinf_controller", "pr_baseline",
            "gfvsi_bringup", "gfvsi_testing"} <= set(PACKAGES)
