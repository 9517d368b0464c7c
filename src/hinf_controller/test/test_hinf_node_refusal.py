"""The H-infinity node refuses to start on a design made for another control period, naming the problem."""

from __future__ import annotations

from pathlib import Path

import pytest
import yaml

from gfvsi_bringup.nodes import NODES
from gfvsi_bringup.processes import Graph
from hinf_controller.design_file import default_design_path
from hinf_controller.preset import NODE

SPEC = NODES[NODE]  # the controller node that runs the H-infinity presets

pytestmark = pytest.mark.graph


def test_hinf_node_refuses_a_design_for_another_control_period(tmp_path: Path) -> None:
    design = yaml.safe_load(Path(default_design_path()).read_text())
    design["ts"] = 1.0e-4  # a 10 kHz design on the 20 kHz plant
    bad = tmp_path / "design_10khz.yaml"
    bad.write_text(yaml.safe_dump(design))
    with Graph(tmp_path, udp_only=True) as graph:
        node = graph.start("hinf", SPEC.module, {"design_file": str(bad)}, arguments=SPEC.arguments)
        assert node.process.wait(30.0) == 2
    log = node.log_path.read_text()
    assert f"hinf_controller: {bad}: 'ts' is 0.0001 s but the plant's control period is 5e-05 s" in log


def test_hinf_node_without_gcc_says_so_in_one_line(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("PATH", str(tmp_path / "empty"))  # the node runs by sys.executable's absolute path
    monkeypatch.setenv("GFVSI_CACHE_DIR", str(tmp_path / "cache"))
    with Graph(tmp_path, udp_only=True) as graph:
        node = graph.start("hinf", SPEC.module, {"backend": "c"}, arguments=SPEC.arguments)
        assert node.process.wait(30.0) == 2
    lines = [line for line in node.log_path.read_text().splitlines() if "gcc" in line]
    assert lines == ["hinf_controller: the C back-end needs gcc on PATH to build the exported controller (install "
                     "gcc, e.g. 'apt-get install gcc', or run with backend 'python')"]
