"""A scenario on the in-process loop: the nodes' own algorithms (plant, PLL, reference, controllers), no ROS.

Per step k, exactly as over DDS (see :mod:`gfvsi_bringup.scenario_file` for when an event lands)::

    events of step k applied (plant, reference set-point, controller swap)
    sample_k = plant.measure()
    v_k      = apply_step(controller, sensed_k)       # sensed_k: sample_k's sensed part, i_ref_k (0 at step 0)
    i_ref_k+1 from the PLL stepped on sample_k.v_pcc
    plant.advance(v_k-1)                              # one-sample computation delay

so a run here equals the graph's bag step for step. Controllers are those of
:func:`gfvsi_tools.presets.build_controller` (:mod:`gfvsi_common.controller`'s protocol), stepped by
:func:`gfvsi_common.controller.apply_step` as the node steps them: the active one clipped to +-V_dc, the others
tracking its command.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from gfvsi_bringup.scenario import Scenario
from gfvsi_bringup.scenario_file import event_step, in_si, total_steps
from gfvsi_common.controller import Sensed, apply_step
from gfvsi_interfaces.schema import PLANT_NODE as PLANT
from gfvsi_interfaces.schema import REFGEN_NODE as REFGEN
from inverter_plant import SystemParameters, load_parameters
from inverter_plant.plant_node import apply_plant_parameter
from inverter_plant.simulator import InverterPlant
from pll_refgen.config import RefgenConfig, load_config
from pll_refgen.reference import ReferenceGenerator
from pll_refgen.sogi_pll import SogiPll

from .analysis.bag_reader import RunData
from .presets import ACTIVE_PARAMETER, CONTROLLER_NODES, build_controller

__all__ = ["InProcessRun", "event_plan", "simulate_scenario"]


@dataclass
class InProcessRun:
    """Signals of one in-process run, shape (n_steps,), and the controller that was active at each step.

    ``data`` holds what the nodes see (with the system file's sensors, their readings); ``true_i_inv`` the plant's
    true grid current (A), equal to ``data.i_inv`` without sensors.
    """

    data: RunData
    active: list[str]
    trip_reason: str
    true_i_inv: np.ndarray


def event_plan(scenario: Scenario, ts: float) -> dict[int, list[tuple[str, str, object]]]:
    """Return the scenario's events by the step they land on: ``{step: [(node, parameter, value), ...]}``."""
    plan: dict[int, list[tuple[str, str, object]]] = {}
    for event in scenario.events:
        plan.setdefault(event_step(event.t + scenario.warmup, ts), []).append(
            (event.node, event.parameter, event.value))
    return plan


def simulate_scenario(
    scenario: Scenario,
    controllers: list[str] | None = None,
    *,
    params: SystemParameters | None = None,
    bridge: str = "averaged",
    duration: float | None = None,
    refgen: RefgenConfig | None = None,
    nominal: SystemParameters | None = None,
) -> InProcessRun:
    """Run ``scenario`` on the in-process loop.

    Parameters
    ----------
    scenario : Scenario
        A validated scenario (:func:`gfvsi_bringup.scenario_file.load_scenario_file`, which converts per-unit
        set-points with the system it is loaded for; any left per unit are taken of the controllers' system).
    controllers : list of str, optional
        Presets to run, the first active (default: the scenario's ``controllers``).
    params : SystemParameters, optional
        The plant (default: the scenario's system file, else the shipped one).
    bridge : {'averaged', 'switched'}
    duration : float, optional
        Simulated time after t = 0 in s (the scenario's duration if omitted).
    refgen : RefgenConfig, optional
        PLL tuning and reference limits (the shipped ``pll.yaml`` if omitted).
    nominal : SystemParameters, optional
        The inverter the controllers are built for, when the simulated plant departs from it (a sweep's component
        tolerances); default ``params``. Their design and gains files must be made for it.

    Returns
    -------
    InProcessRun
    """
    # the controllers' files are found beside the scenario's system file when the board runs it, else by identity
    own_system = scenario.system if params is None and nominal is None else None
    params = params or load_parameters(scenario.system)
    names = list(controllers or scenario.controllers)
    ts = params.ts
    plant = InverterPlant(params, bridge_model=bridge)
    plant.time_origin = scenario.warmup
    pll_settings = refgen or load_config()
    board = nominal or params  # what the control board's software is set up for
    pll = SogiPll.from_settings(pll_settings.pll, ts, board.f0, board.v_rms)
    reference = ReferenceGenerator(board, pll_settings.reference)
    backends = {name: build_controller(name, board, own_system) for name in names}
    v_limit = board.v_dc
    active = {name: i == 0 for i, name in enumerate(names)}
    node_of = {CONTROLLER_NODES[name]: name for name in names}

    def apply(node: str, parameter: str, value: Any) -> None:
        # p_ref_pu / q_ref_pu of a scenario not loaded for this system: of the control board's rating
        parameter, value = in_si(node, parameter, value, board)
        if node == PLANT:
            apply_plant_parameter(plant, parameter, value)
        elif node == REFGEN:
            p, q = reference.p_ref, reference.q_ref
            reference.set_power(float(value) if parameter == "p_ref" else p,
                                float(value) if parameter == "q_ref" else q)
        elif node in node_of and parameter == ACTIVE_PARAMETER:
            active[node_of[node]] = bool(value)
        else:
            raise ValueError(f"the in-process loop cannot apply {node}.{parameter}")

    for node, values in scenario.initial.items():
        for parameter, value in values.items():
            if node in (PLANT, REFGEN) or parameter == ACTIVE_PARAMETER:
                apply(node, parameter, value)
    events = event_plan(scenario, ts)
    n_steps = total_steps(scenario, ts, duration)
    # Python lists per signal, made arrays once at the end: a numpy element write per signal and step would cost
    # more than the controller step itself.
    t, i_inv, v_pcc, i_l, i_ref_out, v_inv, tripped, true_i_inv = [], [], [], [], [], [], [], []
    running: list[str] = []
    i_ref, held = 0.0, 0.0
    current, others = "", []
    for k in range(n_steps):
        changes = events.get(k)
        if changes or k == 0:
            for node, parameter, value in changes or ():
                apply(node, parameter, value)
            chosen = [name for name in names if active[name]]
            if len(chosen) != 1:
                raise ValueError(f"step {k}: {len(chosen)} active controllers ({chosen}); exactly one must be active")
            current = chosen[0]
            backend = backends[current]
            others = [backends[name] for name in names if name != current]
        sample = plant.measure()
        sensed = Sensed.of(sample, i_ref)
        v = apply_step(backend, sensed, v_limit)
        for other in others:
            apply_step(other, sensed, v_limit, v)
        running.append(current)
        t.append(sample.t)
        i_inv.append(sample.i_inv)
        v_pcc.append(sample.v_pcc)
        i_l.append(sample.i_l)
        i_ref_out.append(i_ref)
        v_inv.append(v)
        tripped.append(sample.tripped)
        true_i_inv.append(plant.state[2])
        theta, v_rms, freq = pll.step(sample.v_pcc)
        i_ref = reference.i_ref_next(theta, v_rms, freq)
        plant.advance(held)
        held = v
    out = {key: np.array(values, dtype=float) for key, values in
           (("t", t), ("i_inv", i_inv), ("v_pcc", v_pcc), ("i_l", i_l), ("i_ref", i_ref_out), ("v_inv", v_inv))}
    data = RunData(
        bag=Path(scenario.path or "in-process"), storage="in-process", step=np.arange(n_steps), t=out["t"], ts=ts,
        i_inv=out["i_inv"], v_pcc=out["v_pcc"], i_ref=out["i_ref"], v_inv=out["v_inv"], i_l=out["i_l"],
        tripped=np.array(tripped, dtype=bool), controller=names[0],
    )
    return InProcessRun(data, running, plant.trip_reason, np.array(true_i_inv))
