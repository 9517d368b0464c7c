"""The controller registry: rows that disagree are refused naming both, entry points that name no preset or cannot
load are named, and the sensed/ground-truth split covers the measurement record exactly."""

from __future__ import annotations

import dataclasses
from importlib import metadata
from pathlib import Path

import pytest

from gfvsi_common import registry
from gfvsi_common.controller import GroundTruth, Sensed
from gfvsi_common.registry import ControllerPreset, NodeOption, RegistryError, check
from gfvsi_interfaces.schema import Measurement


def _unused(*_args: object, **_kwargs: object) -> None:
    raise AssertionError("check() builds nothing")


ROW = ControllerPreset("mine", 40, "my_controller", _unused, lambda _params: Path("mine.yaml"),  # type: ignore[arg-type]
                       lambda _file, _params: None)


def test_the_measurement_is_split_into_what_a_controller_senses_and_the_simulations_truth() -> None:
    sensed = set(Sensed._fields) - {"i_ref"}  # the reference comes from pll_refgen, not the plant
    assert sensed.isdisjoint(GroundTruth._fields)
    assert sensed | set(GroundTruth._fields) == set(Measurement._fields)
    sample = Measurement(3, 1.5e-4, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, True)
    assert Sensed.of(sample, 8.0) == Sensed(3, 1.5e-4, 1.0, 2.0, 3.0, 4.0, 8.0)
    assert GroundTruth.of(sample) == GroundTruth(5.0, 6.0, 7.0, True)


def test_consistent_rows_come_back_in_name_order() -> None:
    other = dataclasses.replace(ROW, name="another", command_id=41)
    assert list(check([("a", ROW), ("b", other)])) == ["another", "mine"]


@pytest.mark.parametrize(("change", "problem"), [
    ({"command_id": 40, "name": "twin"}, "preset 'twin' has command id 40, which 'mine' (first) has already"),
    ({"command_id": 41}, "preset name 'mine' is registered twice: by first and second"),
    ({"command_id": 41, "name": "twin", "file_parameter": "tuning_file"},
     "preset 'twin' runs on node 'my_controller' with the parameters ['tuning_file'], but 'mine' (first) declares "
     "['file'] there"),
    ({"command_id": 41, "name": "twin", "options": (NodeOption("speed", "fast", "how fast"),)},
     "with the parameters ['file', 'speed'], but 'mine' (first) declares ['file'] there"),
])
def test_rows_that_disagree_are_refused_naming_both(change: dict[str, object], problem: str) -> None:
    with pytest.raises(RegistryError) as error:
        check([("first", ROW), ("second", dataclasses.replace(ROW, **change))])  # type: ignore[arg-type]
    assert problem in str(error.value)


@pytest.mark.parametrize(("change", "problem"), [
    ({"name": "my-preset"}, "name 'my-preset' is not a ROS name"),
    ({"node": "inverter_plant"}, "names node 'inverter_plant', one of the graph's other nodes"),
    ({"file_parameter": "active"}, "declares ['active'], which the controller node has already"),
    ({"command_id": -1}, "command_id must be an integer >= 0, got -1"),
    ({"command_id": 2.5}, "command_id must be an integer >= 0, got 2.5"),
    ({"options": (NodeOption("speed", "warp", "how fast", ("fast", "slow")),)},
     "option 'speed' defaults to 'warp', not one of ['fast', 'slow']"),
])
def test_a_row_that_cannot_run_is_refused(change: dict[str, object], problem: str) -> None:
    with pytest.raises(RegistryError, match="inconsistent") as error:
        check([("here", dataclasses.replace(ROW, **change))])  # type: ignore[arg-type]
    assert problem in str(error.value)


@pytest.mark.parametrize(("value", "problem"), [
    ("no_such_module_anywhere:PRESETS", "cannot be loaded: ModuleNotFoundError"),
    ("gfvsi_common.registry:ENTRY_POINT_GROUP", "must name a ControllerPreset or a sequence of them, got str"),
])
def test_an_entry_point_that_names_no_preset_is_named(monkeypatch: pytest.MonkeyPatch, value: str,
                                                      problem: str) -> None:
    point = metadata.EntryPoint("broken", value, registry.ENTRY_POINT_GROUP)
    monkeypatch.setattr(metadata, "entry_points", lambda group: [point] if group == registry.ENTRY_POINT_GROUP else [])
    registry.presets.cache_clear()
    try:
        with pytest.raises(RegistryError, match=f"entry point 'broken = {value}'") as error:
            registry.presets()
        assert problem in str(error.value)
    finally:
        registry.presets.cache_clear()


def test_an_unknown_preset_is_named_with_the_known_ones() -> None:
    with pytest.raises(RegistryError, match=r"unknown controller preset 'lqr'; presets are \[") as error:
        registry.preset("lqr")
    assert all(name in str(error.value) for name in registry.presets())
