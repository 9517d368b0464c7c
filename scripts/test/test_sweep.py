"""The sweep tool: SPEC validation, case expansion, resumption, the same rows on every engine, and the boundaries of
the shipped ``scr_boundary`` SPEC.

That the in-process loop the sweep runs equals the DDS graph step for step (within 1e-9 A) is
``test/test_weak_grid_graph.py``: case4 and case6 through real node processes against
:func:`gfvsi_tools.in_process.simulate_scenario`, the function every sweep run calls.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from gfvsi_interfaces.schema import PLANT_NODE
from gfvsi_tools.sweep import SpecError, SweepDirError, load_sweep, run_sweep
from gfvsi_tools.sweep.cli import main
from gfvsi_tools.sweep.evaluate import case_inputs, loop_figures
from gfvsi_tools.sweep.summary import boundaries
from hinf_controller.design.tune_cli import load_tuning

REPO = Path(__file__).resolve().parents[2]
SHIPPED = REPO / "scripts" / "sweeps"

# A short scenario (50 ms, no warm-up, a load step at 20 ms): a run costs some 30 ms, the loop figures 5 ms.
SCENARIO = """\
duration_s: 0.05
controller: hinf
initial:
  inverter_plant: {l_th: 1.0e-4, r_th: 0.0}
  pll_refgen: {p_ref: 10450.0, q_ref: 3434.75}
events:
  - {t_s: 0.02, node: inverter_plant, parameter: l_th, value: 5.3e-4}
  - {t_s: 0.03, node: pll_refgen, parameter: p_ref, value: 5000.0}
"""


def small_spec(tmp_path: Path, body: str) -> Path:
    (tmp_path / "short.yaml").write_text(SCENARIO)
    spec = tmp_path / "spec.yaml"
    spec.write_text("scenario: short.yaml\n" + body)
    return spec


GRID = """\
controllers: [hinf, pr]
grid:
  l_th: [1.0e-4, 3.0e-3]
monte_carlo:
  n: 2
  seed: 7
  draws: {c_f_scale: {uniform: [0.9, 1.1]}}
"""


def test_a_malformed_spec_lists_every_problem_with_its_line(tmp_path: Path) -> None:
    spec = small_spec(tmp_path, """\
controllers: [hinf, bogus]
grid:
  l_th: {start: 0.0, stop: 1.0e-2, num: 0}
  r_tth: [0.0]
monte_carlo:
  n: 10
  seed: -1
  draws: {c_f_scale: {uniform: [1.1, 0.9]}, l_f_scale: {normal: [1.0, 0.1], uniform: [0.9, 1.1]}}
""")
    with pytest.raises(SpecError) as caught:
        load_sweep(spec)
    lines = caught.value.problems
    print("\n".join(lines))
    expected = [(2, "controllers[1]: must be one of"), (4, "grid.l_th.num: must be in [1, 10000], got 0"),
                (5, "grid.r_tth: must be one of"), (8, "monte_carlo.seed: must be >= 0"),
                (9, "draws.c_f_scale: uniform: [low, high] needs low < high"),
                (9, "draws.l_f_scale: give exactly one of")]
    assert len(lines) == len(expected)
    for (line, text), problem in zip(expected, lines, strict=True):
        assert problem.startswith(f"{spec}:{line}: ") and text in problem


def test_values_outside_their_range_and_a_missing_scenario_are_reported_together(tmp_path: Path) -> None:
    spec = tmp_path / "spec.yaml"
    spec.write_text("scenario: nowhere.yaml\ncontrollers: [pr]\ngrid:\n  r_th: [0.0, -0.01]\n"
                    "  grid_frequency: [60.0, 2000.0]\n")
    with pytest.raises(SpecError) as caught:
        load_sweep(spec)
    lines = caught.value.problems
    assert len(lines) == 3
    assert lines[0].startswith(f"{spec}:1: scenario: no scenario file 'nowhere.yaml'")
    assert lines[1].startswith(f"{spec}:4: grid.r_th: values [-0.01] outside [0, inf) Ohm")
    assert lines[2].startswith(f"{spec}:5: grid.grid_frequency: values [2000.0] outside [1, 1000] Hz")


def test_cases_are_the_full_factorial_times_the_same_draws(tmp_path: Path) -> None:
    sweep = load_sweep(small_spec(tmp_path, GRID.replace("l_th: [1.0e-4, 3.0e-3]", "l_th: [1.0e-4, 3.0e-3]\n"
                                                                                    "  r_th: [0.0, 0.05, 0.1]")))
    assert len(sweep.cases) == 2 * 3 * 2
    assert [c.index for c in sweep.cases] == list(range(12))
    # the last axis varies fastest, the draws fastest of all; every grid point sees the same two draws
    assert [(c.values["l_th"], c.values["r_th"], c.draw) for c in sweep.cases[:4]] == [
        (1e-4, 0.0, 0), (1e-4, 0.0, 1), (1e-4, 0.05, 0), (1e-4, 0.05, 1)]
    draws = {c.draw: c.values["c_f_scale"] for c in sweep.cases}
    assert all(c.values["c_f_scale"] == draws[c.draw] for c in sweep.cases)
    expected = np.random.default_rng(7).uniform(0.9, 1.1, 2)
    assert [draws[0], draws[1]] == list(expected)
    # a swept l_th holds the grid: the scenario's l_th event is gone and the case's value is the initial one
    scenario, params, _ = case_inputs(sweep, "pr", sweep.cases[5].values)
    assert not [e for e in scenario.events if e.parameter in ("l_th", "r_th")]
    assert scenario.initial[PLANT_NODE] == {"l_th": 1e-4, "r_th": 0.1}
    assert params.c_f == sweep.params.c_f * draws[1]
    assert any("l_th is swept" in note and "1 event(s) at t = 0.02 s" in note for note in sweep.notes)


def test_an_interrupted_sweep_resumes_without_recomputing(tmp_path: Path) -> None:
    sweep = load_sweep(small_spec(tmp_path, GRID))
    first = run_sweep(sweep, tmp_path / "a", workers=1, progress=False)
    assert (first.computed, first.reused) == (8, 0)
    # As if interrupted while writing the fourth row: three whole lines and a cut one. The first row is marked so
    # that reading it back (not recomputing it) shows in the results.
    log = tmp_path / "b" / "cases.jsonl"
    log.parent.mkdir()
    (tmp_path / "b" / "sweep.json").write_text((tmp_path / "a" / "sweep.json").read_text())
    lines = (tmp_path / "a" / "cases.jsonl").read_text().splitlines(keepends=True)
    marked = json.loads(lines[0]) | {"rms_pct_max": -1.0}
    log.write_text(json.dumps(marked) + "\n" + "".join(lines[1:3]) + lines[3][:40])
    second = run_sweep(sweep, tmp_path / "b", workers=1, progress=False)
    assert (second.computed, second.reused) == (5, 3)
    assert second.rows[0] == marked
    assert json.dumps(second.rows[1:]) == json.dumps(first.rows[1:])
    assert len((tmp_path / "b" / "cases.jsonl").read_text().splitlines()) == 8
    # Another SPEC's directory is refused rather than mixed.
    other = load_sweep(small_spec(tmp_path, GRID.replace("seed: 7", "seed: 8")))
    with pytest.raises(SweepDirError, match="holds the runs of another sweep"):
        run_sweep(other, tmp_path / "b", workers=1, progress=False)


@pytest.mark.slow
def test_one_worker_two_workers_a_local_and_a_remote_dask_cluster_give_the_same_results(tmp_path: Path) -> None:
    spec = small_spec(tmp_path, GRID)
    for name, extra in (("one", ["--workers", "1"]), ("two", ["--workers", "2"]), ("dask", ["--dask-local", "2"])):
        assert main([str(spec), "--out", str(tmp_path / name), "--no-progress", *extra]) == 0
    # --dask ADDRESS: a scheduler and workers the sweep did not start (as on a cluster), reached by address
    from distributed import LocalCluster

    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster:
        address = cluster.scheduler_address
        assert main([str(spec), "--out", str(tmp_path / "remote"), "--no-progress", "--dask", address]) == 0
    one, two, dask, remote = (pd.read_parquet(tmp_path / name / "results.parquet")
                              for name in ("one", "two", "dask", "remote"))
    pd.testing.assert_frame_equal(one, two, check_exact=True)
    pd.testing.assert_frame_equal(one, dask, check_exact=True)
    pd.testing.assert_frame_equal(one, remote, check_exact=True)
    assert list(one.columns[:5]) == ["controller", "case", "draw", "l_th", "c_f_scale"]
    assert {"stable", "si_peak", "slowest_damping", "rms_pct_max", "tail_pct_max", "peak_error_a", "thd_pct_max",
            "tdd_pct_max", "tripped", "seg0_rms_pct", "seg1_tail_pct"} <= set(one.columns)
    assert "seg2_rms_pct" not in one  # the l_th event is replaced by the swept value: two segments, not three
    assert len(one) == 8 and list(one["controller"]) == ["hinf"] * 4 + ["pr"] * 4
    csv = pd.read_csv(tmp_path / "one" / "results.csv")
    assert list(csv.columns) == list(one.columns) and len(csv) == len(one)
    summary = json.loads((tmp_path / "one" / "summary.json").read_text())
    assert set(summary["results"]) == {"hinf", "pr"} and (tmp_path / "one" / "histograms.png").is_file()
    # PR with active damping is unstable at 3 mH (its boundary is 2.59 mH), the H-infinity design is not.
    assert [p["stable_fraction"] for p in summary["results"]["pr"]["grid_points"]] == [1.0, 0.0]
    assert [p["stable_fraction"] for p in summary["results"]["hinf"]["grid_points"]] == [1.0, 1.0]


def loop_frame(sweep, controller: str) -> pd.DataFrame:
    """The results columns that the boundaries read (the loop figures), without the time-domain runs."""
    return pd.DataFrame([{"controller": controller, "case": case.index, **case.values,
                          **loop_figures(sweep, controller, case.values)} for case in sweep.cases])


def test_the_pr_boundary_along_l_th_of_the_shipped_spec() -> None:
    # Measured by hand on the loop (issue 15): PR with active damping loses stability at L_Th = 2.59 mH.
    sweep = load_sweep(SHIPPED / "scr_boundary.yaml")
    found = boundaries(sweep, loop_frame(sweep, "pr"), "pr")["l_th"]
    assert [entry["at"]["r_th"] for entry in found] == sweep.axes["r_th"]
    for entry in found:
        print(f"PR at R_Th = {entry['at']['r_th']} Ohm: unstable from L_Th = {entry['boundary'] * 1e3:.4f} mH "
              f"(SCR {entry['boundary_scr']:.2f})")
        assert entry["last_stable"] < entry["boundary"] <= entry["first_unstable"]
        assert 2.4e-3 < entry["boundary"] < 2.8e-3
        # the bisection ends on the boundary: stable just below it, unstable just above
        below, above = (loop_figures(sweep, "pr", entry["at"] | {"l_th": entry["boundary"] * f})["stable"]
                        for f in (1 - 1e-4, 1 + 1e-4))
        assert below and not above


def test_every_hinf_case_in_its_design_box_is_stable() -> None:
    tuning = load_tuning()
    box_l, box_r = max(tuning.l_th_box), max(tuning.r_th_box)
    sweep = load_sweep(SHIPPED / "scr_boundary.yaml")
    inside = [c for c in sweep.cases if c.values["l_th"] <= box_l and c.values["r_th"] <= box_r]
    assert len(inside) == 21 * 5  # 0 to 5 mH in 0.25 mH steps, five R_Th
    for case in inside:
        figures = loop_figures(sweep, "hinf", case.values)
        assert figures["stable"] and figures["slowest_damping"] > 0.0 and math.isfinite(figures["si_peak"]), case



def test_a_folder_of_no_sweep_or_with_foreign_rows_is_refused_in_one_line_and_left_as_it_is(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    spec = small_spec(tmp_path, GRID)
    sweep = load_sweep(spec)
    first = run_sweep(sweep, tmp_path / "a", workers=1, progress=False)
    rows = (tmp_path / "a" / "cases.jsonl").read_text().splitlines(keepends=True)
    # cases.jsonl and no sweep.json: rows of an unknown sweep were reused (another SPEC's l_th in the results).
    (tmp_path / "b").mkdir()
    (tmp_path / "b" / "cases.jsonl").write_text("".join(rows))
    assert main([str(spec), "--out", str(tmp_path / "b"), "--no-progress"]) == 2
    err = capsys.readouterr().err
    assert "holds files already (cases.jsonl)" in err and len(err.splitlines()) == 1
    # This SPEC's state, but rows that are not its runs: a foreign file (KeyError 'tripped' before), another
    # SPEC's case values, a line in the middle that is not JSON. Each is named by its line; nothing is rewritten.
    foreign = {"short": json.dumps({"controller": "hinf", "case": 0}) + "\n",
               "values": json.dumps(json.loads(rows[1]) | {"l_th": 2.0e-4}) + "\n",
               "garbage": "not json\n"}
    for name, line in foreign.items():
        out = tmp_path / name
        out.mkdir()
        (out / "sweep.json").write_text((tmp_path / "a" / "sweep.json").read_text())
        text = rows[0] + line + rows[2]
        (out / "cases.jsonl").write_text(text)
        assert main([str(spec), "--out", str(out), "--no-progress", "--workers", "1"]) == 2
        err = capsys.readouterr().err
        assert f"{out / 'cases.jsonl'}:2: not a run of this sweep" in err and len(err.splitlines()) == 1, err
        assert {"short": "lacks the column(s)", "values": "l_th = 0.0002 (the SPEC's: ",
                "garbage": "not a JSON object"}[name] in err
        assert (out / "cases.jsonl").read_text() == text
        assert not (out / "results.csv").exists()
    assert first.rows


def test_a_sweep_folder_in_use_is_refused(tmp_path: Path) -> None:
    from gfvsi_common.outdir import claim_output_dir

    sweep = load_sweep(small_spec(tmp_path, GRID))
    with claim_output_dir(tmp_path / "out", "another"), pytest.raises(SweepDirError, match="is in use by another"):
        run_sweep(sweep, tmp_path / "out", workers=1, progress=False)


def test_a_repeating_axis_or_a_duration_that_cuts_an_event_is_refused(tmp_path: Path) -> None:
    spec = small_spec(tmp_path, "controllers: [pr]\ngrid:\n  r_th: {start: 1.0e-3, stop: 1.0e-3, num: 3}\n")
    with pytest.raises(SpecError) as caught:  # three identical cases, which the list form refuses
        load_sweep(spec)
    [line] = caught.value.problems
    assert line.startswith(f"{spec}:4: grid.r_th: ") and "repeats a value" in line
    spec = small_spec(tmp_path, "controllers: [pr]\nduration_s: 0.025\ngrid:\n  r_th: [0.0]\n")
    with pytest.raises(SpecError) as caught:  # the event at 0.03 s was dropped without a word
        load_sweep(spec)
    [line] = caught.value.problems
    # The l_th event at 0.02 s is in the run; p_ref's at 0.03 s is not.
    assert line.startswith(f"{spec}:3: duration_s: 0.025 s ends the run before the scenario's event(s) at t = "
                           "0.03 s (p_ref)")
    sweep = load_sweep(small_spec(tmp_path, "controllers: [pr]\nduration_s: 0.031\ngrid:\n"
                                            "  r_th: {start: 1.0e-3, stop: 1.0e-3, num: 1}\n"))
    assert len(sweep.cases) == 1

@pytest.mark.slow
def test_ctrl_c_keeps_the_finished_runs_and_the_rerun_continues(tmp_path: Path) -> None:
    import signal
    import subprocess
    import sys
    import time

    spec = small_spec(tmp_path, GRID.replace("n: 2", "n: 5"))
    (tmp_path / "short.yaml").write_text(SCENARIO.replace("duration_s: 0.05", "duration_s: 0.5"))  # ~0.2 s a run
    out = tmp_path / "out"
    command = [sys.executable, "-m", "gfvsi_tools.sweep.cli", str(spec), "--out", str(out), "--workers", "1",
               "--no-progress", "--no-figures"]
    process = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    log = out / "cases.jsonl"
    deadline = time.monotonic() + 120.0
    while not (log.exists() and len(log.read_text().splitlines()) >= 3) and time.monotonic() < deadline:
        time.sleep(0.02)
    process.send_signal(signal.SIGINT)
    _, stderr = process.communicate(timeout=60)
    assert process.returncode == 130, stderr
    saved = len(log.read_text().splitlines())
    assert 3 <= saved < 20 and f"interrupted, {saved} of 20 runs saved" in stderr
    rerun = subprocess.run(command, capture_output=True, text=True, timeout=300, check=False)
    assert rerun.returncode == 0, rerun.stderr
    assert f"{20 - saved} runs computed, {saved} reused" in rerun.stdout
    assert len(pd.read_parquet(out / "results.parquet")) == 20
