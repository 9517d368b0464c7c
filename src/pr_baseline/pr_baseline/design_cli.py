"""``pr_design``: design the PR baseline for the paper's spec (or a preset's recipe), or check a gains file."""

from __future__ import annotations

import argparse
import dataclasses
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import TextIO

import yaml

from gfvsi_common.design_box import DesignBox
from inverter_plant import ParameterError, load_parameters
from inverter_plant.identity import PlantMismatch, plant_stamp

from .design import PAPER_RECIPES, Option, Spec, design, paper_recipe
from .gains import GainsError, load_gains
from .loop import analyse


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="pr_design",
        description=(
            "Design the PR current controller (resonators at 1, 3, 5, 7 w0, PCC feed-forward, optional "
            "capacitor-current active damping) for a crossover, phase and gain margin, with the exact ZOH plant and "
            "one sample of computation delay, and report margins, stability and closed-loop damping at several grid "
            "inductances. With --check, analyse a gains file instead (exit 1 if it is unstable at the stiff grid). "
            "--recipe makes the file of each shipped PR preset for a system."
        ),
    )
    parser.add_argument("--recipe", choices=("pr", *PAPER_RECIPES), default="pr",
                        help="pr: the design for --crossover, --pm, --gm, --resonators (the pr preset's gains); "
                             "pr_paper, pr_paper_il: the paper's recipes of those presets (their own spec) [pr]")
    parser.add_argument("--system", "--params", dest="system", metavar="FILE",
                        help="system file of the inverter (default: inverter_plant's shipped config/system.yaml); "
                             "the gains written are stamped with it")
    parser.add_argument("--crossover", type=float, default=None,
                        help="target bandwidth (crossover) in Hz [3/40 of the system's f_sw]")
    parser.add_argument("--pm", type=float, default=None, help="required phase margin in deg [45]")
    parser.add_argument("--gm", type=float, default=None, help="requested gain margin in dB [40]")
    parser.add_argument("--l-th", type=float, nargs="+", default=None, metavar="MH",
                        help="grid inductances to report and to be stable at, in mH [5 evenly over the system's "
                             "l_th_range_h]")
    parser.add_argument("--resonators", choices=("margins", "budget"), default=None,
                        help="resonator sizing: 'margins' scales the phase-budget rule's gains by the largest factor "
                             "that still meets the PM and GM floor at the stiff grid and stability at every --l-th; "
                             "'budget' keeps the rule's gains (5 deg at the crossover) [margins]")
    parser.add_argument("--check", metavar="GAINS_YAML", nargs="?", const="", default=None,
                        help="analyse this PR gains file (the shipped config/pr.yaml if no path is given)")
    parser.add_argument("--yaml", action="store_true",
                        help="print the recommended gains as YAML on stdout (the report then goes to stderr)")
    parser.add_argument("--out", type=Path, metavar="GAINS_YAML",
                        help="write the recommended gains to this file (a gains file for the PR node's gains_file, "
                             "stamped with the system); refused, and nothing written, if they are unstable")
    return parser


def _print_option(option: Option, out: TextIO) -> None:
    g = option.gains
    print(f"{option.name}: f_x = {option.crossover_target_hz:.1f} Hz, kp = {g.kp:.4g} Ohm, "
          f"k_r = {[round(g.resonant_gains[h], 4) for h in sorted(g.resonant_gains)]} Ohm, "
          f"k_ad = {g.active_damping:g} Ohm, resonators x {option.resonator_scale:.4g} the phase-budget rule, "
          f"peak |S_i| {option.si_peak:.3f}", file=out)
    for report in option.reports:
        print("    " + report.summary(), file=out)


def main(argv: Sequence[str] | None = None) -> int:
    """Run ``pr_design`` (design, or check a gains file); return 0, 1 if none is stable, 2 for bad input.

    1 also when the checked file is unstable at the stiff grid.
    """
    args = _parser().parse_args(argv)
    if args.recipe != "pr" and any(given is not None for given in (args.crossover, args.pm, args.gm,
                                                                    args.resonators)):
        _parser().error(f"--recipe {args.recipe} has its own spec; --crossover, --pm, --gm and --resonators are "
                        "for --recipe pr")
    if (args.crossover is not None and args.crossover <= 0) or (args.pm is not None and args.pm <= 0) or any(
            value < 0 for value in args.l_th or ()):
        _parser().error("--crossover and --pm must be > 0 and --l-th values >= 0")
    try:
        params = load_parameters(args.system)
    except ParameterError as error:
        print(f"pr_design: {error}", file=sys.stderr)
        return 2
    l_th_values = None if args.l_th is None else tuple(value * 1e-3 for value in args.l_th)
    if args.recipe == "pr":
        spec = Spec(crossover_hz=args.crossover, pm_deg=45.0 if args.pm is None else args.pm,
                    gm_db=40.0 if args.gm is None else args.gm, l_th_values=l_th_values,
                    resonator_sizing=args.resonators or "margins").for_plant(params)
    else:
        spec = dataclasses.replace(PAPER_RECIPES[args.recipe], l_th_values=l_th_values).for_plant(params)
    l_th = spec.l_th_values
    if args.check is not None:
        try:
            gains = load_gains(args.check or None, plant=params)
        except (GainsError, PlantMismatch) as error:
            print(f"pr_design: {error}", file=sys.stderr)
            return 2
        reports = [analyse(params, gains, value) for value in (0.0, *[v for v in l_th if v != 0.0])]
        for report in reports:
            print(report.summary())
        return 0 if reports[0].stable else 1
    log = sys.stderr if args.yaml else sys.stdout  # --yaml: stdout is the YAML alone
    progress = lambda message: print(message, file=sys.stderr, flush=True)  # noqa: E731
    if args.recipe == "pr":
        result = design(params, spec, progress=progress)
        options, recommended, notes = result.options, result.recommended, result.notes
    else:
        recommended = paper_recipe(params, spec, progress)
        options = () if recommended is None else (recommended,)
        notes = () if recommended is None else (f"{args.recipe}'s recipe",)
    for option in options:
        _print_option(option, log)
    print(f"recommended: {'none' if recommended is None else recommended.name}", file=log)
    for note in notes:
        print(f"note: {note}", file=log)
    if recommended is None:
        print("pr_design: no option is stable at every grid inductance checked; nothing recommended"
              + ("" if args.out is None else f", {args.out} not written")
              + (" (change --crossover or --pm)" if args.recipe == "pr" else ""), file=sys.stderr)
        return 1
    # R_Th is analysed at 0 only, the least damped end: resistance in series with L_Th only adds damping.
    box = DesignBox(l_th=(0.0, max((0.0, *l_th))), r_th=params.r_th_range)  # the stiff grid is always analysed
    text = yaml.safe_dump(recommended.gains.with_changes(design_box=box, plant=plant_stamp(params)).as_dict(),
                          sort_keys=False)
    if args.yaml:
        print(text, end="")
    if args.out is not None:
        args.out.parent.mkdir(parents=True, exist_ok=True)
        args.out.write_text(f"# PR gains by pr_design --recipe {args.recipe} ({recommended.name}); check: pr_design "
                            "--check FILE\n" + text)
        print(f"wrote {args.out}", file=log)
    return 0


if __name__ == "__main__":
    sys.exit(main())
