"""``make bench`` (``python bench/run.py``): speed figures of the models in process and of the lockstep graph over DDS.

Absolute rates depend on how loaded the machine is, so each DDS figure is set against floors measured in the same
run: the bare two-process rclpy ping-pong, and the graph's nodes without their work (``gfvsi_testing.floor_nodes``:
the same topics, message sizes and executor, no physics, PLL, controller or bag) as four processes and in one
process (with and without the recorder's subscriptions). The targets are ratios: the full graph in separate
processes >= 0.9x the four-process floor, composed >= 0.75x the one-process floor with the recorder. The floor
nodes publish message objects, as when the targets were set; the graph's nodes publish CDR bytes, so the bench
also runs the floors that way (``*_bytes``) and gives each ratio against those too, for reading, without a target.
``make run`` itself is timed part by part against the in-process loop doing its eight runs (``bench_make_run``).
Everything printed is also written to ``bench.json`` (``--json``).
"""

from __future__ import annotations

import argparse
import json
import math
import tempfile
import time
from pathlib import Path

from bench_analysis import bench_analysis, bench_figures
from bench_hinf_design import bench_pipeline
from bench_hinf_runtime import bench_runtime
from bench_make_run import bench_make_run
from bench_pll import bench_pll
from bench_pr import bench_controller
from bench_predictive import bench_controllers as bench_predictive
from bench_recorder import bench_recorder
from bench_sweep import bench_loop_figures, bench_loop_throughput, bench_scr_boundary

from gfvsi_bringup.graph_client import GraphClient
from gfvsi_bringup.processes import Graph
from gfvsi_bringup.runner import run_scenario
from gfvsi_bringup.scenario import shipped_scenario
from gfvsi_testing import pingpong
from inverter_plant import load_parameters
from inverter_plant.simulator import InverterPlant


def plant_in_process(bridge: str, n_steps: int, repeats: int = 3) -> dict[str, float]:
    """Steps/s of the plant model alone, the best of ``repeats`` runs of ``n_steps`` (as ``timeit`` advises: the
    slower runs measure what else the machine was doing)."""
    params = load_parameters()
    omega, ts = params.omega0, params.ts
    best = math.inf
    for _ in range(repeats):
        plant = InverterPlant(params, l_th=1e-4, bridge_model=bridge)
        start = time.perf_counter()
        for k in range(n_steps):
            plant.measure()
            plant.advance(350.0 * math.sin(omega * k * ts))
        best = min(best, time.perf_counter() - start)
    return {"steps_per_s": n_steps / best, "realtime_factor": n_steps * ts / best, "repeats": repeats}


def lockstep_over_dds(n_steps: int, log_dir: Path) -> dict[str, float]:
    """Plant node + proportional controller (two processes), and the ping-pong between two processes."""
    with Graph(log_dir / "lockstep") as graph:
        graph.start("plant", "inverter_plant.plant_node", {"run_until_step": 0})
        graph.start("controller", "gfvsi_testing.proportional_controller")
        with GraphClient(graph.domain_id) as client:
            client.spin_until(lambda: client.held_at(0), 30.0, "the plant to hold at step 0")
            start = time.perf_counter()
            client.set_parameters("inverter_plant", {"run_until_step": n_steps})
            client.spin_until(lambda: client.held_at(n_steps), 300.0, f"the plant to reach step {n_steps}")
            lockstep = n_steps / (time.perf_counter() - start)
    with Graph(log_dir / "pingpong") as graph:
        graph.start("echo", "gfvsi_testing.pingpong")
        bare = pingpong.ping(graph.domain_id, n_steps)
    return {"lockstep_steps_per_s": lockstep, "pingpong_round_trips_per_s": bare, "ratio": lockstep / bare}


#: the floor layouts: name -> the roles of each process, and whether the nodes publish CDR bytes
FLOORS = {
    "four_processes": ([["plant"], ["refgen"], ["controller"], ["recorder"]], False),
    "one_process": ([["plant", "refgen", "controller"]], False),
    "one_process_with_recorder": ([["plant", "refgen", "controller", "recorder"]], False),
    # For reading the ratios, no target: the graph's nodes publish bytes (gfvsi_interfaces.wire.Layout.serialize),
    # which saves rclpy's message conversion; the floors above convert, as when the targets were set.
    "four_processes_bytes": ([["plant"], ["refgen"], ["controller"], ["recorder"]], True),
    "one_process_with_recorder_bytes": ([["plant", "refgen", "controller", "recorder"]], True),
}
TARGETS = {"separate": ("four_processes", 0.9), "composed": ("one_process_with_recorder", 0.75)}
MODEL_TARGETS = {"averaged": 200_000, "switched": 50_000}  # steps/s of the plant model in process


def floor(layout: list[list[str]], n_steps: int, log_dir: Path, publish_bytes: bool = False) -> float:
    """Steps/s of the floor nodes in ``layout`` (a list of processes, each a list of roles)."""
    readers = 3 if any("recorder" in roles for roles in layout) else 2
    result = log_dir / "floor.json"
    with Graph(log_dir) as graph:
        for roles in layout:
            graph.start("+".join(roles), "gfvsi_testing.floor_nodes",
                        {"steps": n_steps, "readers": readers, "result_file": str(result),
                         "publish_bytes": publish_bytes},
                        arguments=("--nodes", ",".join(roles)))
        deadline = time.monotonic() + 300.0
        while not result.exists():
            if graph.dead() or time.monotonic() > deadline:
                raise RuntimeError(f"the floor {layout} did not finish: {graph.first_death() or 'timed out'}")
            time.sleep(0.05)
    return json.loads(result.read_text())["steps_per_s"]


def graph_figures(n_floor_steps: int, tmp: Path) -> dict[str, object]:
    """The floors, then CASE-3 through the full graph separate and composed, and their ratios (same run)."""
    floors = {name: floor(layout, n_floor_steps, tmp / name, publish_bytes)
              for name, (layout, publish_bytes) in FLOORS.items()}
    runs = {}
    for mode in ("separate", "composed"):
        run = run_scenario(shipped_scenario("case3.yaml"), tmp / mode, "hinf", show=lambda _: None,
                           composed=mode == "composed")
        runs[mode] = {"steps_per_s": run.steps_per_s, "startup_s": run.startup_s, "wall_s": run.wall_s,
                      "sim_wall_s": run.sim_wall_s, "steps": run.steps}
    ratios = {mode: {"floor": name, "ratio": runs[mode]["steps_per_s"] / floors[name], "target": target,
                     "ratio_to_bytes_floor": runs[mode]["steps_per_s"] / floors[f"{name}_bytes"]}
              for mode, (name, target) in TARGETS.items()}
    return {"floors_steps_per_s": floors, "case3_hinf": runs, "ratios": ratios}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="bench", description=__doc__.split("\n\n")[0])
    parser.add_argument("--steps", type=int, default=10_000, help="lockstep steps over DDS (and ping-pongs)")
    parser.add_argument("--model-steps", type=int, default=40_000, help="plant steps in process per bridge")
    parser.add_argument("--floor-steps", type=int, default=20_000, help="steps of each floor layout")
    parser.add_argument("--json", type=Path, default=Path("bench.json"), help="where to write every figure")
    args = parser.parse_args(argv)
    report: dict[str, object] = {}
    print("plant model in process:")
    for bridge, target in MODEL_TARGETS.items():
        result = plant_in_process(bridge, args.model_steps)
        report[f"plant_model_{bridge}"] = {**result, "target_steps_per_s": target}
        verdict = "meets" if result["steps_per_s"] >= target else "BELOW"
        print(f"  {bridge:<9} {result['steps_per_s']:>10,.0f} steps/s  ({result['realtime_factor']:.2f}x real time; "
              f"{verdict} the {target:,} target)")
    with tempfile.TemporaryDirectory(prefix="gfvsi-bench-") as tmp:
        print(f"lockstep over DDS, {args.steps} steps (plant + proportional controller, two processes):")
        dds = lockstep_over_dds(args.steps, Path(tmp))
    rate = dds["lockstep_steps_per_s"]
    real_time = 1.0 / load_parameters().ts  # steps/s of the shipped system's control period
    print(f"  lockstep  {rate:>10,.0f} steps/s  ({rate / real_time:.3f}x real time)")
    print(f"  ping-pong {dds['pingpong_round_trips_per_s']:>10,.0f} round trips/s (bare rclpy, same run)")
    print(f"  lockstep / ping-pong = {dds['ratio']:.2f}")
    report["lockstep_two_processes"] = dds
    with tempfile.TemporaryDirectory(prefix="gfvsi-bench-") as tmp:
        print("CASE-3 (hinf, averaged bridge, recorded) through the full graph against the floors of this run:")
        figures = graph_figures(args.floor_steps, Path(tmp))
    report["graph"] = figures
    for name, rate in figures["floors_steps_per_s"].items():
        print(f"  floor {name:<26} {rate:>10,.0f} steps/s")
    for mode, run in figures["case3_hinf"].items():
        ratio = figures["ratios"][mode]
        verdict = "meets" if ratio["ratio"] >= ratio["target"] else "BELOW"
        print(f"  graph {mode:<26} {run['steps_per_s']:>10,.0f} steps/s ({run['steps_per_s'] / real_time:.3f}x real "
              f"time), start-up {run['startup_s']:.1f} s of {run['wall_s']:.1f} s; {ratio['ratio']:.2f}x the "
              f"{ratio['floor']} floor ({verdict} the {ratio['target']}x target; "
              f"{ratio['ratio_to_bytes_floor']:.2f}x its _bytes variant)")
    for name, bench in (
        ("PLL + reference in process", bench_pll),
        ("H-infinity runtime controller", bench_runtime),
        ("PR controller", bench_controller),
        ("deadbeat and MPC controllers, us per step in closed loop, PR as yardstick (MPC budget 200)",
         bench_predictive),
        ("H-infinity design pipeline, s per stage", bench_pipeline),
        ("bag recorder", bench_recorder),
        ("bag analysis of a 1 s bag", bench_analysis),
        ("figures of a CASE-3 run, s each (target <= 0.3 idle; the CPU time is the nearer to it when loaded)",
         bench_figures),
        ("sweep: in-process loop, steps/s per worker (target >= 50 000)", bench_loop_throughput),
        ("sweep: loop figures per case, ms (target < 50)", bench_loop_figures),
        ("sweep: scr_boundary.yaml end to end, s (target < 120 on 2 cores)", bench_scr_boundary),
        ("make run: its parts in s and as ratios to the same eight runs on the in-process loop", bench_make_run),
    ):
        figures = bench()
        report[name] = figures
        print(f"{name}: " + ", ".join(f"{k} = {v:,.4g}" if isinstance(v, float) else f"{k} = {v}"
                                     for k, v in figures.items()))
    args.json.write_text(json.dumps(report, indent=2) + "\n")
    print(f"bench: every figure is in {args.json}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
