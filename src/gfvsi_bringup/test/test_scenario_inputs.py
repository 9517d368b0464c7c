"""Bad scenario files (under data/scenarios) are refused with file, line and reason, never a traceback; integers
where the nodes take doubles are accepted as doubles, so a file that validates is not rejected by a node later."""

from __future__ import annotations

from pathlib import Path

import pytest

from gfvsi_bringup.runner import main
from gfvsi_bringup.scenario import ScenarioError
from gfvsi_bringup.scenario_file import load_scenario_file

DATA = Path(__file__).resolve().parent / "data" / "scenarios"

REFUSED = {
    "at_duration.yaml": ":6: events[0].t_s: 0.05 s is beyond the duration (0.05 s): the run ends before it acts",
    "dup_key.yaml": ":6: key 't_s' appears again (first at line 6)",
    "harmonic_3.yaml": ":6: events[0]: unknown parameter 'inverter_plant.harmonic_3'",
    "harmonic_4_amplitude.yaml": ":6: events[0]: unknown parameter 'inverter_plant.harmonic_4_amplitude'",
    "harmonic_x_amplitude.yaml": ":6: events[0]: unknown parameter 'inverter_plant.harmonic_x_amplitude'",
    "inactive_only.yaml": ":6: events[0]: after this change 0 controllers are active",
    "nonutf8.yaml": ": the scenario is not UTF-8 text (byte 34); save it as UTF-8",
}


@pytest.mark.parametrize("name", sorted(REFUSED))
def test_a_bad_file_is_refused_naming_file_line_and_reason(name: str, capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(ScenarioError) as refused:
        load_scenario_file(DATA / name)
    assert f"{DATA / name}{REFUSED[name]}" in str(refused.value)
    assert main([str(DATA / name), "--out", "/nonexistent/never-created"]) == 2
    err = capsys.readouterr().err
    assert REFUSED[name] in err and "Traceback" not in err


def test_integers_for_doubles_are_taken_as_doubles() -> None:
    initial = load_scenario_file(DATA / "int_initial.yaml").initial
    assert initial["inverter_plant"]["l_th"] == 0.0 and type(initial["inverter_plant"]["l_th"]) is float
    [event] = load_scenario_file(DATA / "int_p_ref.yaml").events
    assert event.value == 5000.0 and type(event.value) is float
