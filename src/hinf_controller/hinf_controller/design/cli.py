"""``hinf_design``: synthesise, reduce, discretise, verify and export the H-infinity current controller."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

from gfvsi_common.config import ParameterError
from gfvsi_common.outdir import OutputDirError, claim_output_dir

from .config import DEFAULT_CONFIG, load_design_config
from .synthesis import SynthesisError
from .timelimit import TimeLimitExceeded


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="hinf_design",
        description=(
            "Design the paper's robust H-infinity current controller for the LCL filter and grid box of the plant "
            "YAML: uncertainty LFT, weights W_S/W_CS/W_d, hinfsyn with D-scales and the digital delay, balanced "
            "truncation, Tustin discretisation, verification with the one-sample delay and the bridge ZOH over the "
            "whole grid-impedance box, and export. Writes <out>/hinf_design.yaml (for the controller node), "
            "<out>/hinf_controller.{h,c} (float32; -DHINF_CONTROLLER_DOUBLE for float64), <out>/report.json and "
            "PNG figures. Exit code 1 when a verification check fails (the reasons are printed), 2 for bad "
            "arguments or an invalid YAML."
        ),
    )
    parser.add_argument("--config", type=Path, default=DEFAULT_CONFIG,
                        help=f"weights file: the design's weights and limits (default: {DEFAULT_CONFIG})")
    parser.add_argument("--system", type=Path, default=None, metavar="FILE",
                        help="the inverter's system file, in place of the weights file's 'plant' (default: that, "
                             "else the shipped one); the design is stamped with it and refused on any other")
    parser.add_argument("--out", required=True, help="output directory (new or empty; created if missing)")
    parser.add_argument("--force", action="store_true", help="write into --out although it holds files")
    parser.add_argument("--no-figures", action="store_true", help="skip the PNG figures")
    return parser


def _mh(l_th: float | None) -> str:
    return "never (search limit)" if l_th is None else f"L_Th = {l_th * 1e3:.3f} mH"


def _table(report: dict[str, Any]) -> str:
    rows = [
        ("gamma (D-scaled, reduced)", f"{report['gamma']:.4f}"),
        ("gamma (unscaled)", f"{report['gamma_unscaled']:.4f}"),
        ("order full -> reduced", f"{report['order_full']} -> {report['order']}"),
        ("robust stable (grid + edges)", str(report["robust_stable"])),
        ("max pole radius on the box", f"{report['max_pole_radius']:.6f}"),
        ("peak |S_i| on the box", f"{report['si_peak']:.3f} (w_cs.gain {report['w_cs_gain']:.4g})"),
        ("mixed-mu upper bound", f"{report['mu_upper_bound']:.4f}"),
        ("|G(j w0)|, angle", f"{report['g_w0_mag']:.4f}, {report['g_w0_deg']:.3f} deg"),
        ("|Y(j h w0)| h=1,3,5,7", ", ".join(f"{v:.4f}" for v in report["y_mag"].values())),
        *((f"R_Th = {r_th} Ohm: unstable / |S_i| > 2 from",
           f"{_mh(m['l_th_unstable_h'])} / {_mh(m['l_th_si_above_2_h'])}") for r_th, m in report["margins"].items()),
        ("MACs per sample", f"{report['macs_per_sample']} ({100 * report['cpu_share_ts_200MHz']:.2f} % of Ts)"),
        ("total time", f"{report['seconds']['total']:.1f} s"),
    ]
    width = max(len(name) for name, _ in rows)
    return "\n".join(f"  {name:<{width}}  {value}" for name, value in rows)


def main(argv: list[str] | None = None) -> int:
    """Entry point; returns the exit code (0 all checks passed, 1 a check failed, 2 usage/config error)."""
    args = _parser().parse_args(argv)
    try:
        config = load_design_config(args.config, system=args.system)
    except ParameterError as error:  # the weights file, or the system file it is for
        print(f"hinf_design: {error}", file=sys.stderr)
        return 2
    from .pipeline import run_design

    try:
        claim = claim_output_dir(args.out, "hinf_design", force=args.force)
    except OutputDirError as error:
        print(f"hinf_design: {error}", file=sys.stderr)
        return 2
    try:
        with claim:
            run = run_design(config, claim.path, figures=not args.no_figures,
                             progress=lambda message: print(message, file=sys.stderr, flush=True))
    except (SynthesisError, TimeLimitExceeded) as error:
        print(f"hinf_design: synthesis failed: {error}", file=sys.stderr)
        return 1
    except ParameterError as error:  # the plant file the weights name
        print(f"hinf_design: {error}", file=sys.stderr)
        return 2
    print(_table(run.report))
    print(f"  written to {claim.path}")
    if run.failures:
        print("hinf_design: verification FAILED:\n  " + "\n  ".join(run.failures), file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
