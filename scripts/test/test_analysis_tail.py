"""The tail error of a segment: RMS tracking error over its last ``steady_cycles`` cycles only."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from gfvsi_bringup.scenario import parse_scenario
from gfvsi_tools.analysis import load_analysis_config
from gfvsi_tools.analysis.bag_reader import RunData
from gfvsi_tools.analysis.pipeline import analyse_run
from inverter_plant import load_parameters

P = load_parameters()


def test_tail_sees_only_the_last_cycles() -> None:
    # 10 cycles at 60 Hz. The error is a 20 A RMS sine, then 5 A peak over samples [n - 1000, n - 700), then 1 A
    # peak over the last 700 samples, which hold the tail window (steady_cycles = 2 cycles, 667 samples at 20 kHz):
    # its RMS is 1/sqrt(2) A. The window spans 2.0005 cycles, so the mean of sin^2 over it is 1/2 within 2.5e-4
    # relative and the RMS within 1.3e-4; a window reaching back 34 samples more takes in the 5 A stretch and
    # misses by over 1e-3.
    cycles = load_analysis_config().steady_cycles
    assert cycles == 2
    n = round(10 / (P.f0 * P.ts))
    t = np.arange(n) * P.ts
    i_ref = 30.0 * np.sin(2 * np.pi * P.f0 * t)
    amplitude = np.select([np.arange(n) >= n - 700, np.arange(n) >= n - 1000], [1.0, 5.0], 20.0 * np.sqrt(2.0))
    error = amplitude * np.sin(2 * np.pi * P.f0 * t)
    run = RunData(bag=Path("synthetic"), storage="none", step=np.arange(n), t=t, ts=P.ts, i_inv=i_ref - error,
                  v_pcc=np.sqrt(2) * P.v_rms * np.sin(2 * np.pi * P.f0 * t), i_ref=i_ref, v_inv=np.zeros(n),
                  i_l=None, tripped=np.zeros(n, dtype=bool), controller="hinf")
    scenario = parse_scenario({"duration_s": n * P.ts, "controller": "hinf"})
    (segment,) = analyse_run(run, scenario, params=P).segments
    assert segment.tail_rms_pct == pytest.approx(100.0 / np.sqrt(2.0) / P.i_rated_rms, rel=1e-3)
    assert segment.tracking_rms_pct > 10 * segment.tail_rms_pct
