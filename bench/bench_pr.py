"""Benchmark of the PR controller step (called by ``make bench``): microseconds per step."""

from __future__ import annotations

import time

from inverter_plant import load_parameters
from pr_baseline.controller import PRController
from pr_baseline.gains import load_gains


def bench_controller(steps: int = 20000, repeats: int = 3) -> dict:
    """Microseconds per :meth:`PRController.step` with the shipped gains (best of ``repeats``)."""
    params = load_parameters()
    controller = PRController(load_gains(), params.omega0, params.ts, params.v_dc)
    step = controller.step
    best = float("inf")
    for _ in range(repeats):
        start = time.perf_counter()
        for k in range(steps):
            step(0.01 * (k % 7), 0.0, 300.0, 0.02)
        best = min(best, (time.perf_counter() - start) / steps * 1e6)
    return {"us_per_step": best}


if __name__ == "__main__":
    print(bench_controller())
