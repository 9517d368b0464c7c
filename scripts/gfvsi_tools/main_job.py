"""``make run``: the main job on the built-in defaults.

Runs the paper's CASE-3 and the weak-grid case4 (L_Th to 4.6 mH, SCR 3) with both controllers, and CASE-1 and CASE-2
with H-infinity, through the real node graph, records each to ``runs/<timestamp>/<case>-<controller>/bag``, analyses
every bag (report.md, summary.json, figures in its ``analysis/``) and writes the H-infinity-against-PR comparison of
each two-controller case to ``runs/<timestamp>/<case>-comparison``.
"""

from __future__ import annotations

import argparse
import datetime
import sys
from pathlib import Path

from gfvsi_bringup.runner import RunError, run_scenario
from gfvsi_bringup.scenario import shipped_scenario
from gfvsi_tools.analysis.bag_reader import BagFormatError
from gfvsi_tools.analysis.pipeline import analyse_bag
from gfvsi_tools.analysis.report import build_report

SCENARIOS = shipped_scenario("case1.yaml").parent
JOBS = (("case3", "hinf"), ("case3", "pr"), ("case4_weak_grid", "hinf"), ("case4_weak_grid", "pr"),
        ("case1", "hinf"), ("case2", "hinf"))
COMPARED = ("case3", "case4_weak_grid")


def main(argv: list[str] | None = None) -> int:
    """Run ``make run``: every job, its analysis and the comparisons; return 0, or 1 if a run or analysis failed."""
    parser = argparse.ArgumentParser(prog="make run", description=__doc__.split("\n\n")[1].replace("\n", " "))
    parser.add_argument("--out", type=Path, help="output folder (default: runs/<timestamp>)")
    parser.add_argument("--bridge", choices=("averaged", "switched"), default="averaged")
    args = parser.parse_args(argv)
    out = args.out or Path("runs") / datetime.datetime.now().strftime("%Y%m%d-%H%M%S")
    analyses = {}
    for case, controller in JOBS:
        name = f"{case}-{controller}"
        try:
            result = run_scenario(SCENARIOS / f"{case}.yaml", out / name, controller, args.bridge)
        except RunError as error:
            print(f"make run: {name} failed: {error}", file=sys.stderr)
            return 1
        print(f"  {name}: {result.steps} steps in {result.wall_s:.1f} s ({result.steps_per_s:,.0f} steps/s)")
        try:
            analyses[name] = analyse_bag(result.out)
            files = build_report([analyses[name]], result.out / "analysis")
        except BagFormatError as error:
            print(f"make run: the bag of {name} could not be analysed: {error}", file=sys.stderr)
            return 1
        print(files.console)
    reports = []
    for case in COMPARED:
        comparison = build_report([analyses[f"{case}-hinf"], analyses[f"{case}-pr"]], out / f"{case}-comparison")
        print(comparison.console)
        reports.append(str(comparison.report_md))
    print(f"make run: runs, bags and reports are in {out}/ (comparisons: {', '.join(reports)})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
