"""report.md, summary.json and figures for synthetic H-infinity and PR bags, and the console table."""

from __future__ import annotations

import json

import numpy as np
import pytest
from matplotlib import image

from gfvsi_tools.analysis import analyse_bag, build_report
from gfvsi_tools.analysis.synthetic import write_run_bag, write_scenario
from gfvsi_tools.analyze_cli import main
from inverter_plant import load_parameters

P = load_parameters()
W = 2 * np.pi * P.f0
PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"
REQUIRED = ("t_start", "t_end", "tracking_rms_a", "tracking_peak_a", "thd_pct", "tdd_pct", "p_w", "q_var",
            "settling_5pct_s", "tripped")


def _run(root, name, error_pct, controller, scenario=True):
    n = 6000  # 0.3 s: a 12-cycle window in the second segment
    t = np.arange(n) * P.ts
    amp = np.where(t < 0.05, 0.5, 1.0) * P.i_rated_peak
    i_ref = amp * np.sin(W * t)
    i_inv = i_ref * (1 - error_pct / 100) + 0.02 * P.i_rated_peak * np.sin(7 * W * t)
    run = root / name
    write_run_bag(run / "bag", i_inv=i_inv, v_pcc=np.sqrt(2) * P.v_rms * np.sin(W * t), i_ref=i_ref,
                  controller=controller, ts=P.ts)
    if scenario:
        write_scenario(run, {
            "duration_s": n * P.ts, "controller": "hinf" if controller == 0 else "pr",
            "initial": {"pll_refgen": {"p_ref": 5500.0, "q_ref": 0.0}, "inverter_plant": {"l_th": 0.0}},
            "events": [{"t_s": 0.05, "node": "pll_refgen", "parameter": "p_ref", "value": 11000.0}],
        })
    return run


def _check_png(path):
    assert path.read_bytes()[:8] == PNG_SIGNATURE
    pixels = image.imread(path)
    assert pixels.ndim == 3 and pixels.shape[0] > 100 and pixels.shape[1] > 100
    assert np.ptp(pixels) > 0  # not a blank canvas


@pytest.mark.slow
def test_report_for_two_bags(tmp_path):
    analyses = [analyse_bag(_run(tmp_path, "case3_hinf", 1.0, 0) / "bag"),
                analyse_bag(_run(tmp_path, "case3_pr", 8.0, 1) / "bag")]
    files = build_report(analyses, tmp_path / "out")
    summary = json.loads(files.summary_json.read_text())
    runs = {r["label"]: r for r in summary["runs"]}
    assert set(runs) == {"case3_hinf", "case3_pr"}
    assert runs["case3_hinf"]["controller"] == "hinf" and runs["case3_pr"]["controller"] == "pr"
    for run in runs.values():
        assert len(run["segments"]) == 2
        for segment in run["segments"]:
            assert all(key in segment for key in REQUIRED)
            assert all(key in summary["key_docs"]["segment"] for key in segment)
    # e = eps i_ref - 0.02 I_pk sin(7 w t) over 15 whole cycles: RMS = I_pk sqrt(eps^2 + 0.02^2) / sqrt(2).
    for label, eps in (("case3_hinf", 0.01), ("case3_pr", 0.08)):
        expected = P.i_rated_peak * np.hypot(eps, 0.02) / np.sqrt(2)
        assert abs(runs[label]["segments"][1]["tracking_rms_a"] - expected) < 1e-3 * expected
    # 2 % of 7th at rated current: the second segment (full load) has a compliant window with THD 2 %.
    seg1 = runs["case3_hinf"]["segments"][1]
    assert seg1["harmonic_windows"][-1]["iec_compliant"]
    assert abs(seg1["tdd_pct"] - 2.0) < 0.02

    report = files.report_md.read_text()
    assert len(files.figures) >= 7
    for figure in files.figures:
        _check_png(figure)
        assert f"]({figure.relative_to(tmp_path / 'out')})" in report
    assert (tmp_path / "out" / "figures" / "overlay.png") in files.figures
    assert "case3_pr" in files.console and "THD %" in files.console


@pytest.mark.slow
def test_figures_drawn_by_forked_processes_are_those_drawn_in_process_byte_for_byte(tmp_path):
    analyses = [analyse_bag(_run(tmp_path, "case3_hinf", 1.0, 0) / "bag"),
                analyse_bag(_run(tmp_path, "case3_pr", 8.0, 1) / "bag")]
    alone = build_report(analyses, tmp_path / "alone", jobs=1)
    forked = build_report(analyses, tmp_path / "forked", jobs=2)
    names = [f.relative_to(tmp_path / "alone") for f in alone.figures]
    assert names == [f.relative_to(tmp_path / "forked") for f in forked.figures] and len(names) >= 7
    assert all((tmp_path / "alone" / n).read_bytes() == (tmp_path / "forked" / n).read_bytes() for n in names)
    assert alone.summary_json.read_text() == forked.summary_json.read_text()  # figure paths are relative
    assert alone.report_md.read_text() == forked.report_md.read_text()


def test_cli_without_scenario_analyses_one_segment(tmp_path, capsys):
    run = _run(tmp_path, "bare", 1.0, 0, scenario=False)
    assert main([str(run), "--quiet"]) == 0
    summary = json.loads((run / "analysis" / "summary.json").read_text())
    (only,) = summary["runs"]
    assert len(only["segments"]) == 1 and only["segments"][0]["p_ref_w"] is None
    assert any("no scenario.yaml" in note for note in only["notes"])
    assert "bare" in capsys.readouterr().out


def test_a_run_off_its_design_box_is_named_in_the_report(tmp_path):
    # The same run twice: on the paper's box, and with L_Th at 4.6 mH from t = 0.05 s, outside the PR's design box
    # (L_Th <= 0.53 mH) but not the default H-infinity's (5 mH): only the PR run warns, once, at 0.05 s.
    runs = {}
    for controller, name in ((1, "pr"), (0, "hinf")):
        run = _run(tmp_path, f"weak_{name}", 2.0, controller, scenario=False)
        write_scenario(run, {
            "duration_s": 0.3, "controller": name,
            "initial": {"pll_refgen": {"p_ref": 5500.0, "q_ref": 0.0}, "inverter_plant": {"l_th": 1.0e-4}},
            "events": [{"t_s": 0.05, "node": "inverter_plant", "parameter": "l_th", "value": 4.6e-3}],
        })
        runs[name] = analyse_bag(run / "bag")
    (warning,) = runs["pr"].design_warnings
    assert (warning.t_s, warning.parameter, warning.value) == (0.05, "l_th", 4.6e-3)
    assert runs["hinf"].design_warnings == []
    files = build_report([runs["pr"], runs["hinf"]], tmp_path / "out")
    summary = {r["label"]: r for r in json.loads(files.summary_json.read_text())["runs"]}
    assert summary["weak_pr"]["design_warnings"] == [warning.message] and summary["weak_hinf"]["design_warnings"] == []
    report = files.report_md.read_text()
    assert report.count("**Off its design**") == 1 and "L_Th = 4.6 mH is outside the range pr was designed" in report
    assert f"weak_pr: warning: {warning.message}" in files.console
