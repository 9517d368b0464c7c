"""Benchmark of the PR controller step (called by ``make bench``): microseconds per step."""

from __future__ import annotations

import time

from gfvsi_common.controller import Sensed, apply_step
from inverter_plant import load_parameters
from pr_baseline.controller import PRController
from pr_baseline.gains import load_gains


def bench_controller(steps: int = 20000, repeats: int = 3) -> dict:
    """Microseconds per step of :class:`PRController` with the shipped gains as the node runs it (the samples,
    compute, the clip, update; best of ``repeats``)."""
    params = load_parameters()
    controller = PRController(load_gains(), params.omega0, params.ts)
    best = float("inf")
    for _ in range(repeats):
        start = time.perf_counter()
        for k in range(steps):
            apply_step(controller, Sensed(k, k * params.ts, 0.0, 300.0, 0.02, 0.0, 0.01 * (k % 7)), params.v_dc)
        best = min(best, (time.perf_counter() - start) / steps * 1e6)
    return {"us_per_step": best}


if __name__ == "__main__":
    print(bench_controller())
