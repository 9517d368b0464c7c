"""The H-infinity node refuses to start on a design made for another control period, naming the problem."""

from __future__ import annotations

from pathlib import Path

import pytest
import yaml

from gfvsi_bringup.processes import Graph
from hinf_controller.hinf_node import default_design_path

pytestmark = pytest.mark.graph


def test_hinf_node_refuses_a_design_for_another_control_period(tmp_path: Path) -> None:
    design = yaml.safe_load(Path(default_design_path()).read_text())
    design["ts"] = 1.0e-4  # a 10 kHz design on the 20 kHz plant
    bad = tmp_path / "design_10khz.yaml"
    bad.write_text(yaml.safe_dump(design))
    with Graph(tmp_path, udp_only=True) as graph:
        node = graph.start("hinf", "hinf_controller.hinf_node", {"design_file": str(bad)})
        assert node.process.wait(30.0) == 2
    log = node.log_path.read_text()
    assert f"hinf_controller: {bad}: 'ts' is 0.0001 s but the plant's control period is 5e-05 s" in log
