"""``loop_margins``: what every controller preset's loop margins do as the grid weakens.

For each preset with an LTI form (:mod:`gfvsi_tools.presets`; one without, e.g. an MPC, is named as skipped),
:func:`inverter_plant.margin_sweep.margin_sweep` over L_Th from 0 to
10 mH (log-spaced) at both ends of the system file's R_Th range: sampled-data stability of the discrete controller
with the one-sample delay and the ZOH, peak input sensitivity |S_i| (1 / modulus margin), gain and phase margin, the
damping of the slowest loop mode, and the L_Th where |S_i| first exceeds 2 and where stability is lost. Writes
``margins.json`` and ``margins.png`` (margins against SCR, every preset on one plot).
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from gfvsi_common.config import ParameterError
from gfvsi_common.outdir import OutputDirError, claim_output_dir
from inverter_plant import SystemParameters, load_parameters
from inverter_plant.margin_sweep import SI_LIMIT, l_th_axis, margin_sweep, scr

from .presets import PRESETS, controller_system, has_lti

__all__ = ["MAX_POINTS", "main"]

#: the most L_Th grid points: 41 take ~20 s for every preset, so 1001 take ~8 min
MAX_POINTS = 1001

def _where(params: SystemParameters, l_th: float | None) -> str:
    if l_th is None:
        return "nowhere up to 10 mH"
    if l_th == 0.0:
        return "already at L_Th = 0"
    return f"from L_Th = {l_th * 1e3:.3f} mH (SCR {scr(params, l_th):.2f})"


def _figure(params: SystemParameters, results: dict[str, Any], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(2, 2, figsize=(12, 8), sharex=True)
    panels = (("si_peak", "peak |S_i| (1 / modulus margin)"), ("pm_deg", "phase margin (deg)"),
              ("gm_db", "gain margin (dB)"), ("slowest_damping", "slowest loop-mode damping"))
    for (key, label), axis in zip(panels, axes.flat, strict=True):
        for name, data in results.items():
            points = [p for p in data["points"] if p["r_th"] == params.r_th_range[0] and p["l_th"] > 0.0]
            x = [p["scr"] for p in points]
            y = [p[key] if p["stable"] and math.isfinite(p[key]) else np.nan for p in points]
            axis.semilogx(x, y, label=name)
        if key == "si_peak":
            axis.axhline(SI_LIMIT, color="k", linestyle=":", linewidth=1)
            axis.set_ylim(0.9, 6.0)
        axis.set_ylabel(label)
        axis.grid(True, which="both", alpha=0.3)
    axes[0, 0].invert_xaxis()  # shared: once for all panels
    for axis in axes[1]:
        axis.set_xlabel(f"short-circuit ratio SCR (weaker grid to the right), R_Th = {params.r_th_range[0]:g} Ohm")
    axes[0, 1].legend(loc="center left", bbox_to_anchor=(1.02, 0.5), title="preset (gaps: unstable)")
    fig.suptitle("Sampled-data loop margins against grid strength "
                 f"(L_Th 10 uH .. 10 mH, {params.s_rated / 1e3:g} kVA)")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main(argv: Sequence[str] | None = None) -> int:
    """Run ``loop_margins``: sweep L_Th per preset, write margins.json and .png; return 0, 2 if --out is unwritable."""
    parser = argparse.ArgumentParser(
        prog="loop_margins",
        description="Stability, peak input sensitivity |S_i|, gain/phase margins and slowest loop-mode damping of "
                    "every controller preset over L_Th from 0 to 10 mH (log-spaced, with the SCR) at both ends of "
                    "the system file's R_Th range; the L_Th where |S_i| first exceeds 2 and where stability is "
                    "lost. Writes margins.json and margins.png to --out.")
    parser.add_argument("--out", required=True, help="output directory (new or empty; created if missing)")
    parser.add_argument("--force", action="store_true", help="write into --out although it holds files")
    parser.add_argument("--presets", nargs="+", choices=PRESETS, default=list(PRESETS),
                        help="presets to analyse (default: all)")
    parser.add_argument("--system", type=Path, default=None, metavar="FILE",
                        help="the inverter's system file (default: the shipped Table I); each preset's file must be "
                             "made for it")
    parser.add_argument("--points", type=int, default=41, help=f"L_Th grid points, 3 to {MAX_POINTS} (default 41)")
    args = parser.parse_args(argv)
    if not 3 <= args.points <= MAX_POINTS:
        parser.error(f"--points must be from 3 to {MAX_POINTS} (41 take ~20 s), got {args.points}")
    try:
        claim = claim_output_dir(args.out, "loop_margins", force=args.force)
    except OutputDirError as error:
        print(f"loop_margins: {error}", file=sys.stderr)
        return 2
    with claim:
        return _sweep(args, claim.path)


def _sweep(args: argparse.Namespace, out: Path) -> int:
    params = load_parameters(args.system)
    l_th = l_th_axis(points=args.points)
    results = {}
    skipped = [name for name in args.presets if not has_lti(name)]
    if skipped:
        print(f"loop_margins: skipped (no LTI form): {', '.join(skipped)}")
    for name in (name for name in args.presets if name not in skipped):
        print(f"loop_margins: {name} ...", flush=True)
        try:
            controller = controller_system(name, params, args.system)
        except ParameterError as error:  # no file of the preset for this inverter, or one made for another
            print(f"loop_margins: {error}", file=sys.stderr)
            return 2
        results[name] = margin_sweep(params, controller, l_th)
        for r_th, figures in results[name]["boundaries"].items():
            lost, fragile = figures["l_th_unstable_h"], figures["l_th_si_above_2_h"]
            print(f"  R_Th = {r_th} Ohm: unstable {_where(params, lost)}; "
                  f"|S_i| > {SI_LIMIT:g} {_where(params, fragile)}; max |S_i| {figures['si_peak_max']:.2f}")
    try:
        (out / "margins.json").write_text(json.dumps(results, indent=1, allow_nan=True))
        _figure(params, results, out / "margins.png")
    except OSError as error:
        print(f"loop_margins: cannot write to {out}: {error.strerror}", file=sys.stderr)
        return 2
    print(f"loop_margins: {out / 'margins.json'}, {out / 'margins.png'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
