"""Design-file round trip (bit for bit) and rejection of each malformed case with its reason."""

from __future__ import annotations

from pathlib import Path

import control
import numpy as np
import pytest
import yaml

from hinf_controller.design_file import Design, DesignFileError, load_design, save_design
from inverter_plant import load_parameters

TS = load_parameters().ts


def lead_design() -> Design:
    """A discretised lead compensator with a 60 Hz resonator: awkward binary fractions in every entry."""
    lead = control.tf([1.0 / 3000.0, 1.0], [1.0 / 30000.0, 1.0]) * 7.3
    resonant = control.tf([2.0 * 5.0 * 250.0, 0.0], [1.0, 10.0, (2 * np.pi * 60.0) ** 2])
    system = control.sample_system(control.ss(lead + resonant), TS, method="tustin", prewarp_frequency=2 * np.pi * 60)
    return Design.from_statespace(system, {"source": "test lead + resonator", "gamma": 0.63})


def write(path, **changes):
    design = lead_design()
    data = {"ts": design.ts, "a": design.a.tolist(), "b": design.b.tolist(), "c": design.c.tolist(),
            "d": design.d.tolist(), "provenance": {}}
    data.update(changes)
    for key in [k for k, v in changes.items() if v is None]:
        del data[key]
    path.write_text(yaml.safe_dump(data))
    return path


def test_round_trip_is_bit_for_bit(tmp_path):
    design = lead_design()
    loaded = load_design(save_design(tmp_path / "sub" / "design.yaml", design), expected_ts=TS)
    for key in ("a", "b", "c", "d"):
        original, back = getattr(design, key), getattr(loaded, key)
        assert back.shape == original.shape
        assert back.tobytes() == original.tobytes()  # bit for bit, not approximately
    assert loaded.ts == design.ts
    assert loaded.provenance == design.provenance


@pytest.mark.parametrize(
    ("content", "reason"),
    [
        ("ts: [unclosed", "not valid YAML"),
        ("- just\n- a list\n", "expected a mapping"),
    ],
)
def test_unreadable_content_is_rejected(tmp_path, content, reason):
    path = tmp_path / "design.yaml"
    path.write_text(content)
    with pytest.raises(DesignFileError, match=reason):
        load_design(path)


def test_missing_file_is_rejected(tmp_path):
    with pytest.raises(DesignFileError, match="cannot read the design file"):
        load_design(tmp_path / "absent.yaml")


@pytest.mark.parametrize(
    ("changes", "reason"),
    [
        ({"c": None}, "c: missing key"),
        ({"a": [[float("nan"), 0.0], [0.0, 0.5]]}, r"a\[0\]\[0\]: must be a finite number, got nan"),
        ({"d": [[float("inf")]]}, r"d\[0\]\[0\]: must be a finite number, got inf"),
        ({"b": [[1.0], [2.0], [3.0], [4.0]]}, "'b' is 4x1, expected 3x1"),
        ({"d": [[1.0, 2.0]]}, "'d' is 1x2, expected 1x1"),
        ({"ts": 1e-4}, "plant's control period"),
        ({"ts": -5e-5}, "ts: must be > 0"),
        ({"a": [[1.0, "x"]]}, r"a\[0\]\[1\]: must be a number, got 'x'"),
    ],
)
def test_malformed_design_is_rejected_with_its_reason(tmp_path, changes, reason):
    with pytest.raises(DesignFileError, match=reason):
        load_design(write(tmp_path / "design.yaml", **changes), expected_ts=TS)


def test_a_schedule_round_trips_and_a_bad_one_is_named(tmp_path):
    """The shipped default's schedule (settings and the weak-grid matrices) survives save/load bit for bit; a
    weak-grid matrix of the wrong shape or thresholds the wrong way round are refused with the key."""
    from hinf_controller.design_file import default_design_path

    shipped = load_design(default_design_path("hinf"))
    again = load_design(save_design(tmp_path / "again.yaml", shipped, header="what it is\nhow to rebuild it"))
    assert (tmp_path / "again.yaml").read_text().startswith("# what it is\n# how to rebuild it\nts: ")
    assert again.schedule.settings == shipped.schedule.settings
    for key in ("a", "b", "c", "d"):
        assert np.array_equal(getattr(again.schedule, key), getattr(shipped.schedule, key)), key
    document = yaml.safe_load((tmp_path / "again.yaml").read_text())
    document["schedule"]["weak_grid"]["c"] = [row[:-1] for row in document["schedule"]["weak_grid"]["c"]]
    document["schedule"]["stiff_below_h"] = 2.0 * document["schedule"]["weak_from_h"]
    (tmp_path / "bad.yaml").write_text(yaml.safe_dump(document))
    with pytest.raises(DesignFileError) as error:
        load_design(tmp_path / "bad.yaml")
    assert "stiff_below_h" in str(error.value)
    document["schedule"]["stiff_below_h"] = document["schedule"]["weak_from_h"]
    (tmp_path / "bad.yaml").write_text(yaml.safe_dump(document))
    with pytest.raises(DesignFileError, match=r"schedule\.weak_grid\.c"):
        load_design(tmp_path / "bad.yaml")
    # a probe on a harmonic (480 Hz, the 8th) cannot be told from the grid emf: refused at load, naming the file
    shipped_document = yaml.safe_load((tmp_path / "again.yaml").read_text())
    shipped_document["schedule"]["probe"]["frequency_hz"] = 480.0
    (tmp_path / "probe.yaml").write_text(yaml.safe_dump(shipped_document))
    with pytest.raises(DesignFileError, match=r"probe\.yaml: schedule\.probe: .*between harmonics"):
        load_design(tmp_path / "probe.yaml")


def test_the_probe_follows_the_plant_and_one_for_another_grid_frequency_is_refused(tmp_path):
    """A probe without f0_hz and frequency_hz is resolved from the plant (Table I: 60 Hz, 500 Hz, what the shipped
    file writes); a stamp-less file whose probe names 60 Hz is refused on a 50 Hz plant with one line."""
    from hinf_controller.design_file import default_design_path
    from inverter_plant import load_parameters
    from inverter_plant.parameters import default_parameters_path

    document = yaml.safe_load(Path(default_design_path("hinf")).read_text())
    shipped = load_design(default_design_path("hinf")).schedule.settings.probe
    for key in ("f0_hz", "frequency_hz"):
        del document["schedule"]["probe"][key]
    (tmp_path / "derived.yaml").write_text(yaml.safe_dump(document))
    for plant in (None, load_parameters()):  # from the stamp, or from the system it is loaded for
        assert load_design(tmp_path / "derived.yaml", plant=plant).schedule.settings.probe == shipped
    system = yaml.safe_load(Path(default_parameters_path()).read_text()) | {"f0_hz": 50.0}
    (tmp_path / "system_50hz.yaml").write_text(yaml.safe_dump(system))
    document = yaml.safe_load(Path(default_design_path("hinf")).read_text())
    del document["plant"]
    (tmp_path / "unstamped.yaml").write_text(yaml.safe_dump(document))
    with pytest.raises(DesignFileError, match=r"unstamped\.yaml: schedule\.probe: f0_hz is 60 Hz but the plant's "
                                              r"grid is 50 Hz"):
        load_design(tmp_path / "unstamped.yaml", plant=load_parameters(tmp_path / "system_50hz.yaml"))
    del document["schedule"]["probe"]["f0_hz"]
    (tmp_path / "nothing.yaml").write_text(yaml.safe_dump(document))
    with pytest.raises(DesignFileError, match="no f0_hz and the file records no plant"):
        load_design(tmp_path / "nothing.yaml")
