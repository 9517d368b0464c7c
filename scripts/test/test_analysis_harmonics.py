"""THD, TDD and IEEE 519 limits of i_inv from synthetic bags (IEC 61000-4-7 groups, 12-cycle windows)."""

from __future__ import annotations

import numpy as np
import pytest

from gfvsi_tools.analysis import analyse_bag, load_analysis_config
from gfvsi_tools.analysis.harmonics import analyse_windows, harmonic_groups
from gfvsi_tools.analysis.synthetic import write_run_bag
from inverter_plant import load_parameters

P = load_parameters()
W = 2 * np.pi * P.f0
N_WINDOW = 4000  # one 12-cycle window at 20 kHz / 60 Hz


def _bag(tmp_path, i_inv, storage="mcap"):
    t = np.arange(i_inv.size) * P.ts
    v = np.sqrt(2) * P.v_rms * np.sin(W * t)
    return write_run_bag(tmp_path / "bag", i_inv=i_inv, v_pcc=v, i_ref=i_inv, ts=P.ts, storage=storage)


def _current(load_pu, h5_fraction, n=N_WINDOW):
    t = np.arange(n) * P.ts
    amp = load_pu * P.i_rated_peak
    return amp * np.sin(W * t) + h5_fraction * amp * np.sin(5 * W * t + 0.3)


@pytest.mark.parametrize("storage", ["mcap", "sqlite3"])
def test_pure_sine_has_no_distortion(tmp_path, storage):
    # A 60 Hz sine falls exactly on bin 12 of the 200 ms window; what is left is float round-off, far below 0.01 %.
    segment = analyse_bag(_bag(tmp_path, _current(1.0, 0.0), storage)).segments[0]
    assert segment.harmonics is not None
    assert segment.harmonics.thd_pct < 0.01
    assert segment.harmonics.limits_pass


def test_four_percent_fifth_gives_four_percent_thd(tmp_path):
    # The 5th sits on bin 60 of a synchronised window, so its group is exactly 4 % of the fundamental; the
    # issue's +-0.02 % allows for nothing but round-off here.
    segment = analyse_bag(_bag(tmp_path, _current(1.0, 0.04))).segments[0]
    assert segment.harmonics.thd_pct == pytest.approx(4.00, abs=0.02)


@pytest.mark.parametrize("load_pu", [0.25, 0.5, 1.0])
def test_tdd_scales_with_load(tmp_path, load_pu):
    # Same 4 % spectrum at a fraction of rated current: THD stays 4 %, TDD = THD * I1 / I_rated = 4 % * load.
    segment = analyse_bag(_bag(tmp_path, _current(load_pu, 0.04))).segments[0]
    assert segment.harmonics.thd_pct == pytest.approx(4.0, abs=0.02)
    assert segment.harmonics.tdd_pct == pytest.approx(4.0 * load_pu, abs=0.02 * load_pu)


def test_fixed_harmonic_current_gives_fixed_tdd():
    # 1 A RMS of 7th harmonic at any load: TDD = 1 A / 45.83 A whatever the fundamental; THD grows as load falls.
    config = load_analysis_config()
    t = np.arange(N_WINDOW) * P.ts
    tdds, thds = [], []
    for load in (0.3, 1.0):
        i = load * P.i_rated_peak * np.sin(W * t) + np.sqrt(2) * np.sin(7 * W * t)
        (window,) = analyse_windows(t, i, P.f0, P.i_rated_rms, config)
        tdds.append(window.tdd_pct)
        thds.append(window.thd_pct)
    assert tdds == pytest.approx([100 / P.i_rated_rms] * 2, rel=1e-9)
    assert thds[0] == pytest.approx(thds[1] / 0.3, rel=1e-9)


def test_ieee519_individual_limits():
    # At rated current the 5th may reach 4 % and the 13th 2 % of rated; even harmonics a quarter of that.
    config = load_analysis_config()
    t = np.arange(N_WINDOW) * P.ts
    fundamental = P.i_rated_peak * np.sin(W * t)

    def check(order, pct):
        i = fundamental + pct / 100 * P.i_rated_peak * np.sin(order * W * t)
        (window,) = analyse_windows(t, i, P.f0, P.i_rated_rms, config)
        return window

    assert check(5, 3.9).limits_pass
    assert not check(5, 4.1).limits_pass
    assert check(13, 1.9).limits_pass
    failed = check(13, 2.1)
    assert not failed.limits_pass and failed.worst_order == 13 and failed.worst_limit_pct == 2.0
    assert check(4, 0.9).limits_pass
    assert not check(4, 1.1).limits_pass


def test_interharmonic_is_split_between_neighbouring_groups():
    # IEC 61000-4-7: a component half-way between h = 5 and 6 (330 Hz, bin 66) goes half into each group.
    t = np.arange(N_WINDOW) * P.ts
    groups = harmonic_groups(np.sqrt(2) * np.sin(2 * np.pi * 330.0 * t), 12, 50)
    assert groups[5] ** 2 == pytest.approx(0.5, rel=1e-9)
    assert groups[6] ** 2 == pytest.approx(0.5, rel=1e-9)
