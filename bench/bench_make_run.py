"""Benchmark: ``make run``'s parts against the in-process loop doing the same eight scenarios, in the same run.

The machine may be shared, so every part of ``make run`` (the runs side by side, then per run the start-up, the
simulation, reading the bag, the analysis, the figures; the physical limits; the comparison's figures) is given as a
ratio to the baseline measured just before it: the same eight (scenario, preset) simulations on the in-process
loop (:func:`gfvsi_tools.in_process.simulate_scenario`, the nodes' code without ROS), one after the other. The bag
reader's rate in messages/s is measured on the first run's bag, against rosbags' own deserialisation of it.
"""

from __future__ import annotations

import json
import math
import os
import tempfile
import time
from pathlib import Path

from gfvsi_bringup.scenario import shipped_scenario
from gfvsi_bringup.scenario_file import load_scenario_file
from gfvsi_tools import main_job
from gfvsi_tools.in_process import simulate_scenario
from inverter_plant import load_parameters


def in_process_loop() -> float:
    """Seconds for the eight runs of ``make run`` on the in-process loop, one after the other."""
    params = load_parameters()
    start = time.perf_counter()
    for case in main_job.CASES:
        for preset in main_job.CLAIMED:
            simulate_scenario(load_scenario_file(shipped_scenario(f"{case}.yaml"), preset, params), params=params)
    return time.perf_counter() - start


def reader_rates(bag: Path) -> dict[str, float]:
    """Messages/s of the per-step topics read in bulk (the best of three), and of rosbags deserialising them."""
    from rosbags.highlevel import AnyReader
    from rosbags.typesys import Stores, get_typestore

    from gfvsi_tools.analysis.bag_reader import read_topics

    bulk_s = math.inf
    for _ in range(3):  # the best of three, as timeit advises: the slower ones measure what else the machine did
        start = time.perf_counter()
        topics = read_topics(bag, lambda recorded: {t for t, msgtype in recorded.items()
                                                    if msgtype == "std_msgs/msg/Float64MultiArray"})
        bulk_s = min(bulk_s, time.perf_counter() - start)
    count = sum(len(t.log_time_ns) for t in topics.values())
    start = time.perf_counter()
    with AnyReader([bag], default_typestore=get_typestore(Stores.ROS2_JAZZY)) as reader:
        chosen = [c for c in reader.connections if c.topic in topics]
        for con, _stamp, raw in reader.messages(connections=chosen):
            reader.deserialize(raw, con.msgtype)
    rosbags_s = time.perf_counter() - start
    return {"messages": float(count), "bulk_messages_per_s": count / bulk_s,
            "rosbags_messages_per_s": count / rosbags_s, "bulk_over_rosbags": rosbags_s / bulk_s}


def bench_make_run(jobs: int | None = None, limit: bool = True) -> dict[str, float]:
    """Run the in-process baseline, then ``make run`` (``--jobs``, default the core count); return the figures.

    Returns
    -------
    dict
        ``in_process_s`` (the baseline), ``make_run_s`` and every part in s, each part also as ``<part>_ratio`` (part
        / baseline), the bulk reader's rates, and ``jobs``.
    """
    baseline = in_process_loop()
    with tempfile.TemporaryDirectory(prefix="gfvsi-bench-run-") as tmp:
        out = Path(tmp) / "run"
        argv = ["--out", str(out), "--no-progress", "--jobs", str(jobs or os.cpu_count() or 1)]
        start = time.perf_counter()
        status = main_job.main(argv + ([] if limit else ["--no-limit"]))
        total = time.perf_counter() - start
        if status != 0:
            raise RuntimeError(f"make run failed (exit {status})")
        timing = json.loads((out / "timing.json").read_text())
        rates = reader_rates(out / f"{main_job.CASES[0]}-{main_job.CLAIMED[0]}" / "bag")
    parts = {"make_run_s": total, "runs_side_by_side_s": timing["runs_wall_s"], "limits_s": timing["limits_s"],
             "comparison_figures_s": timing["comparison_figures_s"]}
    parts |= {f"per_run_{name}": value for name, value in timing["per_run_sum_s"].items()}
    figures = {"in_process_s": baseline, "jobs": float(timing["jobs"])} | parts
    figures |= {name.removesuffix("_s") + "_ratio": value / baseline for name, value in parts.items()}
    return figures | rates


if __name__ == "__main__":
    for key, value in bench_make_run().items():
        print(f"{key:>32}: {value:,.3f}")
