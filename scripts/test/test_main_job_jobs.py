"""``make run --jobs N``: graphs side by side give the bags a sequential run gives."""

from __future__ import annotations

import pytest
import yaml

from gfvsi_tools.analysis.bag_reader import read_topics
from gfvsi_tools.main_job import RunJob, main, run_jobs

#: A short CASE-3: 20 ms of warm-up, the L_Th jump at 10 ms and a load step at 20 ms (1 400 steps).
SCENARIO = {"duration_s": 0.05, "controller": "hinf", "warmup_s": 0.02,
            "initial": {"inverter_plant": {"l_th": 1.0e-4, "r_th": 0.0}, "pll_refgen": {"p_ref": 10450.0}},
            "events": [{"t_s": 0.01, "node": "inverter_plant", "parameter": "l_th", "value": 5.3e-4},
                       {"t_s": 0.02, "node": "pll_refgen", "parameter": "p_ref", "value": 15675.0}]}


def _messages(run_dir):
    """Every recorded message but the log lines (their stamps are the nodes' wall clock): bag time and values."""
    topics = read_topics(run_dir / "bag", lambda recorded: set(recorded) - {"/rosout"})
    return {name: (topic.log_time_ns.tolist(), None if topic.values is None else topic.values.tobytes(),
                   [repr(m) for m in topic.messages or []]) for name, topic in topics.items()}


@pytest.mark.graph
def test_runs_side_by_side_record_the_bags_of_runs_one_at_a_time(tmp_path):
    scenario = tmp_path / "short.yaml"
    scenario.write_text(yaml.safe_dump(SCENARIO))
    jobs = {mode: [RunJob("short", preset, tmp_path / mode / f"short-{preset}", scenario) for preset in ("hinf", "pr")]
            for mode in ("sequential", "parallel")}
    sequential = run_jobs(jobs["sequential"], 1, bar=False)
    parallel = run_jobs(jobs["parallel"], 2, bar=False)
    for one, other in zip(sequential, parallel, strict=True):
        assert one.error is None and other.error is None
        assert one.steps == other.steps == 1400
        recorded = _messages(one.job.out)
        assert {"/inverter/measurement", "/inverter/current_reference", "/inverter/voltage_command"} <= set(recorded)
        assert recorded == _messages(other.job.out)
        assert one.console == other.console  # the same analysis, to the printed digit
        assert (other.job.out / "analysis" / "report.md").is_file()
    assert sequential[0].analysis.controller == "hinf" and sequential[1].analysis.controller == "pr"


def test_jobs_must_be_positive(capsys):
    with pytest.raises(SystemExit) as exit_info:
        main(["--jobs", "0"])
    assert exit_info.value.code == 2
    assert "--jobs must be at least 1, got 0" in capsys.readouterr().err
