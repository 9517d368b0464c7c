"""docs/own_controller.md's worked example, start to verdict: the package next to this file, installed for this test
only, runs through the graph with ``--controller byoc_pr1``, is analysed, has its loop margins, and is in the
verdict; gfvsi is not edited. Its tuning file's design-box claim holds: the sampled loop is stable at the box's
corners."""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

from inverter_plant import load_parameters
from inverter_plant.sampled_loop import analyse_loop

pytestmark = pytest.mark.graph
ROOT = Path(__file__).resolve().parents[2]
DOC = ROOT / "docs" / "own_controller.md"
MARK = "<!-- test/byoc_example/test_byoc_example.py runs the next block"


def doc_block() -> str:
    """The doc's block after the mark, as the shell runs it."""
    text = DOC.read_text()
    block = re.search(r"```sh\n(.*?)```", text[text.index(MARK):], re.S)
    assert block is not None, "the doc's runnable block is missing"
    return block.group(1)


def test_the_worked_example_runs_start_to_verdict(tmp_path: Path) -> None:
    script = doc_block()
    assert script.startswith("OUT=runs/byoc\n")
    script = script.replace("OUT=runs/byoc\n", f"OUT={tmp_path}/byoc\n", 1).replace(".venv/bin/", f"{sys.prefix}/bin/")
    done = subprocess.run(["bash", "-euo", "pipefail", "-c", script], cwd=ROOT, capture_output=True, text=True,
                          timeout=1800, env={**os.environ, "PYTHONPATH": ""})
    out = done.stdout
    assert done.returncode == 0, out + done.stderr
    assert not (ROOT / "test" / "byoc_example" / "build").exists()  # built from the copy, not in the tree

    # registered with no edit to gfvsi: one of the presets make run-all runs
    [presets] = [line.split()[1:] for line in out.splitlines() if line.startswith("presets:")]
    assert "byoc_pr1" in presets and {"hinf", "pr"} <= set(presets)
    # through the graph: one command per step, each with the preset's id, read back as its name
    [run] = json.loads((tmp_path / "byoc" / "analysis" / "summary.json").read_text())["runs"]
    assert run["controller"] == "byoc_pr1" and not run["trips"]
    steady, jump, step = [s for s in run["segments"] if s["t_start"] >= 0.0]
    assert not any(s["tripped"] or s["growing_oscillation"] for s in (steady, jump, step))
    # CASE-3: at L_Th 0.1 mH and after the jump to 0.53 mH within issue 5's 1 % of rated RMS current (0.66 %, 0.70 %
    # measured); the segment of the 150 % load step, its transient included, 3.3 % measured
    assert steady["tracking_rms_pct"] < 1.0 and jump["tracking_rms_pct"] < 1.0 and step["tracking_rms_pct"] < 5.0
    # its LTI form in loop_margins beside pr's: stable over the whole sweep (to 10 mH), where pr is not
    margins = json.loads((tmp_path / "byoc" / "margins" / "margins.json").read_text())
    assert set(margins) == {"byoc_pr1", "pr"}
    assert all(b["l_th_unstable_h"] is None for b in margins["byoc_pr1"]["boundaries"].values())
    assert all(b["l_th_unstable_h"] is not None for b in margins["pr"]["boundaries"].values())
    # and in the verdict: on case5's distorted grid, pr's 3rd, 5th and 7th harmonic resonators give the lower THD
    [verdict] = [line for line in out.splitlines() if line.startswith("verdict:")]
    [thd] = [json.loads(line.split(" ", 1)[1]) for line in out.splitlines() if line.startswith("thd_pct:")]
    assert verdict.startswith("verdict: case5: ") and thd and all(set(values) == {"byoc_pr1", "pr"} for values in thd)
    assert all(values["pr"] < values["byoc_pr1"] for values in thd), thd


def test_the_loop_is_stable_at_the_corners_of_the_box_its_tuning_file_states() -> None:
    sys.path.insert(0, str(Path(__file__).parent))  # the module itself, without the registry
    try:
        import byoc_example
    finally:
        sys.path.pop(0)
    params = load_parameters()
    box = byoc_example.load_tuning(byoc_example.TUNING).design_box
    law = byoc_example.lti(params, byoc_example.TUNING)
    for l_th in box.l_th:
        for r_th in box.r_th:
            point = analyse_loop(params, law, l_th, r_th)
            assert point.stable, (l_th, r_th, point.pole_radius)
