"""Benchmark of the deadbeat and MPC controller steps (called by ``make bench``): microseconds per step.

Each controller closes the loop on the plant simulator through CASE-3-like set-point steps (rated to 150 % every
0.05 s, so the MPC's bounds bind at every step), timing ``compute`` + ``update`` per step. The PR controller's step
is timed in the same run as the yardstick, so the ratio holds on a loaded machine.
"""

from __future__ import annotations

import math
import time
from types import SimpleNamespace

import numpy as np

from gfvsi_common.controller import Controller, Sensed, apply_step
from inverter_plant import load_parameters
from inverter_plant.simulator import InverterPlant
from pr_baseline.controller import PRController
from pr_baseline.gains import load_gains
from predictive_control.deadbeat import DeadbeatController
from predictive_control.deadbeat import load_tuning as load_deadbeat
from predictive_control.mpc import MpcController
from predictive_control.mpc import load_tuning as load_mpc


def _loop(controller: Controller, steps: int) -> np.ndarray:
    """Per-step seconds of ``controller`` (``apply_step``: compute and update) in closed loop on the simulator."""
    params = load_parameters()
    plant = InverterPlant(params, l_th=2.65e-4, r_th=0.025)
    held, cost = 0.0, np.empty(steps)
    period = round(0.05 / params.ts)
    for k in range(steps):
        sample = plant.measure()
        amplitude = (1.0 if (k // period) % 2 == 0 else 1.5) * params.i_rated_peak
        i_ref = amplitude * math.sin(params.omega0 * k * params.ts)
        sensed = Sensed(k, sample.t, sample.i_inv, sample.v_pcc, sample.i_l, sample.v_c, i_ref)
        start = time.perf_counter()
        v = apply_step(controller, sensed, params.v_dc)
        cost[k] = time.perf_counter() - start
        plant.advance(held)
        held = v
    return cost


def _constrained_step(params: object, repeats: int = 2000) -> float:
    """Median us of an MPC step whose bridge bounds bind (a 1.5 pu reference step from rest), solved by DAQP.

    ``compute`` changes no state, so the same step can be timed again and again.
    """
    controller = MpcController(params, load_mpc())  # type: ignore[arg-type]
    rest = SimpleNamespace(i_ref=0.0, i_inv=0.0, i_l=0.0, v_c=0.0, v_pcc=0.0)
    controller.update(controller.compute(rest))
    step = SimpleNamespace(i_ref=1.5 * params.i_rated_peak, i_inv=0.0, i_l=0.0, v_c=0.0,  # type: ignore[attr-defined]
                           v_pcc=0.0)
    cost = np.empty(repeats)
    for k in range(repeats):
        start = time.perf_counter()
        controller.compute(step)
        cost[k] = time.perf_counter() - start
    return float(np.median(cost) * 1e6)


def bench_controllers(steps: int = 20000) -> dict:
    """Median and 99th percentile us per step of deadbeat, MPC and PR, and the MPC's constrained steps."""
    params = load_parameters()
    mpc = MpcController(params, load_mpc())
    result: dict = {}
    for name, controller in (("deadbeat", DeadbeatController(params, load_deadbeat())), ("mpc", mpc),
                             ("pr", PRController(load_gains(), params.omega0, params.ts, c_f=params.c_f))):
        cost = _loop(controller, steps) * 1e6
        result[name] = {"us_median": float(np.median(cost)), "us_p99": float(np.percentile(cost, 99)),
                        "us_max": float(cost.max())}
    result["mpc"]["constrained_steps"] = mpc.constrained_steps
    result["mpc"]["us_constrained_step"] = _constrained_step(params)
    result["mpc_over_pr_median"] = result["mpc"]["us_median"] / result["pr"]["us_median"]
    return result


if __name__ == "__main__":
    print(bench_controllers())
