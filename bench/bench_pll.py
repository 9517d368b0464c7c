"""Throughput of the per-step path of pll_refgen (PLL + reference), in process and without ROS.

``make bench`` calls :func:`bench_pll`; ``python -m pll_refgen.bench`` prints the same numbers.
"""

from __future__ import annotations

import argparse
import math
import time

from inverter_plant import load_parameters
from pll_refgen.reference import ReferenceGenerator
from pll_refgen.sogi_pll import SogiPll


def bench_pll(n_steps: int = 200_000) -> dict[str, float]:
    """Time ``n_steps`` of ``SogiPll.step`` followed by ``ReferenceGenerator.i_ref_next``.

    The input is a sine of the shipped system's grid voltage and frequency (Table I: 240 V RMS, 60 Hz) with
    3/2/1 % 3rd/5th/7th harmonics, precomputed so that only the per-step path is timed; the set-point is its rated
    power at its power factor.

    Parameters
    ----------
    n_steps : int
        Number of samples (> 0); 1 / Ts is one simulated second (20 000 on Table I).

    Returns
    -------
    dict
        ``n_steps``; ``seconds`` (wall clock of the loop); ``steps_per_s``; ``us_per_step``; ``realtime_factor``
        (steps/s divided by the sample rate, > 1 is faster than real time).
    """
    if n_steps <= 0:
        raise ValueError(f"n_steps must be > 0, got {n_steps!r}")
    params = load_parameters()
    pll = SogiPll(ts=params.ts, f_nominal=params.f0, v_nominal=params.v_rms)
    reference = ReferenceGenerator(params)
    reference.set_power(params.s_rated * params.pf, params.s_rated * math.sqrt(1.0 - params.pf**2))
    peak = params.v_rms * math.sqrt(2.0)
    w_ts = params.omega0 * params.ts
    samples = [
        peak * (math.sin(w_ts * n) + 0.03 * math.sin(3 * w_ts * n) + 0.02 * math.sin(5 * w_ts * n)
                + 0.01 * math.sin(7 * w_ts * n))
        for n in range(n_steps)
    ]
    step = pll.step
    i_ref_next = reference.i_ref_next
    start = time.perf_counter()
    for v_pcc in samples:
        theta, v_rms, freq = step(v_pcc)
        i_ref_next(theta, v_rms, freq)
    seconds = time.perf_counter() - start
    steps_per_s = n_steps / seconds
    return {
        "n_steps": float(n_steps),
        "seconds": seconds,
        "steps_per_s": steps_per_s,
        "us_per_step": 1e6 / steps_per_s,
        "realtime_factor": steps_per_s * params.ts,
    }


def main(argv: list[str] | None = None) -> int:
    """Command line: print the result of :func:`bench_pll`."""
    parser = argparse.ArgumentParser(
        prog="python -m pll_refgen.bench",
        description="Measure the steps/s of the SOGI-PLL + current-reference path in process (no ROS). "
        "Real time is 1 / Ts steps/s (20 000 on Table I).",
    )
    parser.add_argument("--steps", type=int, default=200_000, help="number of samples to run (default: %(default)s)")
    args = parser.parse_args(argv)
    if args.steps <= 0:
        parser.error(f"--steps must be > 0, got {args.steps}")
    result = bench_pll(args.steps)
    for key, value in result.items():
        print(f"{key}: {value:.6g}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
