"""The sweep tool's targets (issue 15): the in-process loop's steps/s per worker, the loop figures per case, and the
shipped ``scr_boundary`` SPEC end to end on every core of this machine.

Targets: >= 50 000 simulated steps/s per worker on the averaged bridge with the PLL and the controller in the loop;
the stability/margin figures of a case in < 50 ms; ``scr_boundary.yaml`` (205 cases, 820 runs) in < 2 minutes on
2 cores.
Absolute rates depend on what else the machine runs: the load average is printed beside them.
"""

from __future__ import annotations

import os
import statistics
import tempfile
import time
from pathlib import Path

from gfvsi_bringup.nodes import PRESETS
from gfvsi_bringup.scenario import shipped_scenario
from gfvsi_bringup.scenario_file import load_scenario_file
from gfvsi_tools.in_process import simulate_scenario
from gfvsi_tools.presets import has_lti
from gfvsi_tools.sweep import load_sweep, run_sweep
from gfvsi_tools.sweep.cli import write_results
from gfvsi_tools.sweep.evaluate import loop_figures

SPEC = Path(__file__).resolve().parents[1] / "scripts" / "sweeps" / "scr_boundary.yaml"


def bench_loop_throughput() -> dict[str, float]:
    """Simulated steps/s of CASE-3 (16 000 steps) on the in-process loop, per preset, one process."""
    out: dict[str, float] = {}
    for preset in PRESETS:
        scenario = load_scenario_file(shipped_scenario("case3.yaml"), preset)
        start = time.perf_counter()
        run = simulate_scenario(scenario)
        out[f"{preset}_steps_per_s"] = run.data.t.size / (time.perf_counter() - start)
    out["min_steps_per_s"] = min(out.values())
    return out


def bench_loop_figures(cases: int = 20) -> dict[str, float]:
    """Milliseconds per case of the loop figures (stability, |S_i| peak, margins, damping), median and worst."""
    sweep = load_sweep(SPEC)
    out: dict[str, float] = {}
    for preset in (preset for preset in PRESETS if has_lti(preset)):
        loop_figures(sweep, preset, sweep.cases[0].values)  # the controller's LTI form is loaded once per process
        times = []
        for case in sweep.cases[:: max(1, len(sweep.cases) // cases)]:
            start = time.perf_counter()
            loop_figures(sweep, preset, case.values)
            times.append(1e3 * (time.perf_counter() - start))
        out[f"{preset}_ms_median"] = statistics.median(times)
        out[f"{preset}_ms_max"] = max(times)
    return out


def bench_scr_boundary() -> dict[str, float]:
    """Wall time of ``sweep scripts/sweeps/scr_boundary.yaml`` with every core: runs, summary, figures."""
    start = time.perf_counter()
    sweep = load_sweep(SPEC)
    with tempfile.TemporaryDirectory(prefix="gfvsi-bench-sweep-") as tmp:
        outcome = run_sweep(sweep, Path(tmp), progress=False)
        runs_s = time.perf_counter() - start
        write_results(sweep, outcome.rows, Path(tmp))
    total = time.perf_counter() - start
    return {"runs": float(len(outcome.rows)), "workers": float(len(os.sched_getaffinity(0))), "runs_s": runs_s,
            "total_s": total, "target_s": 120.0, "load_average_1min": os.getloadavg()[0]}


if __name__ == "__main__":
    for name, bench in (("in-process loop, steps/s per worker (target >= 50 000)", bench_loop_throughput),
                        ("loop figures per case, ms (target < 50)", bench_loop_figures),
                        ("scr_boundary.yaml end to end, s (target < 120)", bench_scr_boundary)):
        print(f"{name}: " + ", ".join(f"{k} = {v:,.4g}" for k, v in bench().items()), flush=True)
