"""Benchmarks of the runtime controller (called by ``make bench``): microseconds per step."""

from __future__ import annotations

import time

import numpy as np

from gfvsi_common.controller import Sensed, apply_step
from hinf_controller.design_file import PRESETS, Design, default_design_path, load_design
from hinf_controller.runtime import StateSpaceController
from inverter_plant import load_parameters

V_DC = load_parameters().v_dc  # the shipped system's dc bus: the saturation limit


def _design(order: int, ts: float = 5e-5) -> Design:
    """A dense, stable, deterministic order-``order`` SISO design (cost does not depend on the values)."""
    rng = np.random.default_rng(order)
    a = rng.standard_normal((order, order))
    a *= 0.95 / max(np.max(np.abs(np.linalg.eigvals(a))), 1e-12)
    return Design(ts, a, rng.standard_normal((order, 1)), rng.standard_normal((1, order)), np.array([[0.5]]))


def _time_steps(controller: StateSpaceController, steps: int) -> float:
    """Microseconds per step as the node runs it: the step's samples, compute, the clip, update."""
    start = time.perf_counter()
    for k in range(steps):
        apply_step(controller, Sensed(k, k * 5e-5, 0.0, 0.0, 0.0, 0.0, 0.001 * (k % 7)), V_DC)
    return (time.perf_counter() - start) / steps * 1e6


def bench_runtime(orders: tuple[int, ...] = (2, 4, 6, 8, 11, 16), steps: int = 20000, repeats: int = 3) -> dict:
    """Microseconds per step (:func:`gfvsi_common.controller.apply_step`) for each back-end and controller order
    (best of repeats).

    Returns
    -------
    dict
        ``{"python": {order: us}, "numpy": {order: us}, "auto_backend": {order: name}, "us_per_step_order_11": us,
        "us_per_step_<preset>": us}``, the last for each shipped design (``hinf``: order 26 with its feed-forward
        schedule's estimator; the H-infinity issue's budget is 10 us).
    """
    result: dict = {"python": {}, "numpy": {}, "auto_backend": {}}
    for order in orders:
        design = _design(order)
        for backend in ("python", "numpy"):
            controller = StateSpaceController(design, backend=backend)
            result[backend][order] = min(_time_steps(controller, steps) for _ in range(repeats))
        result["auto_backend"][order] = StateSpaceController(design).backend
    auto = StateSpaceController(_design(11))
    result["us_per_step_order_11"] = min(_time_steps(auto, steps) for _ in range(repeats))
    for preset in PRESETS:
        shipped = StateSpaceController(load_design(default_design_path(preset)))
        result[f"us_per_step_{preset}"] = min(_time_steps(shipped, steps) for _ in range(repeats))
    return result


if __name__ == "__main__":
    print(bench_runtime())
