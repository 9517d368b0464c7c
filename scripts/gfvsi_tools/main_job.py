"""``make run``: the main job, and its verdict.

Runs the paper's CASE-1, CASE-2 and CASE-3 and the weak-grid case4 (L_Th to SCR 3) with the H-infinity and
PR presets (every preset with ``--all``, ``make run-all``) through the real node graph (its nodes composed in one
process on one executor, the messages over DDS; ``--separate`` for one process per node), records each to
``<out>/<case>-<controller>/bag``, analyses every bag (report.md, summary.json, figures in its ``analysis/``) and
compares the controllers of each case, segment by segment against the physical limit, in ``<out>/comparison/``
(report.md, summary.json with the ``verdict``, figures). Ends with the verdict lines.

The runs are independent graphs, so ``--jobs N`` of them (default: one per core) run side by side, each in a worker
process of its own with its own ROS domain, and each worker analyses its run and draws its figures; the gates of
the scenario runner make every bag the same as in a sequential run. ``<out>/timing.json`` records where the time went.
"""

from __future__ import annotations

import argparse
import datetime
import json
import multiprocessing
import os
import sys
import threading
import time
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

CASES = ("case1", "case2", "case3", "case4_weak_grid")
#: The presets the README's claim is about; ``--all`` runs every shipped preset.
CLAIMED = ("hinf", "pr")


@dataclass
class RunJob:
    """One run of the job: a scenario with a controller preset, recorded into ``out``."""

    case: str
    controller: str
    out: Path
    scenario: Path
    bridge: str = "averaged"
    composed: bool = True
    warmup: bool = False
    system: Path | None = None  # the inverter's system file (None: the scenario's, else the shipped one)

    @property
    def name(self) -> str:
        """``<case>-<controller>``, the run directory's name."""
        return f"{self.case}-{self.controller}"


@dataclass
class RunOutcome:
    """What a worker did with a :class:`RunJob`: the analysis, the report's console table and the times (s)."""

    job: RunJob
    analysis: Any = None  # gfvsi_tools.analysis.pipeline.RunAnalysis
    console: str = ""
    steps: int = 0
    steps_per_s: float = 0.0
    error: str | None = None
    times: dict[str, float] = field(default_factory=dict)


def run_job(job: RunJob, progress: Any = None) -> RunOutcome:
    """Run, read, analyse and report one job (in a worker process); never raises for a failed run or bag.

    ``progress`` (a queue) receives ``(job name, step)`` at every gate the plant reaches.
    """
    from gfvsi_bringup.runner import OutputError, RunError, run_scenario
    from gfvsi_bringup.scenario import ScenarioError, find_scenario, load_scenario
    from gfvsi_tools.analysis.bag_reader import BagFormatError, read_run
    from gfvsi_tools.analysis.pipeline import analyse_run
    from gfvsi_tools.analysis.report import build_report
    from inverter_plant import load_parameters

    outcome = RunOutcome(job)
    start = time.perf_counter()
    on_gate = None if progress is None else (lambda step: progress.put((job.name, step)))
    try:
        result = run_scenario(job.scenario, job.out, job.controller, job.bridge, show=lambda _line: None,
                              composed=job.composed, on_gate=on_gate, system=job.system)
    except (RunError, OutputError, ScenarioError) as error:
        outcome.error = f"{job.name} failed: {error}"
        return outcome
    ran = time.perf_counter()
    outcome.steps, outcome.steps_per_s = result.steps, result.steps_per_s
    params = load_parameters(result.out / "system.yaml")  # the run's own copy
    try:
        run = read_run(result.out, default_ts=params.ts)
    except BagFormatError as error:
        outcome.error = f"the bag of {job.name} could not be analysed: {error}"
        return outcome
    read = time.perf_counter()
    found = find_scenario(run.bag)
    outcome.analysis = analyse_run(run, load_scenario(found) if found else None, params=params)
    analysed = time.perf_counter()
    outcome.console = build_report([outcome.analysis], result.out / "analysis", warmup=job.warmup).console
    outcome.times = {"run_s": ran - start, "startup_s": result.startup_s, "sim_s": result.sim_wall_s,
                     "read_s": read - ran, "analysis_s": analysed - read, "figures_s": time.perf_counter() - analysed}
    return outcome


def _invalid(jobs: list[RunJob]) -> list[str]:
    """Return why the jobs that cannot run cannot, one message each (a message shared by several, once).

    E.g. the scenario's system file is unreadable, or a preset's file was made for another inverter.
    """
    from gfvsi_bringup.scenario import ScenarioError
    from inverter_plant import ParameterError

    problems: list[str] = []
    refused: set[str] = set()  # a preset refused once (e.g. made for another inverter) is not reported per case
    for job in jobs:
        if job.controller in refused:
            continue
        try:
            _steps(job)
        except (ScenarioError, ParameterError) as error:
            problems.append(f"{job.name}: {error}")
            refused.add(job.controller)
    return problems


def _steps(job: RunJob) -> int:
    from gfvsi_bringup.scenario_file import load_scenario_file, total_steps
    from inverter_plant import load_parameters

    scenario = load_scenario_file(job.scenario, job.controller, system=job.system)
    return total_steps(scenario, load_parameters(scenario.system).ts)


class Workers:
    """The worker processes of a job (spawned: each starts rclpy and DDS afresh) and the queue of their progress.

    A context manager; ``pool`` takes the runs, then the comparison's figures (its workers have the analysis loaded).
    """

    def __init__(self, count: int) -> None:
        self.count = count
        self._context = multiprocessing.get_context("spawn")

    def __enter__(self) -> Workers:
        """Start the manager of the progress queue and the pool."""
        self._manager = self._context.Manager()
        self.steps = self._manager.Queue()
        self.pool = ProcessPoolExecutor(max_workers=self.count, mp_context=self._context)
        return self

    def __exit__(self, *_exc: object) -> None:
        """End the pool (cancelling what has not started) and the manager."""
        self.pool.shutdown(cancel_futures=True)
        self._manager.shutdown()


def run_jobs(jobs: list[RunJob], workers: int | Workers, *, bar: bool = True) -> list[RunOutcome]:
    """Run ``jobs`` on ``workers`` processes side by side (one at a time for 1); return their outcomes in order.

    One tqdm bar counts the simulated steps of the whole job. The first failure cancels the jobs not started yet.
    """
    if isinstance(workers, int):
        with Workers(workers) as started:
            return run_jobs(jobs, started, bar=bar)
    from tqdm import tqdm

    totals = {job.name: _steps(job) for job in jobs}
    progress = tqdm(total=sum(totals.values()), unit="step", unit_scale=True, desc="make run", disable=not bar,
                    dynamic_ncols=True, file=sys.stderr)
    done: dict[str, int] = dict.fromkeys(totals, 0)

    def advance() -> None:
        while (item := workers.steps.get()) is not None:
            name, step = item
            progress.update(max(0, step - done[name]))
            done[name] = max(done[name], step)

    reader = threading.Thread(target=advance, daemon=True)
    reader.start()
    try:
        futures: list[Future[RunOutcome]] = [workers.pool.submit(run_job, job, workers.steps) for job in jobs]
        pending = set(futures)
        while pending:
            finished, pending = wait(pending, return_when=FIRST_COMPLETED)
            for future in finished:
                outcome = future.result()
                if outcome.error is not None:
                    for other in pending:
                        other.cancel()
                else:
                    name = outcome.job.name
                    progress.update(totals[name] - done[name])
                    done[name] = totals[name]
                    progress.write(f"  {name}: {outcome.steps} steps, {outcome.steps_per_s:,.0f} steps/s")
        return [RunOutcome(jobs[i], error="cancelled") if f.cancelled() else f.result() for i, f in enumerate(futures)]
    finally:
        workers.steps.put(None)
        reader.join(timeout=5.0)
        progress.close()


def main(argv: list[str] | None = None) -> int:
    """Run ``make run``: every job, its analysis and the comparison; return the exit status.

    0 done, 1 a run or analysis failed, 2 the output folder is in use or holds files.
    """
    from gfvsi_bringup.nodes import PRESETS
    from gfvsi_common.outdir import OutputDirError, claim_output_dir

    parser = argparse.ArgumentParser(prog="make run", description=__doc__.split("\n\n")[1].replace("\n", " "))
    parser.add_argument("--out", type=Path, help="output folder (default: runs/<timestamp>; make run RUN_DIR=...)")
    parser.add_argument("--bridge", choices=("averaged", "switched"), default="averaged")
    parser.add_argument("--all", action="store_true", help=f"every preset ({', '.join(PRESETS)}), not only "
                        f"{', '.join(CLAIMED)}")
    parser.add_argument("--no-limit", action="store_true", help="leave out the physical limit of each segment")
    parser.add_argument("--warmup", action="store_true", help="draw the warm-up (t < 0) in the figures too")
    parser.add_argument("--separate", action="store_true",
                        help="one process per node (default: each graph composed in one process; the same bags)")
    parser.add_argument("--jobs", type=int, default=os.cpu_count() or 1, metavar="N",
                        help="runs side by side, each graph on a ROS domain of its own (default: the core count, "
                             f"{os.cpu_count() or 1} here)")
    parser.add_argument("--system", type=Path, metavar="FILE",
                        help="the inverter's system file for every run (make run SYSTEM=FILE; default: the shipped "
                             "one); each preset's file must be made for it, else nothing runs")
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")
    args = parser.parse_args(argv)
    if args.jobs < 1:
        parser.error(f"--jobs must be at least 1, got {args.jobs}")
    started = time.perf_counter()
    out = args.out or Path("runs") / datetime.datetime.now().strftime("%Y%m%d-%H%M%S")
    try:  # the whole job's folder, so a second job on it is refused at once rather than at its first run
        claim = claim_output_dir(out, "make run", option="RUN_DIR", force_option=None)
    except OutputDirError as error:
        print(f"make run: {error}", file=sys.stderr)
        return 2
    with claim:
        return _job(args, claim.path, started)


def _job(args: argparse.Namespace, out: Path, started: float) -> int:
    """Run every job into ``out`` (claimed), side by side; analyse, compare; return the exit status."""
    from gfvsi_bringup.nodes import PRESETS
    from gfvsi_bringup.scenario import shipped_scenario

    scenarios = shipped_scenario("case1.yaml").parent
    jobs = [RunJob(case, controller, out / f"{case}-{controller}", scenarios / f"{case}.yaml", args.bridge,
                   not args.separate, args.warmup, args.system)
            for case in CASES for controller in (PRESETS if args.all else CLAIMED)]
    if problems := _invalid(jobs):  # before any graph starts: e.g. a preset made for another inverter
        for problem in problems:
            print(f"make run: {problem}", file=sys.stderr)
        return 2
    with Workers(min(args.jobs, len(jobs))) as workers:
        outcomes = run_jobs(jobs, workers, bar=not args.no_progress)
        failed = [o.error for o in outcomes if o.error is not None and o.error != "cancelled"]
        if failed:
            for error in failed:
                print(f"make run: {error}", file=sys.stderr)
            return 1
        ran = time.perf_counter()
        for outcome in outcomes:
            print(outcome.console)

        from gfvsi_tools.analysis.verdict import compare, write_comparison

        runs: dict[str, dict[str, Any]] = {}
        run_dirs: dict[str, dict[str, str]] = {}
        for outcome in outcomes:
            runs.setdefault(outcome.job.case, {})[outcome.job.controller] = outcome.analysis
            run_dirs.setdefault(outcome.job.case, {})[outcome.job.controller] = str(outcome.job.out)
        comparison = compare(runs, limit=not args.no_limit, progress=lambda message: print(f"  {message}"))
        compared = time.perf_counter()
        written = write_comparison(comparison, runs, out / "comparison", run_dirs=run_dirs, warmup=args.warmup,
                                   executor=workers.pool)
        finished = time.perf_counter()
    parts = ("run_s", "startup_s", "sim_s", "read_s", "analysis_s", "figures_s")
    timing = {"wall_s": finished - started, "jobs": min(args.jobs, len(jobs)), "runs_wall_s": ran - started,
              "limits_s": compared - ran, "comparison_figures_s": finished - compared,
              "per_run_sum_s": {part: sum(o.times[part] for o in outcomes) for part in parts},
              "per_run": {o.job.name: o.times for o in outcomes}}
    (out / "timing.json").write_text(json.dumps(timing, indent=1) + "\n", encoding="utf-8")
    print(f"make run: runs, bags and reports are in {out}/; the comparison is {written.report_md} "
          f"({timing['wall_s']:.0f} s, {timing['jobs']} side by side)")
    print("verdict:")
    for line in written.lines:
        print(f"  {line}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
