"""config/pll.yaml loading and validation; the PI design rule and its bandwidth guard."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import control
import pytest
import yaml

from inverter_plant import ParameterError
from pll_refgen import PllSettings, RefgenConfig, SogiPll, design_pi_gains, load_config
from pll_refgen.config import default_config_path


def shipped() -> dict[str, Any]:
    data = yaml.safe_load(default_config_path().read_text())
    assert isinstance(data, dict)
    return data


def write(tmp_path: Path, data: dict[str, Any]) -> Path:
    path = tmp_path / "pll.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


def test_shipped_file_equals_code_defaults() -> None:
    assert load_config() == RefgenConfig()


@pytest.mark.parametrize(
    ("section", "key", "value"),
    [
        ("pll", "damping", -1.0),
        ("pll", "settling_time_s", 0.0),
        ("pll", "v_floor_pu", 1.5),
        ("pll", "f_max_pu", 0.9),
        ("pll", "k", "fast"),
        ("reference", "current_limit_pu", math.nan),
        ("reference", "v_floor_pu", 0.0),
    ],
)
def test_bad_value_rejected_by_name(tmp_path: Path, section: str, key: str, value: Any) -> None:
    data = shipped()
    data[section][key] = value
    with pytest.raises(ParameterError, match=rf"{section}\.{key}: must be "):
        load_config(write(tmp_path, data))


def test_unknown_and_missing_keys_named(tmp_path: Path) -> None:
    data = shipped()
    data["pll"]["gain"] = 2.0
    with pytest.raises(ParameterError, match=r"pll\.gain"):
        load_config(write(tmp_path, data))
    data = shipped()
    del data["reference"]["v_floor_pu"]
    with pytest.raises(ParameterError, match=r"reference\.v_floor_pu: missing key"):
        load_config(write(tmp_path, data))


def test_from_settings_uses_the_file(tmp_path: Path) -> None:
    data = shipped()
    data["pll"]["settling_time_s"] = 0.08
    pll = SogiPll.from_settings(load_config(write(tmp_path, data)).pll, ts=5e-5, f_nominal=60.0, v_nominal=240.0)
    assert pll.gains == design_pi_gains(0.08, PllSettings().damping)


@pytest.mark.parametrize(("settling_time", "damping"), [(0.05, 1.0), (0.06, 0.707), (0.1, 0.5)])
def test_design_rule_places_poles(settling_time: float, damping: float) -> None:
    """Loop theta_hat = (kp + ki/s)/s (theta - theta_hat): the closed-loop poles have the requested damping and
    the real part -4/t_s of the 2 % settling-time rule."""
    gains = design_pi_gains(settling_time, damping)
    loop = control.tf([gains.kp, gains.ki], [1.0, 0.0, 0.0])
    closed = control.feedback(loop, 1)
    omega_n, zeta, poles = control.damp(closed, doprint=False)
    assert omega_n == pytest.approx([gains.omega_n] * 2, rel=1e-9)
    assert zeta == pytest.approx([damping, damping], rel=1e-9)
    assert poles.real == pytest.approx([-4.0 / settling_time] * 2, rel=1e-9)


def test_pll_faster_than_sogi_rejected() -> None:
    # k w0 / 2 = 267 rad/s at 60 Hz; with the separation factor 2 the PLL rate 4/t_s may be at most 133 rad/s.
    with pytest.raises(ValueError, match=r"settling_time >= 0\.03"):
        SogiPll(ts=5e-5, f_nominal=60.0, v_nominal=240.0, settling_time=0.02)
    SogiPll(ts=5e-5, f_nominal=60.0, v_nominal=240.0, settling_time=0.031)
