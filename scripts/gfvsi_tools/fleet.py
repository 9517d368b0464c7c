"""Several inverters of one scenario on a feeder, on the in-process loop: each unit its own PLL, reference, controller.

Each unit runs the nodes' own algorithms exactly as :func:`gfvsi_tools.in_process.simulate_scenario` runs one (the
same step order, the one-sample computation delay), on :class:`inverter_plant.network.NetworkPlant`. Every unit
takes the scenario's set-points and events of ``pll_refgen``; the plant's grid events (``l_th``, ``r_th``,
``grid_*``, ``harmonic_*``: :func:`inverter_plant.plant_node.apply_grid_parameter`) act on the feeder's head.
N identical units behind one impedance Z, driven alike, therefore each run as one unit on N Z (the fleet's common
mode), which ``test_fleet`` checks to 1e-9 A.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from gfvsi_bringup.scenario import Scenario
from gfvsi_bringup.scenario_file import event_step, total_steps
from gfvsi_common.controller import Sensed, apply_step
from gfvsi_interfaces.schema import PLANT_NODE as PLANT
from gfvsi_interfaces.schema import REFGEN_NODE as REFGEN
from inverter_plant import SystemParameters, load_parameters
from inverter_plant.network import FeederLine, NetworkPlant, Unit
from inverter_plant.plant_node import apply_grid_parameter
from pll_refgen.config import RefgenConfig, load_config
from pll_refgen.reference import ReferenceGenerator
from pll_refgen.sogi_pll import SogiPll

from .analysis.bag_reader import RunData
from .in_process import InProcessRun, event_plan
from .presets import build_controller

if TYPE_CHECKING:
    from gfvsi_bringup.feeder import Feeder

__all__ = ["connection_stages", "main", "simulate_fleet"]

def simulate_fleet(
    scenario: Scenario,
    presets: Sequence[str],
    *,
    lines: Sequence[FeederLine] = (),
    buses: Sequence[int] | None = None,
    params: SystemParameters | None = None,
    bridge: str = "averaged",
    duration: float | None = None,
    refgen: RefgenConfig | None = None,
    connect_at_s: Sequence[float | None] | None = None,
    units: Sequence[Unit] | None = None,
    l_th: float = 0.0,
    r_th: float = 0.0,
) -> list[InProcessRun]:
    """Run ``scenario`` with one unit per preset in ``presets`` on a feeder; return each unit's run.

    Parameters
    ----------
    scenario : Scenario
        A validated scenario with one controller (swaps are not run here); its plant events act on the head.
    presets : sequence of str
        Each unit's controller preset (a mixed fleet if they differ).
    lines : sequence of FeederLine
        The feeder beyond the Thevenin impedance (none: every unit at the source's terminals).
    buses : sequence of int, optional
        The bus of each unit (default: -1, the source's terminals).
    params : SystemParameters, optional
        Every unit's system (default: the scenario's, else the shipped one).
    bridge : {'averaged', 'switched'}
    duration : float, optional
        Simulated time after t = 0 in s (the scenario's if omitted).
    refgen : RefgenConfig, optional
        PLL tuning and reference limits (the shipped ``pll.yaml`` if omitted).
    connect_at_s : sequence of float or None, optional
        When each unit closes its breaker (scenario time, s, on a control step; None: connected from the start).
        Until then its PLL runs on its bus voltage, its controller does not run (its command is 0 V in the
        record) and it carries no current; it connects pre-charged, its bridge holding the bus voltage for the
        step before its controller's first command takes over.
    units : sequence of Unit, optional
        Each unit's system and bus, in place of ``params`` and ``buses`` (a fleet of different inverters).
    l_th, r_th : float
        The head's Thevenin inductance (H) and resistance (Ohm) before the scenario's own initial values.

    Returns
    -------
    list of InProcessRun
        Per unit, shape (n_steps,) signals; shorter, with ``trip_reason``, if a unit tripped (the network stops).
    """
    if len(scenario.controllers) > 1:
        raise ValueError("simulate_fleet runs one controller per unit: a scenario with controller swaps cannot run")
    params = params or load_parameters(scenario.system)
    n = len(presets)
    if units is None:
        units = [Unit(params, -1 if buses is None else buses[k]) for k in range(n)]
    elif len(units) != n:
        raise ValueError(f"{len(units)} units for {n} presets")
    connect_step = [None if t is None else event_step(t + scenario.warmup, params.ts)
                    for t in (connect_at_s or [None] * n)]
    network = NetworkPlant(units, lines, l_th, r_th, bridge_model=bridge,
                           connected=[step is None for step in connect_step])
    network.time_origin = scenario.warmup
    settings = refgen or load_config()
    plls = [SogiPll.from_settings(settings.pll, u.params.ts, u.params.f0, u.params.v_rms) for u in units]
    references = [ReferenceGenerator(u.params, settings.reference) for u in units]
    backends = [build_controller(preset, u.params) for preset, u in zip(presets, units, strict=True)]

    def apply(node: str, parameter: str, value: Any) -> None:
        if node == PLANT and apply_grid_parameter(network, parameter, value):
            return
        if node == REFGEN and parameter in ("p_ref", "q_ref"):
            for reference in references:
                p, q = reference.p_ref, reference.q_ref
                reference.set_power(float(value) if parameter == "p_ref" else p,
                                    float(value) if parameter == "q_ref" else q)
        elif node != PLANT and parameter == "active":
            pass  # the one controller of each unit is active
        else:
            raise ValueError(f"the fleet loop cannot apply {node}.{parameter} (the head takes the grid's "
                             "parameters: l_th, r_th, grid_*, harmonic_*)")

    for node, values in scenario.initial.items():
        for parameter, value in values.items():
            if node in (PLANT, REFGEN):
                apply(node, parameter, value)
    events = event_plan(scenario, params.ts)
    n_steps = total_steps(scenario, params.ts, duration)
    signals: list[dict[str, list[float]]] = [{key: [] for key in ("t", "i_inv", "v_pcc", "i_l", "i_ref", "v_inv")}
                                             for _ in range(n)]
    i_ref, held = [0.0] * n, [0.0] * n
    true_i: list[np.ndarray] = []
    trip_reason = ""
    for k in range(n_steps):
        for node, parameter, value in events.get(k, ()):
            apply(node, parameter, value)
        for j, step in enumerate(connect_step):
            if step == k:
                network.connect(j)
                held[j] = network.measure()[j].v_c  # the bridge holds the pre-charged capacitor for this step
        samples = network.measure()
        true_i.append(network.true_i_inv())
        commands = []
        for j, (sample, backend, record) in enumerate(zip(samples, backends, signals, strict=True)):
            on = network.connected[j]
            v = apply_step(backend, Sensed.of(sample, i_ref[j]), units[j].params.v_dc) if on else 0.0
            commands.append(v)
            for key, value in (("t", sample.t), ("i_inv", sample.i_inv), ("v_pcc", sample.v_pcc),
                               ("i_l", sample.i_l), ("i_ref", i_ref[j] if on else 0.0), ("v_inv", v)):
                record[key].append(value)
            theta, v_rms, freq = plls[j].step(sample.v_pcc)
            i_ref[j] = references[j].i_ref_next(theta, v_rms, freq)
        network.advance(held)
        held = commands
        if network.trip_reason:  # the network stops at a trip (it has no model of a blocked bridge)
            trip_reason = network.trip_reason
            break
    runs = []
    true = np.array(true_i).reshape(-1, n)
    for j, (preset, record, unit) in enumerate(zip(presets, signals, units, strict=True)):
        out = {key: np.array(values, dtype=float) for key, values in record.items()}
        steps = len(out["t"])
        data = RunData(bag=Path(scenario.path or "in-process"), storage="in-process", step=np.arange(steps),
                       t=out["t"], ts=unit.params.ts, i_inv=out["i_inv"], v_pcc=out["v_pcc"], i_ref=out["i_ref"],
                       v_inv=out["v_inv"], i_l=out["i_l"], tripped=np.zeros(steps, dtype=bool), controller=preset)
        runs.append(InProcessRun(data, [preset] * steps, trip_reason, true[:steps, j]))
    return runs


def connection_stages(feeder: Feeder) -> list[tuple[float, tuple[int, ...]]]:
    """Return ``(t_s, connected units)`` from the start (t = -inf as 0.0 here: the start) and at every connection."""
    times = sorted({t for t in feeder.connect_at_s if t is not None})
    stages = [(0.0, tuple(k for k, t in enumerate(feeder.connect_at_s) if t is None))]
    for t in times:
        stages.append((t, tuple(k for k, c in enumerate(feeder.connect_at_s) if c is None or c <= t)))
    return stages


def main(argv: Sequence[str] | None = None) -> int:
    """``fleet FEEDER SCENARIO --out DIR``: run a feeder in process, analyse every unit, the fleet's loop modes."""
    import argparse
    import json
    import sys

    parser = argparse.ArgumentParser(
        prog="fleet", description="Run a scenario on a feeder of several inverters (a feeder file, "
        "src/gfvsi_bringup/feeders/) on the in-process loop: each unit its own PLL, reference and controller, the "
        "scenario's set-points for every unit and its grid events at the head. Writes each unit's analysis "
        "(report.md, summary.json, figures, an overlay of the units) and margins.json: the fleet's sampled-data loop "
        "(every unit's delay and controller) at every stage of connection, its largest pole modulus (< 1 stable) "
        "and least damped mode with each unit's part in it.",
        epilog="example: fleet feeder_plugin case2_setpoints.yaml --out runs/plugin. Exit status: 0 done, 1 a unit "
        "tripped or a stage is unstable, 2 invalid input.")
    parser.add_argument("feeder", help="feeder file, or a shipped feeder's name (feeder_plugin, feeder_mixed)")
    parser.add_argument("scenario", help="scenario file, or a shipped scenario's name (its controller is ignored: "
                        "each unit has its own preset)")
    parser.add_argument("--out", required=True, type=Path, help="output folder (new or empty)")
    parser.add_argument("--bridge", choices=("averaged", "switched"), default="averaged")
    args = parser.parse_args(argv)

    from gfvsi_bringup.feeder import FeederError, load_feeder, shipped_feeder
    from gfvsi_bringup.scenario import Event, ScenarioError, resolve_scenario
    from gfvsi_bringup.scenario_file import load_scenario_file
    from gfvsi_common.outdir import OutputDirError, claim_output_dir
    from inverter_plant.network_loop import fleet_closed_loop, fleet_modes

    from .analysis.pipeline import analyse_run
    from .analysis.report import build_report
    from .presets import controller_system, has_lti

    feeder_path = Path(args.feeder)
    if not feeder_path.exists() and len(feeder_path.parts) == 1:
        feeder_path = shipped_feeder(args.feeder)
    try:
        feeder = load_feeder(feeder_path)
        first = feeder.presets[0]
        scenario = load_scenario_file(resolve_scenario(args.scenario), first, feeder.units[0].params)
        claim = claim_output_dir(args.out, "fleet")
    except (FeederError, ScenarioError, OutputDirError) as error:
        print(f"fleet: {error}", file=sys.stderr)
        return 2
    with claim:
        if set(scenario.initial.get(PLANT, {})) & {"l_th", "r_th"}:
            print("fleet: note: the scenario sets the grid impedance at the start; it replaces the feeder's source "
                  f"({feeder.l_th:g} H, {feeder.r_th:g} Ohm)")
        runs = simulate_fleet(scenario, feeder.presets, lines=feeder.lines, units=feeder.units, bridge=args.bridge,
                              connect_at_s=feeder.connect_at_s, l_th=feeder.l_th, r_th=feeder.r_th)
        analyses = []
        for k, (run, unit) in enumerate(zip(runs, feeder.units, strict=True)):
            own = scenario  # a unit that connects later: its connection starts a segment of its own
            if (t := feeder.connect_at_s[k]) is not None:
                closing = Event.model_validate({"t_s": t, "node": PLANT, "parameter": "breaker", "value": "closed"})
                own = dataclasses.replace(scenario, events=tuple(sorted((*scenario.events, closing),
                                                                        key=lambda e: e.t)))
            analyses.append(analyse_run(run.data, own, params=unit.params, label=f"unit{k}-{feeder.presets[k]}"))
        files = build_report(analyses, claim.path, jobs=1)
        without = sorted({preset for preset in feeder.presets if not has_lti(preset)})
        laws = [] if without else [controller_system(preset, unit.params)
                                   for preset, unit in zip(feeder.presets, feeder.units, strict=True)]
        if without:
            print(f"fleet: the network loop's modes are skipped: {', '.join(without)} have no LTI form")
        stages = []
        for t, on in ([] if without else connection_stages(feeder)):
            args_on = ([feeder.units[k] for k in on], [laws[k] for k in on], feeder.lines, feeder.l_th, feeder.r_th)
            radius = float(np.max(np.abs(np.linalg.eigvals(fleet_closed_loop(*args_on)[0]))))
            [worst] = fleet_modes(*args_on, count=1)
            stages.append({"t_s": t, "connected": list(on), "largest_pole_modulus": radius,
                           "stable": radius < 1.0, "least_damped_hz": worst.frequency_hz,
                           "least_damped_damping": worst.damping,
                           "participation": dict(zip(map(str, on), worst.participation, strict=True))})
        (claim.path / "margins.json").write_text(json.dumps({"feeder": str(feeder.path), "stages": stages},
                                                             indent=1) + "\n")
        print(files.console)
        for stage in stages:
            print(f"  t = {stage['t_s']:.3f} s, units {stage['connected']}: largest pole |z| "
                  f"{stage['largest_pole_modulus']:.4f} ({'stable' if stage['stable'] else 'UNSTABLE'}); least damped "
                  f"loop mode (resonators aside) {stage['least_damped_hz']:.0f} Hz, damping "
                  f"{stage['least_damped_damping']:.3f}")
        tripped = [run.trip_reason for run in runs if run.trip_reason]
        if tripped:
            print(f"fleet: {tripped[0]}", file=sys.stderr)
        print(f"fleet: wrote {files.report_md}, {claim.path / 'margins.json'}")
        return 1 if tripped or not all(stage["stable"] for stage in stages) else 0


if __name__ == "__main__":
    import sys

    sys.exit(main())
