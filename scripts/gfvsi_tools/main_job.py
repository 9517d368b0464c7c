"""``make run``: the main job, and its verdict.

Runs the paper's CASE-1, CASE-2 and CASE-3 and the weak-grid case4 (L_Th to 4.6 mH, SCR 3) with the H-infinity and
PR presets (every preset with ``--all``, ``make run-all``) through the real node graph (its nodes composed in one
process on one executor, the messages over DDS; ``--separate`` for one process per node), records each to
``<out>/<case>-<controller>/bag``, analyses every bag (report.md, summary.json, figures in its ``analysis/``) and
compares the controllers of each case, segment by segment against the physical limit, in ``<out>/comparison/``
(report.md, summary.json with the ``verdict``, figures). Ends with the verdict lines.
"""

from __future__ import annotations

import argparse
import datetime
import sys
from pathlib import Path

from gfvsi_bringup.nodes import PRESETS
from gfvsi_bringup.runner import RunError, run_scenario
from gfvsi_bringup.scenario import shipped_scenario
from gfvsi_common.outdir import OutputDirError, claim_output_dir
from gfvsi_tools.analysis.bag_reader import BagFormatError
from gfvsi_tools.analysis.pipeline import RunAnalysis, analyse_bag
from gfvsi_tools.analysis.report import build_report
from gfvsi_tools.analysis.verdict import compare, write_comparison

SCENARIOS = shipped_scenario("case1.yaml").parent
CASES = ("case1", "case2", "case3", "case4_weak_grid")
#: The presets the README's claim is about; ``--all`` runs every shipped preset.
CLAIMED = ("hinf", "pr")


def main(argv: list[str] | None = None) -> int:
    """Run ``make run``: every job, its analysis and the comparison; return the exit status.

    0 done, 1 a run or analysis failed, 2 the output folder is in use or holds files.
    """
    parser = argparse.ArgumentParser(prog="make run", description=__doc__.split("\n\n")[1].replace("\n", " "))
    parser.add_argument("--out", type=Path, help="output folder (default: runs/<timestamp>; make run RUN_DIR=...)")
    parser.add_argument("--bridge", choices=("averaged", "switched"), default="averaged")
    parser.add_argument("--all", action="store_true", help=f"every preset ({', '.join(PRESETS)}), not only "
                        f"{', '.join(CLAIMED)}")
    parser.add_argument("--no-limit", action="store_true",
                        help="leave out the physical limit (about 3 min for the 14 segments on this machine)")
    parser.add_argument("--warmup", action="store_true", help="draw the warm-up (t < 0) in the figures too")
    parser.add_argument("--separate", action="store_true",
                        help="one process per node (default: each graph composed in one process; the same bags)")
    args = parser.parse_args(argv)
    out = args.out or Path("runs") / datetime.datetime.now().strftime("%Y%m%d-%H%M%S")
    try:  # the whole job's folder, so a second job on it is refused at once rather than at its first run
        claim = claim_output_dir(out, "make run", option="RUN_DIR", force_option=None)
    except OutputDirError as error:
        print(f"make run: {error}", file=sys.stderr)
        return 2
    with claim:
        return _job(args, claim.path)


def _job(args: argparse.Namespace, out: Path) -> int:
    """Run every job into ``out`` (claimed), analyse, compare; return the exit status."""
    controllers = PRESETS if args.all else CLAIMED
    runs: dict[str, dict[str, RunAnalysis]] = {}
    run_dirs: dict[str, dict[str, str]] = {}
    for case in CASES:
        for controller in controllers:
            name = f"{case}-{controller}"
            try:
                result = run_scenario(SCENARIOS / f"{case}.yaml", out / name, controller, args.bridge,
                                      composed=not args.separate)
            except RunError as error:
                print(f"make run: {name} failed: {error}", file=sys.stderr)
                return 1
            print(f"  {name}: {result.steps} steps in {result.wall_s:.1f} s ({result.steps_per_s:,.0f} steps/s)")
            try:
                analysis = analyse_bag(result.out)
            except BagFormatError as error:
                print(f"make run: the bag of {name} could not be analysed: {error}", file=sys.stderr)
                return 1
            files = build_report([analysis], result.out / "analysis", warmup=args.warmup)
            print(files.console)
            runs.setdefault(case, {})[controller] = analysis
            run_dirs.setdefault(case, {})[controller] = str(result.out)
    comparison = compare(runs, limit=not args.no_limit, progress=lambda message: print(f"  {message}"))
    written = write_comparison(comparison, runs, out / "comparison", run_dirs=run_dirs, warmup=args.warmup)
    print(f"make run: runs, bags and reports are in {out}/; the comparison is {written.report_md}")
    print("verdict:")
    for line in written.lines:
        print(f"  {line}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
