"""Several inverters of one scenario on a feeder, on the in-process loop: each unit its own PLL, reference, controller.

Each unit runs the nodes' own algorithms exactly as :func:`gfvsi_tools.in_process.simulate_scenario` runs one (the
same step order, the one-sample computation delay), on :class:`inverter_plant.network.NetworkPlant`. Every unit
takes the scenario's set-points and events of ``pll_refgen``; the plant's grid events (``l_th``, ``r_th``,
``grid_voltage_scale``, ``grid_frequency``) act on the feeder's head. N identical units behind one impedance Z, driven
alike, therefore each run as one unit on N Z (the fleet's common mode), which ``test_fleet`` checks to 1e-9 A.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from gfvsi_bringup.scenario import Scenario
from gfvsi_bringup.scenario_file import event_step, total_steps
from gfvsi_interfaces.schema import PLANT_NODE as PLANT
from gfvsi_interfaces.schema import REFGEN_NODE as REFGEN
from inverter_plant import SystemParameters, load_parameters
from inverter_plant.network import FeederLine, NetworkPlant, Unit
from pll_refgen.config import RefgenConfig, load_config
from pll_refgen.reference import ReferenceGenerator
from pll_refgen.sogi_pll import SogiPll

from .analysis.bag_reader import RunData
from .in_process import InProcessRun
from .presets import build_controller

__all__ = ["simulate_fleet"]

_HEAD = ("l_th", "r_th", "grid_voltage_scale", "grid_frequency")  # the plant events the feeder's head takes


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

    Returns
    -------
    list of InProcessRun
        Per unit, shape (n_steps,) signals; shorter, with ``trip_reason``, if a unit tripped (the network stops).
    """
    if len(scenario.controllers) > 1:
        raise ValueError("simulate_fleet runs one controller per unit: a scenario with controller swaps cannot run")
    params = params or load_parameters(scenario.system)
    n = len(presets)
    units = [Unit(params, -1 if buses is None else buses[k]) for k in range(n)]
    connect_step = [None if t is None else event_step(t + scenario.warmup, params.ts)
                    for t in (connect_at_s or [None] * n)]
    network = NetworkPlant(units, lines, bridge_model=bridge, connected=[step is None for step in connect_step])
    network.time_origin = scenario.warmup
    settings = refgen or load_config()
    plls = [SogiPll.from_settings(settings.pll, params.ts, params.f0, params.v_rms) for _ in range(n)]
    references = [ReferenceGenerator(params, settings.reference) for _ in range(n)]
    backends = [build_controller(preset, params) for preset in presets]

    def apply(node: str, parameter: str, value: Any) -> None:
        if node == PLANT and parameter in ("l_th", "r_th"):
            l_th, r_th = (float(value), network.r_th) if parameter == "l_th" else (network.l_th, float(value))
            network.set_grid_impedance(l_th, r_th)
        elif node == PLANT and parameter == "grid_voltage_scale":
            network.grid.set_scale(float(value))
        elif node == PLANT and parameter == "grid_frequency":
            network.grid.set_frequency(float(value))
        elif node == REFGEN and parameter in ("p_ref", "q_ref"):
            for reference in references:
                p, q = reference.p_ref, reference.q_ref
                reference.set_power(float(value) if parameter == "p_ref" else p,
                                    float(value) if parameter == "q_ref" else q)
        elif node != PLANT and parameter == "active":
            pass  # the one controller of each unit is active
        else:
            raise ValueError(f"the fleet loop cannot apply {node}.{parameter} (the head takes {', '.join(_HEAD)})")

    for node, values in scenario.initial.items():
        for parameter, value in values.items():
            if node in (PLANT, REFGEN):
                apply(node, parameter, value)
    events: dict[int, list[tuple[str, str, Any]]] = {}
    for event in scenario.events:
        events.setdefault(event_step(event.t + scenario.warmup, params.ts), []).append(
            (event.node, event.parameter, event.value))
    n_steps = total_steps(scenario, params.ts, duration)
    signals: list[dict[str, list[float]]] = [{key: [] for key in ("t", "i_inv", "v_pcc", "i_l", "i_ref", "v_inv")}
                                             for _ in range(n)]
    i_ref, held = [0.0] * n, [0.0] * n
    trip_reason = ""
    for k in range(n_steps):
        for node, parameter, value in events.get(k, ()):
            apply(node, parameter, value)
        for j, step in enumerate(connect_step):
            if step == k:
                network.connect(j)
                held[j] = network.measure()[j].v_c  # the bridge holds the pre-charged capacitor for this step
        samples = network.measure()
        commands = []
        for j, (sample, backend, record) in enumerate(zip(samples, backends, signals, strict=True)):
            v = backend.step(i_ref[j], sample) if network.connected[j] else 0.0
            commands.append(v)
            for key, value in (("t", sample.t), ("i_inv", sample.i_inv), ("v_pcc", sample.v_pcc),
                               ("i_l", sample.i_l), ("i_ref", i_ref[j]), ("v_inv", v)):
                record[key].append(value)
            theta, v_rms, freq = plls[j].step(sample.v_pcc)
            i_ref[j] = references[j].i_ref_next(theta, v_rms, freq)
        network.advance(held)
        held = commands
        if network.trip_reason:  # the network stops at a trip (it has no model of a blocked bridge)
            trip_reason = network.trip_reason
            break
    runs = []
    for preset, record in zip(presets, signals, strict=True):
        out = {key: np.array(values, dtype=float) for key, values in record.items()}
        steps = len(out["t"])
        data = RunData(bag=Path(scenario.path or "in-process"), storage="in-process", step=np.arange(steps),
                       t=out["t"], ts=params.ts, i_inv=out["i_inv"], v_pcc=out["v_pcc"], i_ref=out["i_ref"],
                       v_inv=out["v_inv"], i_l=out["i_l"], tripped=np.zeros(steps, dtype=bool), controller=preset)
        runs.append(InProcessRun(data, [preset] * steps, trip_reason))
    return runs
