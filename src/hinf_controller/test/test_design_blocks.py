"""Building blocks of the design toolchain: weight sections, the stable/unstable split, balanced truncation, the
time limit and config validation."""

from __future__ import annotations

import time
from pathlib import Path

import control
import numpy as np
import pytest
import yaml

from hinf_controller.design.config import DEFAULT_CONFIG, DesignConfigError, load_design_config
from hinf_controller.design.reduction import reduce_controller, split_stable
from hinf_controller.design.timelimit import TimeLimitExceeded, run_with_time_limit
from hinf_controller.design.weights import WeightError, lead_lag_section, lowpass2_section, peak_section


def test_peak_section_has_its_depth_at_the_centre() -> None:
    # |H(j omega)| = depth exactly, -> 1 far away; the realisation is exact up to rounding (1e-12).
    section = peak_section(377.0, 150.0, 0.02)
    assert abs(complex(section(1j * 377.0))) == pytest.approx(150.0, rel=1e-12)
    assert abs(complex(section(1j * 1e7))) == pytest.approx(1.0, rel=1e-3)
    assert np.all(section.poles().real < 0.0)


def test_sections_match_their_transfer_functions() -> None:
    checks = [
        (lowpass2_section(0.25, 6283.0, 0.7), control.tf([0.25 * 6283.0**2], [1.0, 2 * 0.7 * 6283.0, 6283.0**2])),
        (lead_lag_section(0.2, 377.0, 1.25e5), control.tf([0.2, 0.2 * 377.0], [1.0, 1.25e5])),
    ]
    for section, reference in checks:
        for omega in (10.0, 377.0, 6283.0, 1e5):
            assert complex(section(1j * omega)) == pytest.approx(complex(reference(1j * omega)), rel=1e-10)


def test_imaginary_axis_weight_is_refused() -> None:
    with pytest.raises(WeightError, match="zeta"):
        peak_section(377.0, 10.0, 0.0)


def test_split_stable_is_an_exact_additive_decomposition() -> None:
    system = control.ss(control.tf([1.0, 3.0, 5.0], [1.0, 1.0, -2.0, 0.5]) * control.tf([1.0], [1.0, 4.0]))
    split = split_stable(system, 0.0)
    assert np.all(split.stable.poles().real < 0.0) and np.all(split.kept.poles().real >= 0.0)
    for omega in (0.1, 1.0, 10.0):
        total = complex(split.stable(1j * omega)) + complex(split.kept(1j * omega))
        assert total == pytest.approx(complex(system(1j * omega)), rel=1e-9)


def test_balanced_truncation_error_within_its_bound() -> None:
    # ||K - K_r||_inf <= 2 * sum of discarded Hankel singular values (balanced-truncation theorem).
    system = control.ss(control.tf([1.0, 2.0, 30.0], [1.0, 3.0, 20.0]) * control.tf([5.0], [1.0, 0.5, 4.0])
                        * control.tf([1.0], [1.0, 50.0]))
    reduced = reduce_controller(control.ss(system, inputs="e", outputs="v_inv"), 3, 0.0)
    error = control.linfnorm(control.ss(system) - reduced.controller)[0]
    assert error <= reduced.error_bound * (1.0 + 1e-6)


def test_hang_becomes_an_error_not_a_hang() -> None:
    start = time.perf_counter()
    with pytest.raises(TimeLimitExceeded, match=r"did not finish within 0\.5 s"):
        run_with_time_limit(time.sleep, (30.0,), 0.5, "a sleeping job", "nothing to check")
    assert time.perf_counter() - start < 10.0


def test_config_errors_name_the_key(tmp_path: Path) -> None:
    data = yaml.safe_load(DEFAULT_CONFIG.read_text())
    data["w_s"]["zeta_w0"] = 0.0
    bad = tmp_path / "bad.yaml"
    bad.write_text(yaml.safe_dump(data))
    with pytest.raises(DesignConfigError, match="zeta_w0"):
        load_design_config(bad)
    data["w_s"]["zeta_w0"] = 0.02
    data["verification"]["grid_points"] = 11
    bad.write_text(yaml.safe_dump(data))
    with pytest.raises(DesignConfigError, match="grid_points"):
        load_design_config(bad)


def test_the_weights_take_the_switching_pole_and_the_prewarp_from_the_plant(tmp_path: Path) -> None:
    """W_CS's pole k2 w0 is the switching frequency and the Tustin prewarp the fundamental of whichever plant the
    weights are loaded for: on Table I the 333.3333333 and 60 Hz the file typed (k2 to the 1e-9 those 10 digits
    carry), on the 5 kVA, 50 Hz, 10 kHz unit 200 and 50 Hz; a k2 in the file still replaces the rule."""
    table_i = load_design_config()
    assert table_i.w_cs.k2 == pytest.approx(333.3333333, rel=1e-9) and table_i.prewarp_hz == 60.0
    other_file = DEFAULT_CONFIG.parents[2] / "inverter_plant/config/system_5kva_230v_50hz.yaml"
    other = load_design_config(system=other_file)
    assert other.w_cs.k2 == pytest.approx(200.0, rel=1e-15) and other.prewarp_hz == 50.0
    assert other.plant == str(other_file)
    data = yaml.safe_load(DEFAULT_CONFIG.read_text())
    data["w_cs"]["k2"], data["discretisation"]["prewarp_hz"] = 150.0, None
    given = tmp_path / "given.yaml"
    given.write_text(yaml.safe_dump(data))
    config = load_design_config(given, system=other_file)
    assert config.w_cs.k2 == 150.0 and config.prewarp_hz is None
    data["w_cs"]["k2"] = 0.5  # below k1 = 1: a low-pass, refused by name
    given.write_text(yaml.safe_dump(data))
    with pytest.raises(DesignConfigError, match="k1 < k2"):
        load_design_config(given)


def test_weights_written_for_table_i_design_another_inverter_per_unit_of_it(tmp_path: Path) -> None:
    """On Table I the file's values and box exactly (every factor x / x); on the 5 kVA unit W_CS's cap on |K S|
    per unit of the base impedance (0.2 x 5.236 / 10.58 Ohm) and Table I's box at the same per-unit impedance
    (0.53 mH x 33.68 / 13.89 mH: SCR 26.2; R_Th x 10.58 / 5.236 Ohm); without written_for the plant's own box.
    1e-14: one product and quotient of rounded values."""
    from inverter_plant import load_parameters

    table_i = load_design_config()
    assert (table_i.w_cs.gain, table_i.l_th_range, table_i.r_th_range) == (0.2, (0.0, 5.3e-4), (0.0, 0.05))
    other_file = DEFAULT_CONFIG.parents[2] / "inverter_plant/config/system_5kva_230v_50hz.yaml"
    t1, other = load_parameters(), load_parameters(other_file)
    config = load_design_config(system=other_file)
    assert config.w_cs.gain == pytest.approx(0.2 * (240.0**2 / 11000.0) / (230.0**2 / 5000.0), rel=1e-14)
    assert config.l_th_range[1] == pytest.approx(5.3e-4 * other.l_base / t1.l_base, rel=1e-14)
    assert other.l_base / config.l_th_range[1] == pytest.approx(t1.l_base / 5.3e-4, rel=1e-14)  # the same SCR
    assert config.r_th_range[1] == pytest.approx(0.05 * other.z_base / t1.z_base, rel=1e-14)
    boxed = config.box_plant(other)
    assert (boxed.l_th_range, boxed.r_th_range) == (config.l_th_range, config.r_th_range)
    assert boxed.model_dump(exclude={"l_th_range", "r_th_range"}) == other.model_dump(
        exclude={"l_th_range", "r_th_range"})
    data = yaml.safe_load(DEFAULT_CONFIG.read_text())
    data["written_for"] = None
    given = tmp_path / "given.yaml"
    given.write_text(yaml.safe_dump(data))
    own = load_design_config(given, system=other_file)
    assert (own.w_cs.gain, own.l_th_range, own.r_th_range) == (0.2, (0.0, 3.0e-3), (0.0, 0.05))


def test_the_peak_input_sensitivity_check_flags_a_fragile_design() -> None:
    """hinf_design's |S_i| check on the box: the shipped paper design peaks at 2.65 (measured; within the weights
    file's si_max of 3), half its gain at 1.60; with 1.5 times its gain the loop is still stable on the box but peaks
    at 14.5, far past si_max (a design the verification must fail); twice the gain is unstable (inf)."""
    from hinf_controller.design.pipeline import box_si
    from hinf_controller.design.uncertainty import GridBox
    from hinf_controller.design_file import default_design_path, load_design
    from inverter_plant import load_parameters

    params = load_parameters()
    box = GridBox.from_parameters(params)
    shipped = load_design(default_design_path("hinf_paper")).to_statespace()
    si_max = load_design_config().si_max
    peaks = [box_si(params, shipped * gain, box, 11) for gain in (0.5, 1.0, 1.5, 2.0)]
    assert peaks[0] < peaks[1] <= si_max < peaks[2] < np.inf == peaks[3]
    assert peaks[1] == pytest.approx(2.6487, abs=1e-3)
