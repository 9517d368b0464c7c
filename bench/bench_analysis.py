"""Benchmark: time to analyse a synthetic 1 s (20 000-step) bag, for ``make bench``."""

from __future__ import annotations

import tempfile
import time
from pathlib import Path

import numpy as np

from gfvsi_bringup.scenario import load_scenario
from gfvsi_tools.analysis.bag_reader import read_run
from gfvsi_tools.analysis.pipeline import analyse_run
from gfvsi_tools.analysis.report import build_report
from gfvsi_tools.analysis.synthetic import write_run_bag, write_scenario
from inverter_plant import load_parameters


def bench_analysis(steps: int = 20_000) -> dict[str, float]:
    """Write a synthetic bag of ``steps`` control periods (a rated-current run with a load step half-way and 3 % of
    5th harmonic) and time reading, analysing and reporting it.

    Returns
    -------
    dict
        ``steps``; ``write_s``, ``read_s``, ``analyse_s``, ``report_s`` and ``total_s`` (read + analyse + report) in
        wall-clock seconds; ``steps_per_s`` (steps / total_s) and ``realtime_factor`` (simulated time / total_s, > 1
        is faster than real time).
    """
    params = load_parameters()
    t = np.arange(steps) * params.ts
    omega = 2.0 * np.pi * params.f0
    amplitude = np.where(t < t[-1] / 2, 0.5, 1.0) * params.i_rated_peak
    i_ref = amplitude * np.sin(omega * t)
    i_inv = i_ref + 0.03 * params.i_rated_peak * np.sin(5 * omega * t)
    v_pcc = np.sqrt(2.0) * params.v_rms * np.sin(omega * t)
    with tempfile.TemporaryDirectory() as tmp:
        run_dir = Path(tmp) / "bench_run"
        start = time.perf_counter()
        write_run_bag(run_dir / "bag", i_inv=i_inv, v_pcc=v_pcc, i_ref=i_ref, ts=params.ts)
        write_scenario(run_dir, {
            "duration_s": float(steps * params.ts), "controller": "hinf",
            "initial": {"pll_refgen": {"p_ref": params.s_rated / 2, "q_ref": 0.0}},
            "events": [{"t_s": float(t[-1] / 2), "node": "pll_refgen", "parameter": "p_ref", "value": params.s_rated}],
        })
        written = time.perf_counter()
        run = read_run(run_dir / "bag")
        read = time.perf_counter()
        analysis = analyse_run(run, load_scenario(run_dir / "scenario.yaml"), params=params)
        analysed = time.perf_counter()
        build_report([analysis], Path(tmp) / "out")
        reported = time.perf_counter()
    total = reported - written
    return {
        "steps": float(steps),
        "write_s": written - start,
        "read_s": read - written,
        "analyse_s": analysed - read,
        "report_s": reported - analysed,
        "total_s": total,
        "steps_per_s": steps / total,
        "realtime_factor": steps * params.ts / total,
    }


if __name__ == "__main__":
    for key, value in bench_analysis().items():
        print(f"{key:>16}: {value:.3f}")
