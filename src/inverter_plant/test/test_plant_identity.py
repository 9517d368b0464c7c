"""The plant stamp of design and gains files: what makes an inverter, and files refused on another one."""

from __future__ import annotations

import re
from pathlib import Path

import pytest
import yaml

from hinf_controller.design_file import default_design_path, load_design, save_design
from inverter_plant import load_parameters
from inverter_plant.identity import IDENTITY_KEYS, PlantMismatch, check_made_for, plant_digest, plant_stamp
from inverter_plant.parameters import default_parameters_path
from pr_baseline.gains import PRESETS as PR_PRESETS
from pr_baseline.gains import default_gains_path, load_gains

SHIPPED = load_parameters()
TEXT = default_parameters_path().read_text()


def _system(tmp_path: Path, name: str, text: str) -> Path:
    path = tmp_path / f"{name}.yaml"
    path.write_text(text)
    return path


def _changed(tmp_path: Path, key: str, value: str) -> Path:
    text, count = re.subn(rf"^{key}:[^#\n]*", f"{key}: {value} ", TEXT, flags=re.MULTILINE)
    assert count == 1, key
    return _system(tmp_path, key, text)


def test_the_digest_is_of_the_values_not_of_the_file_text(tmp_path: Path) -> None:
    # Comments gone, keys reordered, 0.002 spelt 2.0e-3: the same inverter.
    data = yaml.safe_load(TEXT)
    reordered = yaml.safe_dump(dict(reversed(list(data.items()))), sort_keys=False).replace("0.002", "2.0e-3")
    assert plant_digest(load_parameters(_system(tmp_path, "same", reordered))) == plant_digest(SHIPPED)


@pytest.mark.parametrize("key", ["f_sw_hz", "f0_hz", "v_rms", "s_rated", "v_dc", "l_f_h", "c_f_f", "l_g_h",
                                 "r_f_ohm", "r_g_ohm"])
def test_every_inverter_value_changes_the_digest_and_is_named_when_a_file_is_refused(tmp_path: Path,
                                                                                   key: str) -> None:
    value = float(yaml.safe_load(TEXT)[key]) * 1.001
    other = load_parameters(_changed(tmp_path, key, repr(value)))
    assert plant_digest(other) != plant_digest(SHIPPED)
    with pytest.raises(PlantMismatch, match=rf"^f\.yaml was made for another inverter: {key} "):
        check_made_for(plant_stamp(SHIPPED), other, "f.yaml")
    assert set(IDENTITY_KEYS) >= {key}


@pytest.mark.parametrize(("key", "value"), [("l_th_range_h", "[0.0, 4.6e-3]"), ("trip_current_pu", "3.0"),
                                            ("pf", "0.9")])
def test_the_grid_box_the_protection_and_the_power_factor_are_not_the_inverters(tmp_path: Path, key: str,
                                                                                value: str) -> None:
    assert check_made_for(plant_stamp(SHIPPED), load_parameters(_changed(tmp_path, key, value)), "f.yaml") is None


def test_a_file_without_a_stamp_is_said_to_be_unchecked() -> None:
    note = check_made_for(None, SHIPPED, "mine.yaml")
    assert note is not None and note.startswith("mine.yaml records no plant")


def test_every_shipped_design_and_gains_file_is_stamped_for_the_shipped_system() -> None:
    for preset in ("hinf", "hinf_paper"):
        assert load_design(default_design_path(preset), plant=SHIPPED).plant == plant_stamp(SHIPPED)
    for preset in PR_PRESETS:
        assert load_gains(default_gains_path(preset), plant=SHIPPED).plant == plant_stamp(SHIPPED)


def test_a_design_and_gains_of_one_inverter_are_refused_on_another_in_one_line(tmp_path: Path) -> None:
    other = load_parameters(_changed(tmp_path, "f0_hz", "50.0"))
    with pytest.raises(PlantMismatch) as refused:
        load_design(default_design_path("hinf"), plant=other)
    assert str(refused.value).count("\n") == 0 and "f0_hz 60 (here 50)" in str(refused.value)
    with pytest.raises(PlantMismatch, match=r"f0_hz 60 \(here 50\)"):
        load_gains(default_gains_path("pr"), plant=other)
    # The stamp survives a save and a load, and a digest edited by hand is refused too.
    design = load_design(default_design_path("hinf_paper"))
    saved = save_design(tmp_path / "design.yaml", design)
    assert load_design(saved, plant=SHIPPED).plant == design.plant
    saved.write_text(saved.read_text().replace(plant_digest(SHIPPED), "0123456789abcdef"))
    with pytest.raises(PlantMismatch, match="digest '0123456789abcdef'"):
        load_design(saved, plant=SHIPPED)
