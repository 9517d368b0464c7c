"""Benchmarks for ``make bench``: analysing a synthetic 1 s (20 000-step) bag, and each figure of a CASE-3 run."""

from __future__ import annotations

import statistics
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

from gfvsi_bringup.scenario import load_scenario, shipped_scenario
from gfvsi_bringup.scenario_file import load_scenario_file
from gfvsi_tools.analysis import figures
from gfvsi_tools.analysis.bag_reader import read_run
from gfvsi_tools.analysis.pipeline import analyse_run
from gfvsi_tools.analysis.report import build_report
from gfvsi_tools.analysis.synthetic import write_run_bag, write_scenario
from gfvsi_tools.in_process import simulate_scenario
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


def bench_figures(repeats: int = 5) -> dict[str, float]:
    """Time each per-run figure of CASE-3 with ``hinf`` (on the in-process loop), as ``analyze_bag`` draws them.

    The figures' target is 0.3 s each on an idle 2-core machine (issue 29). Each is drawn once to warm up, then
    ``repeats`` times; on a loaded machine the process's CPU time stays nearer the idle wall-clock time than the wall
    clock does, so both are given. Forked figure workers (``build_report(jobs=N)``) took ~15 % longer over their first
    figure than this in-process time (measured under load).

    Returns
    -------
    dict
        ``<kind>_s`` (median wall clock) and ``<kind>_cpu_s`` (median CPU time), s, for ``tracking``, ``power`` and
        ``spectrum`` (the last segment's).
    """
    params = load_parameters()
    scenario = load_scenario_file(shipped_scenario("case3.yaml"), "hinf", params)
    analysis = analyse_run(simulate_scenario(scenario, params=params).data, scenario, params=params)
    last = analysis.segments[-1]
    kinds: dict[str, Callable[[Path], object]] = {
        "tracking": lambda path: figures.tracking_figure(analysis, path),
        "power": lambda path: figures.power_figure(analysis, path),
        "spectrum": lambda path: figures.spectrum_figure(analysis, last, path),
    }
    out: dict[str, float] = {}
    with tempfile.TemporaryDirectory() as tmp:
        for kind, draw in kinds.items():
            path = Path(tmp) / f"{kind}.png"
            draw(path)
            wall, cpu = [], []
            for _ in range(repeats):
                start, start_cpu = time.perf_counter(), time.process_time()
                draw(path)
                wall.append(time.perf_counter() - start)
                cpu.append(time.process_time() - start_cpu)
            out[f"{kind}_s"] = statistics.median(wall)
            out[f"{kind}_cpu_s"] = statistics.median(cpu)
    return out


if __name__ == "__main__":
    for key, value in (bench_analysis() | bench_figures()).items():
        print(f"{key:>16}: {value:.3f}")
