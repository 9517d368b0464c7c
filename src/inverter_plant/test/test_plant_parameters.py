"""Loading and validation of the Table I parameter file."""

from __future__ import annotations

import math
from pathlib import Path

import pytest
import yaml

from inverter_plant import ParameterError, load_parameters
from inverter_plant.parameters import parameters_from_dict
from inverter_plant.simulator import InverterPlant


def shipped() -> dict:
    from inverter_plant.parameters import default_parameters_path

    return yaml.safe_load(default_parameters_path().read_text())


def test_shipped_file_holds_table_one() -> None:
    p = load_parameters()
    assert (p.v_rms, p.f0, p.s_rated, p.pf, p.v_dc, p.f_sw) == (240.0, 60.0, 11000.0, 0.95, 500.0, 20000.0)
    assert (p.l_f, p.l_g, p.c_f) == (2.0e-3, 4.0e-4, 2.0e-5)
    assert p.l_th_range == (0.0, 5.3e-4) and p.r_th_range == (0.0, 0.05)
    assert p.r_f > 0 and p.r_g > 0
    # 11 kVA at 240 V: 45.83 A RMS, 64.82 A peak.
    assert p.i_rated_peak == pytest.approx(math.sqrt(2) * 11000 / 240, rel=1e-12)
    assert p.ts == 5e-5


@pytest.mark.parametrize(
    ("key", "value", "message"),
    [
        ("l_f_h", -2e-3, "l_f_h: must be > 0"),
        ("l_g_h", float("nan"), "l_g_h: must be a finite number"),
        ("r_f_ohm", 0.0, "r_f_ohm: must be > 0"),
        ("r_g_ohm", -0.01, "r_g_ohm: must be > 0"),
        ("c_f_f", "20u", "c_f_f: must be a number, got '20u'"),
        ("pf", 1.2, "pf: must be in (0, 1], got 1.2"),
        ("l_th_range_h", [5e-4, 1e-4], "l_th_range_h: must be [min, max] with 0 <= min <= max"),
        ("r_th_range_ohm", [0.0], "r_th_range_ohm[1]: missing entry (the list is too short)"),
        ("bogus", 1.0, "bogus: unknown key 'bogus' (known: v_rms, f0_hz,"),
    ],
)
def test_bad_value_is_rejected_by_name(key: str, value: object, message: str) -> None:
    data = shipped()
    data[key] = value
    with pytest.raises(ParameterError) as error:
        parameters_from_dict(data, "system.yaml")
    assert message in str(error.value)
    assert str(error.value).startswith("system.yaml:")


def test_missing_key_and_bad_harmonic_are_named(tmp_path: Path) -> None:
    data = shipped()
    del data["v_dc"]
    with pytest.raises(ParameterError, match=r"v_dc: missing key"):
        parameters_from_dict(data)
    data = shipped()
    data["grid"]["harmonics"][9] = {"amplitude_pu": 0.01, "phase_rad": 0.0}
    with pytest.raises(ParameterError, match=r"grid\.harmonics\.9"):
        parameters_from_dict(data)
    file = tmp_path / "broken.yaml"
    file.write_text("l_f: [unclosed\n")
    with pytest.raises(ParameterError, match="not valid YAML"):
        load_parameters(file)
    with pytest.raises(ParameterError, match="cannot read"):
        load_parameters(tmp_path / "absent.yaml")


@pytest.mark.parametrize(
    ("call", "message"),
    [
        (lambda plant: plant.set_grid_impedance(-1e-4, 0.0), "'l_th' must be a finite value >= 0"),
        (lambda plant: plant.set_grid_impedance(float("nan"), 0.0), "'l_th' must be a finite value >= 0"),
        (lambda plant: plant.set_grid_impedance(0.0, -0.1), "'r_th' must be a finite value >= 0"),
        (lambda plant: plant.set_bridge_model("three-level"), "'bridge_model' must be one of"),
        (lambda plant: plant.set_trip_current(0.0), "'trip_current' must be a positive"),
        (lambda plant: plant.grid.set_scale(float("nan")), "'grid_voltage_scale' must be in [0, 2]"),
        (lambda plant: plant.grid.set_harmonic(5, 1.5, 0.0), "'harmonic_5_amplitude' must be in [0, 1]"),
    ],
)
def test_bad_run_time_parameters_are_rejected_by_name(call, message: str) -> None:
    plant = InverterPlant(load_parameters())
    with pytest.raises(ParameterError) as error:
        call(plant)
    assert message in str(error.value)
