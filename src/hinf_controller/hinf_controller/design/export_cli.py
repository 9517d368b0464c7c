"""``hinf_export_c``: export a design file's controller to C and print its footprint on a DSP."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from gfvsi_common import registry
from gfvsi_common.outdir import OutputDirError, claim_output_dir
from inverter_plant import load_parameters

from ..design_file import DesignFileError, load_design
from .export_c import ExportError, Footprint, footprint, write_c

__all__ = ["main"]


def exportable() -> list[str]:
    """Return the registered presets that run as a C export (their node takes ``backend`` c: the H-infinity ones)."""
    return [row.name for row in registry.rows()
            if any(option.name == "backend" and "c" in option.choices for option in row.options)]


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="hinf_export_c",
        description=(
            "Write <out>/<name>.h and <out>/<name>.c: the C port of the runtime controller "
            "(hinf_controller.runtime.StateSpaceController) of a design file, step for step: every input, the "
            "output clamp and anti-windup, and for a design with a schedule (the default 'hinf') both realisations, "
            "the switching rule and the L_Th estimator. float by default, double when compiled with "
            "-D<NAME>_DOUBLE; the saturation (V) is passed to <name>_init, as the node passes V_dc. Prints the "
            "multiply-adds of the worst step and the bytes of tables and state, with the time on a DSP doing one "
            "MAC per cycle. Exit code 2 for bad arguments, an unreadable design or one the export cannot "
            "reproduce exactly (the reason is printed)."
        ),
    )
    source = parser.add_mutually_exclusive_group()
    source.add_argument("--preset", choices=exportable(), default="hinf",
                        help="a registered preset's shipped design (default: hinf, the robust default)")
    source.add_argument("--design", type=Path, help="a design file written by hinf_design or hinf_tune")
    parser.add_argument("--out", required=True, help="output directory (new or empty; created if missing)")
    parser.add_argument("--name", default="hinf_controller",
                        help="C identifier prefix and file name (default: hinf_controller)")
    parser.add_argument("--clock-mhz", type=float, default=200.0,
                        help="DSP clock for the time estimate, MHz (default: 200, a C2000 F28379D CPU)")
    parser.add_argument("--force", action="store_true", help="write into --out although it holds files")
    return parser


def _report(cost32: Footprint, cost64: Footprint, ts: float) -> str:
    def kib(n: int) -> str:
        return f"{n / 1024:.1f} KiB"

    return "\n".join([
        f"  multiply-adds per step     {cost32.macs_per_sample} worst, {cost32.macs_mean:.1f} mean "
        f"(+ {cost32.copies_per_sample} copies)",
        f"  tables + state, float32    {kib(cost32.table_bytes)} + {kib(cost32.state_bytes)} "
        f"= {kib(cost32.memory_bytes)} with the step's scratch",
        f"  tables + state, float64    {kib(cost64.table_bytes)} + {kib(cost64.state_bytes)} "
        f"= {kib(cost64.memory_bytes)}",
        f"  at {cost32.clock_hz / 1e6:g} MHz, 1 MAC/cycle    {cost32.step_time_s * 1e6:.2f} us worst step, "
        f"{100 * cost32.cpu_share:.1f} % of Ts = {ts * 1e6:g} us (MACs only: loads, branches and the "
        "estimator's square roots and divisions come on top)",
    ])


def main(argv: list[str] | None = None) -> int:
    """Entry point; returns the exit code (0 written, 2 usage, design or export error)."""
    args = _parser().parse_args(argv)
    if not args.name.isidentifier():
        print(f"hinf_export_c: --name {args.name!r} is not a C identifier", file=sys.stderr)
        return 2
    path = args.design if args.design is not None else registry.preset(args.preset).shipped_file(load_parameters())
    try:
        design = load_design(path)
        clock_hz = args.clock_mhz * 1e6
        cost32, cost64 = footprint(design, 4, clock_hz), footprint(design, 8, clock_hz)
        claim = claim_output_dir(args.out, "hinf_export_c", force=args.force)
        with claim:
            header, source = write_c(design, claim.path, args.name)
    except (DesignFileError, ExportError, OutputDirError) as error:
        print(f"hinf_export_c: {error}", file=sys.stderr)
        return 2
    print(f"{path}: {design.order} states, inputs {', '.join(design.inputs)}"
          + (", with its schedule and L_Th estimator" if design.schedule is not None else ""))
    print(_report(cost32, cost64, design.ts))
    print(f"  written {header} and {source}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
