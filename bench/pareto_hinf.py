"""The H-infinity issue's Pareto trade-off: what each |S_i| bound of the default design's tuning costs in the scenarios.

For every ``--si-bounds`` value: ``hinf_controller.design.observer_design.tune`` from the shipped start gains with
that bound (the tuning file's box, performance points and harmonics; ``--evaluations`` and ``--restarts`` per bound),
then the design's loop figures (peak |S_i| and pole radius over the box, full frequency grid) and, on the in-process
loop (``gfvsi_tools.in_process.simulate_scenario``, the nodes' own code), every segment's RMS tracking error, tail (last
two cycles), TDD, IEEE 519 individual-limit verdict and trip flag on CASE-1, CASE-3, case4 and case5, beside ``pr``
on the same scenarios, and the damping ratio of the least damped non-resonator closed-loop mode over the box
(``box_damping``: the LCL resonance that rings after a load step). ``--zeta-floor`` adds that floor to the tuning.
The shipped design file itself is the first row (``shipped``: with its feed-forward schedule, as the node runs it),
then its start gains as one design with the single-tap feed-forward (``unscheduled``). ``--gains FILE.json`` (a
``{"gains": {...}}`` of ObserverGains fields) adds a row without tuning; ``--shaped-ff W ...`` a row per weak-grid
weight ``W`` of the start gains with their feed-forward shaped (``hinf_controller.design.feedforward.shaped_taps``),
unscheduled.

    .venv/bin/python bench/pareto_hinf.py --out /tmp/pareto                   # 1.6 1.7 1.8 2.0, ~4 min per bound
    .venv/bin/python bench/pareto_hinf.py --out /tmp/pareto --si-bounds 1.8 --evaluations 600 --restarts 1

Writes ``DIR/<row>.json`` (gains, figures, segments) and prints the table. One process, one core: set
``OPENBLAS_NUM_THREADS=1``.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from collections.abc import Sequence
from dataclasses import asdict, replace
from pathlib import Path

import numpy as np

import gfvsi_tools.in_process as in_process
from gfvsi_bringup.scenario import shipped_scenario
from gfvsi_bringup.scenario_file import load_scenario_file
from gfvsi_tools.analysis.pipeline import analyse_run
from gfvsi_tools.presets import build_controller
from hinf_controller.design.feedforward import shaped_taps
from hinf_controller.design.observer_design import (
    ObserverGains,
    box_damping,
    box_si_peak,
    build_design,
    design_figures,
    tune,
)
from hinf_controller.design.tune_cli import load_tuning
from hinf_controller.design_file import Design, default_design_path, load_design
from hinf_controller.runtime import StateSpaceController
from inverter_plant import SystemParameters, load_parameters

CASES = ("case1", "case3", "case4_weak_grid", "case5_distorted_grid")
#: the box's grid for the loop figures: 0.25 mH apart and log-spaced from 10 uH (where |S_i| moves fastest), H; Ohm
BOX_L_TH = sorted(set(np.linspace(0.0, 5.0e-3, 21)) | set(np.logspace(-5.0, np.log10(5.0e-3), 19)))
BOX_R_TH = (0.0, 0.025, 0.05)
TAIL_CYCLES = 2.0  # the tail: the last two cycles of f0


def segments(params: SystemParameters, case: str, preset: str, design: Design | None = None) -> list[dict]:
    """Per segment after the warm-up: RMS error %, tail %, TDD %, saturation %, tripped (``design`` replaces hinf)."""
    def chosen(name: str, p: SystemParameters, system: Path | None = None) -> object:
        return (StateSpaceController(design) if design is not None and name == "hinf"
                else build_controller(name, p, system))

    saved = in_process.build_controller
    in_process.build_controller = chosen
    try:
        scenario = load_scenario_file(shipped_scenario(f"{case}.yaml"), preset)
        run = in_process.simulate_scenario(scenario, params=params).data
    finally:
        in_process.build_controller = saved
    rows = []
    for segment in analyse_run(run, scenario, params=params).segments:
        if segment.plan.warmup:
            continue
        tail = (run.t >= segment.t_end - TAIL_CYCLES / params.f0 - 1e-9) & (run.t < segment.t_end - 1e-9)
        error = run.i_ref[tail] - run.i_inv[tail]
        rows.append({"t": round(segment.t_start, 4), "rms": segment.tracking_rms_pct,
                     "tail": 100.0 * float(np.sqrt(np.mean(error**2))) / params.i_rated_rms,
                     "tdd": None if segment.harmonics is None else segment.harmonics.tdd_pct,
                     "limits_pass": None if segment.harmonics is None else bool(segment.harmonics.limits_pass),
                     "saturated": segment.v_inv_saturated_pct, "tripped": bool(segment.tripped)})
    return rows


def measure(params: SystemParameters, gains: ObserverGains | Design | None) -> dict:
    """Loop figures and scenario segments of ``gains`` or of a design (None: preset ``pr``)."""
    if gains is None:
        return {case: segments(params, case, "pr") for case in CASES}
    tuning = load_tuning()
    if isinstance(gains, Design):
        design, gains = gains, ObserverGains(**gains.provenance["gains"])
    else:
        design = build_design(params, gains)
    figures = design_figures(params, design, tuning.l_th_box, tuning.r_th_box, tuning.l_th_perf,
                             tuning.harmonics_pu)
    fine = box_si_peak(params, design, BOX_L_TH, BOX_R_TH)
    damping = box_damping(params, design, BOX_L_TH, BOX_R_TH)
    return {"gains": asdict(gains), "order": design.order, "figures": figures, "si_peak_box": fine[0],
            "zeta_min_box": damping[0], "zeta_min_hz": damping[1]} | {
        case: segments(params, case, "hinf", design) for case in CASES}


def _row(name: str, result: dict, pr: dict) -> str:
    def joined(case: str, key: str = "rms") -> str:
        return " / ".join(f"{row[key]:.2f}" for row in result[case])

    ratio = max(h["rms"] / p["rms"] for h, p in zip(result["case1"], pr["case1"], strict=True) if p["rms"] > 0)
    case3_wins = all(h["rms"] <= p["rms"] for h, p in zip(result["case3"], pr["case3"], strict=True))
    tails = max(row["tail"] for case in ("case3", "case4_weak_grid") for row in result[case])
    trips = any(row["tripped"] for case in CASES for row in result[case])
    zeta = f"{result['zeta_min_box']:.3f} ({result['zeta_min_hz']:.0f} Hz)" if "zeta_min_box" in result else "-"
    return (f"| {name} | {result['si_peak_box']:.3f} | {zeta} | {result['order']} | "
            f"{joined('case4_weak_grid')} | {joined('case1')} (x{ratio:.2f}) | "
            f"{joined('case3')} ({'<= pr' if case3_wins else 'loses'}) | {tails:.3f} | "
            f"{joined('case5_distorted_grid', 'tdd')} | {_verdicts(result, 'case5_distorted_grid')} | "
            f"{_verdicts(result, 'case4_weak_grid')} | {'yes' if trips else 'no'} |")


def _verdicts(result: dict, case: str) -> str:
    """IEEE 519 individual limits per segment: pass, FAIL, or - (no harmonic window)."""
    return " / ".join("-" if row["limits_pass"] is None else "pass" if row["limits_pass"] else "FAIL"
                      for row in result[case])


def main(argv: Sequence[str] | None = None) -> int:
    """Tune each bound, measure, write DIR/<row>.json and print the table."""
    parser = argparse.ArgumentParser(prog="pareto_hinf", description=__doc__.split("\n\n")[0])
    parser.add_argument("--out", required=True, type=Path)
    parser.add_argument("--si-bounds", type=float, nargs="*", default=[1.6, 1.7, 1.8, 2.0])
    parser.add_argument("--evaluations", type=int, default=1200)
    parser.add_argument("--restarts", type=int, default=2)
    parser.add_argument("--gains", type=Path, nargs="*", default=[])
    parser.add_argument("--shaped-ff", type=float, nargs="*", default=[], metavar="WEAK_WEIGHT",
                        help="rows of the shipped gains with shaped_taps(weak_weight=W) feed-forward taps")
    parser.add_argument("--zeta-floor", type=float, default=None,
                        help="damping floor of the tuning (default: the tuning file's zeta_floor)")
    args = parser.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)
    params, tuning = load_parameters(), load_tuning()
    pr = measure(params, None)
    rows = {"shipped": measure(params, load_design(default_design_path("hinf"))),
            "unscheduled": measure(params, tuning.start_gains)}
    for path in args.gains:
        rows[path.stem] = measure(params, ObserverGains(**json.loads(path.read_text())["gains"]))
    for weight in args.shaped_ff:
        shipped = replace(tuning.start_gains, ff_taps=())
        rows[f"shaped_ff {weight:g}"] = measure(params, replace(
            shipped, ff_taps=shaped_taps(params, shipped, tuning.ff_shaping.grid(params, tuning), weak_weight=weight)))
    for bound in args.si_bounds:
        started = time.perf_counter()
        gains, _ = tune(params, tuning.start_gains, si_bound=bound, l_th_box=tuning.l_th_box,
                        r_th_box=tuning.r_th_box, l_th_perf=tuning.l_th_perf, harmonics_pu=tuning.harmonics_pu,
                        restarts=args.restarts, evaluations=args.evaluations, seed=tuning.seed,
                        sag_weight=tuning.sag_weight,
                        zeta_floor=tuning.zeta_floor if args.zeta_floor is None else args.zeta_floor,
                        si_weight=tuning.si_weight,
                        progress=lambda _: None)
        rows[f"si_bound {bound:g}"] = measure(params, gains) | {"tuning_s": time.perf_counter() - started}
        print(f"pareto_hinf: si_bound {bound:g} tuned in {time.perf_counter() - started:.0f} s", file=sys.stderr)
    (args.out / "pr.json").write_text(json.dumps(pr, indent=1))
    for name, result in rows.items():
        (args.out / f"{name.replace(' ', '_')}.json").write_text(json.dumps(result, indent=1))
    print("| row | peak \\|S_i\\| (box) | min zeta (box) | order | case4 RMS % per segment | CASE-1 (max hinf/pr) | "
          "CASE-3 | max tail case3/case4 % | case5 TDD % | case5 IEEE 519 | case4 IEEE 519 | trip |")
    print("| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |")
    def listed(case: str, key: str = "rms") -> str:
        return " / ".join(f"{row[key]:.2f}" for row in pr[case])

    print(f"| pr | - | - | - | {listed('case4_weak_grid')} | {listed('case1')} | {listed('case3')} | - | "
          f"{listed('case5_distorted_grid', 'tdd')} | {_verdicts(pr, 'case5_distorted_grid')} | "
          f"{_verdicts(pr, 'case4_weak_grid')} | - |")
    for name, result in rows.items():
        print(_row(name, result, pr))
    return 0


if __name__ == "__main__":
    sys.exit(main())
