"""The plant stamp of design and gains files: what makes an inverter, and files refused on another one."""

from __future__ import annotations

import re
from pathlib import Path

import pytest
import yaml

from hinf_controller.design_file import default_design_path, load_design, save_design
from inverter_plant import load_parameters
from inverter_plant.identity import (
    IDENTITY_KEYS,
    NoFileForSystem,
    PlantMismatch,
    check_made_for,
    plant_digest,
    plant_stamp,
)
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


OTHER_FILE = default_parameters_path().with_name("system_5kva_230v_50hz.yaml")
OTHER = load_parameters(OTHER_FILE)
PRESET_FILES = [("hinf", default_design_path), ("hinf_paper", default_design_path), *[
    (preset, default_gains_path) for preset in PR_PRESETS]]


@pytest.mark.parametrize(("preset", "find"), PRESET_FILES, ids=[p for p, _ in PRESET_FILES])
def test_a_preset_finds_its_file_per_inverter(tmp_path: Path, preset: str, find) -> None:
    table_i = Path(find(preset))
    # Table I: the package's own file, by name, by its system file, by a copy of it, by a profile of its sensors.
    copy = _system(tmp_path, "copy", TEXT)
    sensors = default_parameters_path().with_name("system_sensors_12bit.yaml")
    assert {Path(find(preset, s)) for s in (None, default_parameters_path(), copy, sensors, SHIPPED)} == {table_i}
    # The second shipped inverter: the folder beside its system file, found too from a copy (a run's system.yaml)
    # or its parameters; made for it, and refused on Table I in one line.
    own = Path(find(preset, OTHER_FILE))
    assert own == OTHER_FILE.with_suffix("") / table_i.name
    assert Path(find(preset, _system(tmp_path, "system", OTHER_FILE.read_text()))) == own
    assert Path(find(preset, OTHER)) == own
    load = load_design if preset.startswith("hinf") else load_gains
    assert load(own, plant=OTHER).plant == plant_stamp(OTHER)
    with pytest.raises(PlantMismatch) as refused:
        load(own, plant=SHIPPED)
    assert str(refused.value).count("\n") == 0 and "f_sw_hz 10000 (here 20000)" in str(refused.value)
    with pytest.raises(PlantMismatch, match="f_sw_hz 20000 \\(here 10000\\)"):
        load(table_i, plant=OTHER)
    # Another inverter's own file beside its system file wins; without one, one line says what to run.
    mine = _changed(tmp_path, "v_rms", "230.0")
    with pytest.raises(NoFileForSystem) as missing:
        find(preset, mine)
    message = str(missing.value)
    target = mine.with_suffix("") / table_i.name
    tool = {"hinf": "hinf_tune", "hinf_paper": "hinf_design"}.get(preset, "pr_design")
    assert message.count("\n") == 0 and f"(looked for {target}); make it: {tool} --system {mine}" in message
    target.parent.mkdir()
    target.write_text("anything")
    assert Path(find(preset, mine)) == target
