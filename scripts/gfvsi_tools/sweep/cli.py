"""``sweep SPEC.yaml --out DIR``: a scenario over a grid and Monte-Carlo draws, per controller, on the in-process loop.

Writes into DIR: ``results.parquet`` and ``results.csv`` (one row per case and controller), ``summary.json`` (per
controller: stability boundary along each swept axis, worst cases, percentiles; the meaning of every column), and
the figures that fit the sweep (``heatmaps.png``, ``boundary_scr.png``, ``histograms.png``). ``cases.jsonl`` and
``sweep.json`` hold the runs as they finish: rerun the same command after an interruption and it continues. DIR is
the sweep's alone while it runs, and one SPEC's: a folder with another SPEC's runs, or with files but no sweep
state, is refused.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from gfvsi_common.outdir import OutputDir

__all__ = ["main", "write_results"]

EXIT_FAILED, EXIT_USAGE, EXIT_INTERRUPTED = 1, 2, 130


def write_results(sweep: Any, rows: list[dict[str, Any]], out: Path, *, figures: bool = True) -> list[Path]:
    """Write ``results.parquet``, ``results.csv``, ``summary.json`` and the figures; return the paths written."""
    import pandas as pd

    from .plots import write_figures
    from .summary import summarise

    frame = pd.DataFrame(rows)
    frame.to_parquet(out / "results.parquet", index=False)
    frame.to_csv(out / "results.csv", index=False)
    summary = summarise(sweep, frame)
    (out / "summary.json").write_text(json.dumps(summary, indent=1, allow_nan=False) + "\n", encoding="utf-8")
    written = [out / "results.parquet", out / "results.csv", out / "summary.json"]
    if figures:
        written += write_figures(sweep, frame, summary, out)
    return written


def _describe_entry(axis: str, entry: dict[str, Any]) -> str:
    if entry["first_unstable"] is None:
        return "stable over the axis"
    if entry["last_stable"] is None:
        return "unstable from the start"
    if entry["boundary"] is None:
        return f"a draw unstable between {entry['last_stable']:.6g} and {entry['first_unstable']:.6g}"
    return f"unstable from {entry['boundary']:.6g}" + (f" (SCR {entry['boundary_scr']:.2f})" if axis == "l_th" else "")


def _boundary_lines(summary: dict[str, Any]) -> list[str]:
    """One line per controller and axis: the boundary at each combination of the other axes (up to 6 listed)."""
    lines = []
    for controller, result in summary["results"].items():
        lines.append(f"  {controller}: stable in {100 * result['stable_fraction']:.1f} % of the runs, "
                     f"{result['tripped']} tripped")
        for axis, entries in result["boundaries"].items():
            found = [e for e in entries if e["boundary"] is not None]
            if len(entries) <= 6:
                parts = [_describe_entry(axis, e) + (" at " + ", ".join(f"{k} = {v:g}" for k, v in e["at"].items())
                                                     if e["at"] else "") for e in entries]
                lines.append(f"    along {axis}: " + "; ".join(parts))
            elif not found:
                lines.append(f"    along {axis}: stable over the axis at all {len(entries)} combinations of the rest")
            else:
                start = [e for e in found if e["last_stable"] is None]
                inside = [e["boundary"] for e in found if e["last_stable"] is not None]
                text = (f"    along {axis}: of {len(entries)} combinations of the rest, {len(start)} unstable from the "
                        "start")
                if inside:
                    text += f", {len(inside)} unstable from {min(inside):.6g} to {max(inside):.6g}"
                lines.append(text + f", {len(entries) - len(found)} stable over the axis")
    return lines


def main(argv: Sequence[str] | None = None) -> int:
    """Run ``sweep``; return 0, 1 if a run failed, 2 for a bad SPEC or DIR, 130 when interrupted."""
    parser = argparse.ArgumentParser(
        prog="sweep",
        description="Run a scenario on the in-process loop (the nodes' plant, PLL, reference and controller code) over "
                    "a grid and Monte-Carlo draws of the grid, the components and the PLL, with each controller preset "
                    "of the SPEC; write results.parquet/.csv (one row per case and controller), summary.json "
                    "(stability boundary along each axis, worst cases, percentiles) and figures to --out.",
        epilog="SPEC keys: scenario (a scenario YAML relative to the SPEC or the repository root, or a shipped name "
               "such as case3), controllers (presets), optional duration_s and bridge, grid (parameter: [values] or "
               "{start, stop, num}; full factorial) and/or monte_carlo {n, seed, draws: {parameter: {uniform: [lo, "
               "hi]} | {normal: [mean, std]} | {loguniform: [lo, hi]}}}. Parameters: l_th (H), r_th (Ohm), "
               "grid_frequency (Hz), grid_voltage_scale, l_f_scale, l_g_scale, c_f_scale, r_f_scale, r_g_scale, "
               "pll_k, pll_settling_time_s, pll_damping. Shipped SPECs: scripts/sweeps/*.yaml. "
               "Exit codes: 0 done, 1 a run failed, 2 bad SPEC or DIR, 130 interrupted (rerun to continue).")
    parser.add_argument("spec", type=Path, help="the sweep SPEC (YAML)")
    parser.add_argument("--out", required=True,
                        help="output directory, new or empty; an interrupted sweep continues from what is in it")
    parser.add_argument("--force", action="store_true",
                        help="start a sweep in --out although it holds files of no sweep (they are left as they are)")
    parser.add_argument("--workers", type=int, default=None,
                        help="local worker processes (default: the cores available; 1: in this process)")
    engine = parser.add_mutually_exclusive_group()
    engine.add_argument("--dask", metavar="ADDRESS", default=None,
                        help="run on the Dask scheduler at ADDRESS (tcp://host:8786); its workers need gfvsi_tools")
    engine.add_argument("--dask-local", metavar="N", type=int, default=None,
                        help="start a local Dask cluster of N worker processes and run on it")
    parser.add_argument("--no-figures", action="store_true", help="skip the figures")
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")
    args = parser.parse_args(argv)
    if args.workers is not None and args.workers < 1:
        parser.error("--workers must be at least 1")
    if args.dask_local is not None and args.dask_local < 1:
        parser.error("--dask-local must be at least 1")
    if args.workers is not None and (args.dask or args.dask_local):
        parser.error("--workers is for the local pool; with Dask the cluster's workers run the cases")
    # One BLAS thread per worker process (they inherit this): the workers are the parallelism.
    os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
    os.environ.setdefault("OMP_NUM_THREADS", "1")

    from .engine import SweepDirError, claim_sweep_dir
    from .spec import SpecError, load_sweep

    try:
        sweep = load_sweep(args.spec)
    except SpecError as error:
        print(f"sweep: {error}", file=sys.stderr)
        return EXIT_USAGE
    runs = len(sweep.cases) * len(sweep.controllers)
    print(f"sweep: {args.spec}: {len(sweep.cases)} cases x {len(sweep.controllers)} controllers = {runs} runs of "
          f"{sweep.scenario_path.name}", flush=True)
    for note in sweep.notes:
        print(f"sweep: note: {note}", flush=True)
    try:
        claim = claim_sweep_dir(args.out, force=args.force)
    except SweepDirError as error:
        print(f"sweep: {error}", file=sys.stderr)
        return EXIT_USAGE
    with claim:
        return _run(args, sweep, claim)


def _run(args: argparse.Namespace, sweep: Any, claim: OutputDir) -> int:
    """Run the sweep into the claimed folder and write its results there; return the exit status."""
    from .engine import SweepCaseError, SweepDirError, SweepInterrupted, run_sweep

    out = claim.path
    try:
        outcome = run_sweep(sweep, out, workers=args.workers, dask_address=args.dask, dask_local=args.dask_local,
                            progress=not args.no_progress, claim=claim)
    except SweepDirError as error:
        print(f"sweep: {error}", file=sys.stderr)
        return EXIT_USAGE
    except SweepCaseError as error:
        print(f"sweep: run failed: {error}; the runs before it are kept in {out}", file=sys.stderr)
        return EXIT_FAILED
    except SweepInterrupted as stop:
        print(f"sweep: interrupted, {stop.done} of {stop.total} runs saved in {out}; rerun the same command "
              "to continue", file=sys.stderr)
        return EXIT_INTERRUPTED
    rate = f", {outcome.computed / outcome.seconds:.2f} runs/s" if outcome.computed and outcome.seconds else ""
    print(f"sweep: {outcome.computed} runs computed, {outcome.reused} reused in {outcome.seconds:.1f} s{rate}",
          flush=True)
    try:
        written = write_results(sweep, outcome.rows, out, figures=not args.no_figures)
    except OSError as error:
        print(f"sweep: cannot write to {out}: {error.strerror}", file=sys.stderr)
        return EXIT_USAGE
    summary = json.loads((out / "summary.json").read_text(encoding="utf-8"))
    print("\n".join(_boundary_lines(summary)))
    print("sweep: wrote " + ", ".join(str(path) for path in written))
    return 0


if __name__ == "__main__":
    sys.exit(main())
