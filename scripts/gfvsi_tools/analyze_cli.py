"""``analyze_bag``: analyse recorded gfvsi bags and write report.md, summary.json and PNG figures."""

from __future__ import annotations

import argparse
import os
import sys
from collections.abc import Sequence
from pathlib import Path

DESCRIPTION = """\
Analyse one or more recorded gfvsi bags (rosbag2, MCAP or sqlite3) and write report.md, summary.json and PNG figures.

Each run is split at the events of the scenario.yaml saved beside the bag (<run>/scenario.yaml next to <run>/bag);
without it the run is one segment. Per segment: tracking error i_ref - i_inv (RMS, peak), THD and TDD of i_inv
(IEC 61000-4-7 12-cycle windows, harmonics 2..50) with the IEEE 519 individual-harmonic limits, P and Q per cycle
against the set-points, settling (5 %, 2 %) and overshoot after the event, trips and growing oscillations.
With two or more bags an overlay figure compares them (e.g. H-infinity against PR).
"""

EPILOG = """\
examples:
  analyze_bag runs/case3_hinf/bag
  analyze_bag runs/case3_hinf runs/case3_pr --out report_case3

exit status: 0 report written, 1 a bag or scenario could not be analysed, 2 usage error (or an output directory
that holds files: pass --force to overwrite the report's files).
"""


def _positive(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a whole number of processes, got {text!r}") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"needs at least 1 process, got {value}")
    return value


def build_parser() -> argparse.ArgumentParser:
    """Build the command-line parser of ``analyze_bag``."""
    parser = argparse.ArgumentParser(
        prog="analyze_bag", description=DESCRIPTION, epilog=EPILOG, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("bags", nargs="+", type=Path, metavar="BAG",
                        help="bag directory (or a run directory holding bag/ and scenario.yaml)")
    parser.add_argument("--out", default=None, metavar="DIR",
                        help="output directory (default: <run>/analysis for one bag, ./analysis for several)")
    parser.add_argument("--config", type=Path, default=None, metavar="YAML",
                        help="analysis settings (default: the shipped gfvsi_tools/analysis/config/analysis.yaml)")
    parser.add_argument("--system", type=Path, default=None, metavar="FILE",
                        help="the inverter's system file for the ratings (default: the run's own system.yaml, which "
                             "run_scenario writes; else the shipped one, with a note in the report)")
    parser.add_argument("--limit", action="store_true",
                        help="also compute each segment's physical tracking limit (the least error any controller "
                             "could reach with the +-V_dc bridge; a sparse QP, ~0.1 s per segment)")
    parser.add_argument("--warmup", action="store_true", help="draw the warm-up (t < 0) in the figures too")
    parser.add_argument("--jobs", type=_positive, default=os.cpu_count() or 1, metavar="N",
                        help="processes drawing the figures side by side (default: one per core, here %(default)s)")
    parser.add_argument("--quiet", action="store_true", help="print only the summary table")
    parser.add_argument("--force", action="store_true",
                        help="write into the output directory although it holds files (e.g. an earlier report)")
    return parser


def default_out_dir(bags: Sequence[Path]) -> Path:
    """``<run>/analysis`` beside a single bag, ``./analysis`` for several."""
    from gfvsi_tools.analysis.bag_reader import resolve_bag_path

    if len(bags) == 1:
        return resolve_bag_path(bags[0]).parent / "analysis"
    return Path("analysis")


def main(argv: Sequence[str] | None = None) -> int:
    """Run the CLI; returns the exit status."""
    parser = build_parser()
    args = parser.parse_args(argv)
    # The analysis loads only now, so that --help and usage errors answer at once.
    from gfvsi_bringup.scenario import ScenarioError
    from gfvsi_common.outdir import OutputDirError, claim_output_dir
    from gfvsi_tools.analysis.bag_reader import BagFormatError
    from gfvsi_tools.analysis.config import ConfigError, load_analysis_config
    from gfvsi_tools.analysis.pipeline import analyse_bag
    from gfvsi_tools.analysis.report import build_report
    from inverter_plant import ParameterError, load_parameters

    missing = [str(b) for b in args.bags if not b.exists()]
    if missing:
        parser.error(f"no such bag: {', '.join(missing)}")

    def say(msg: str) -> None:
        if not args.quiet:
            print(msg, file=sys.stderr, flush=True)

    try:
        out = args.out if args.out is not None else default_out_dir(args.bags)
        claim = claim_output_dir(out, "analyze_bag", force=args.force)
    except OutputDirError as err:
        print(f"analyze_bag: error: {err}", file=sys.stderr)
        return 2
    except BagFormatError as err:
        print(f"analyze_bag: error: {err}", file=sys.stderr)
        return 1
    try:
        with claim:
            config = load_analysis_config(args.config)
            params = load_parameters(args.system) if args.system is not None else None
            analyses = []
            for i, bag in enumerate(args.bags, start=1):
                say(f"[{i}/{len(args.bags)}] reading and analysing {bag}")
                analyses.append(analyse_bag(bag, params=params, config=config, limit=args.limit))
            files = build_report(analyses, claim.path, progress=lambda m: say(f"  {m}"), warmup=args.warmup,
                                 jobs=args.jobs)
    except (BagFormatError, ScenarioError, ConfigError, ParameterError) as err:
        print(f"analyze_bag: error: {err}", file=sys.stderr)
        return 1
    print(files.console)
    say(f"wrote {files.report_md}, {files.summary_json} and {len(files.figures)} figure(s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
