"""The analysis loads neither python-control nor rclpy, and ``analyze_bag --help`` loads not even numpy.

Checked in a fresh interpreter (``sys.modules``), since this test process has imported everything already.
"""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np

from gfvsi_tools.analysis.synthetic import write_run_bag, write_scenario
from inverter_plant import load_parameters

HEAVY = ("control", "slycot", "rclpy")


def _loaded(code: str, names: tuple[str, ...]) -> list[str]:
    probe = f"{code}\nimport json, sys\nprint(json.dumps([m for m in {list(names)!r} if m in sys.modules]))"
    done = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, timeout=300, check=True)
    return json.loads(done.stdout.strip().splitlines()[-1])


def test_help_loads_no_numerics():
    code = ("import contextlib, io\nfrom gfvsi_tools.analyze_cli import main\n"
            "with contextlib.suppress(SystemExit), contextlib.redirect_stdout(io.StringIO()):\n    main(['--help'])")
    assert _loaded(code, ("numpy", "matplotlib", "rosbags", *HEAVY)) == []


def test_analysis_loads_neither_control_nor_rclpy(tmp_path):
    params = load_parameters()
    n = 4000
    t = np.arange(n) * params.ts
    i_ref = params.i_rated_peak * np.sin(2 * np.pi * params.f0 * t)
    write_run_bag(tmp_path / "run" / "bag", i_inv=0.99 * i_ref, v_pcc=325.0 * np.sin(2 * np.pi * params.f0 * t),
                  i_ref=i_ref, ts=params.ts)
    write_scenario(tmp_path / "run", {"duration_s": n * params.ts, "controller": "hinf", "events": [
        {"t_s": n * params.ts / 2, "node": "pll_refgen", "parameter": "p_ref", "value": params.s_rated}]})
    run, out = tmp_path / "run", tmp_path / "out"
    code = (f"from gfvsi_tools.analyze_cli import main\nassert main([{str(run)!r}, '--out', {str(out)!r}, '--quiet']) "
            f"== 0\nfrom gfvsi_tools import read_run\nread_run({str(run)!r})\n"
            "from gfvsi_tools.analysis import analyse_bag\nfrom gfvsi_tools.analysis.verdict import compare, "
            f"write_comparison\nruns = {{'case': {{'hinf': analyse_bag({str(run)!r})}}}}\n"
            f"write_comparison(compare(runs, limit=False), runs, {str(tmp_path / 'comparison')!r})\n"
            "import gfvsi_tools.analysis.limit")  # the physical limit: the plant's matrices, no python-control
    assert _loaded(code, HEAVY) == []
    assert (out / "report.md").is_file() and (tmp_path / "comparison" / "report.md").is_file()
