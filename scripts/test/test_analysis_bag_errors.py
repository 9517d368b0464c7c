"""Malformed bags are refused with their reason; fields are found by label and matched by step."""

from __future__ import annotations

import numpy as np
import pytest

from gfvsi_tools.analysis import BagFormatError, read_run
from gfvsi_tools.analysis.bag_reader import COMMAND, KNOWN_FIELDS, MEASUREMENT, REFERENCE
from gfvsi_tools.analysis.synthetic import write_topics
from gfvsi_tools.analyze_cli import main

N = 50


def _table(topic, labels=None, rows=N):
    labels = labels or KNOWN_FIELDS[topic]
    values = np.zeros((rows, len(labels)))
    values[:, 0] = np.arange(rows)
    values[:, 1] = np.arange(rows) * 50e-6
    for j in range(2, len(labels)):
        values[:, j] = 100 * j + np.arange(rows)
    return ",".join(labels), values


def test_missing_topic_is_named(tmp_path):
    bag = write_topics(tmp_path / "bag", {MEASUREMENT: _table(MEASUREMENT)})
    with pytest.raises(BagFormatError, match=r"missing topic\(s\) /inverter/current_reference"):
        read_run(bag)


def test_unknown_label_is_named(tmp_path):
    labels = (*KNOWN_FIELDS[MEASUREMENT], "i_foo")
    bag = write_topics(tmp_path / "bag", {MEASUREMENT: _table(MEASUREMENT, labels), REFERENCE: _table(REFERENCE)})
    with pytest.raises(BagFormatError, match=r"unknown label\(s\) 'i_foo'"):
        read_run(bag)


def test_lacking_needed_label_is_named(tmp_path):
    labels = tuple(x for x in KNOWN_FIELDS[REFERENCE] if x != "i_ref")
    bag = write_topics(tmp_path / "bag", {MEASUREMENT: _table(MEASUREMENT), REFERENCE: _table(REFERENCE, labels)})
    with pytest.raises(BagFormatError, match=r"/inverter/current_reference .* lacks needed label\(s\) i_ref"):
        read_run(bag)


def test_empty_bag_is_refused(tmp_path):
    empty = {MEASUREMENT: _table(MEASUREMENT, rows=0), REFERENCE: _table(REFERENCE, rows=0)}
    bag = write_topics(tmp_path / "bag", empty)
    with pytest.raises(BagFormatError, match=r"the bag is empty: no messages on /inverter/measurement"):
        read_run(bag)


def test_bag_without_topics_is_refused(tmp_path):
    bag = write_topics(tmp_path / "bag", {}, clock=False)
    with pytest.raises(BagFormatError, match=r"the bag is empty \(no topics\)"):
        read_run(bag)


def test_not_a_bag_is_refused(tmp_path):
    (tmp_path / "junk").mkdir()
    with pytest.raises(BagFormatError, match=r"not a readable rosbag2 bag"):
        read_run(tmp_path / "junk")


def test_dropped_measurement_is_refused(tmp_path):
    labels, values = _table(MEASUREMENT)
    bag = write_topics(tmp_path / "bag", {MEASUREMENT: (labels, np.delete(values, 10, axis=0)),
                                          REFERENCE: _table(REFERENCE)})
    with pytest.raises(BagFormatError, match=r"1 step.*missing, first gap after step 9"):
        read_run(bag)


def test_fields_found_by_label_and_reference_matched_by_step(tmp_path):
    # Columns in an unusual order, and the reference stamped one step early and missing its first step:
    # values must still land on the right step.
    meas_labels = ("step", "t", "tripped", "v_pcc", "i_inv")
    ref_labels = ("step", "t", "v_rms", "i_ref")
    meas = _table(MEASUREMENT, meas_labels)
    ref_l, ref_v = _table(REFERENCE, ref_labels)
    meas[1][:, 2] = 0.0
    bag = write_topics(tmp_path / "bag", {MEASUREMENT: meas, REFERENCE: (ref_l, ref_v[1:])},
                       stamp_offset_steps={REFERENCE: -1})
    run = read_run(bag)
    assert np.array_equal(run.i_inv, 400 + np.arange(N))
    assert np.array_equal(run.v_pcc, 300 + np.arange(N))
    assert np.isnan(run.i_ref[0]) and np.array_equal(run.i_ref[1:], 300 + np.arange(1, N))
    assert run.ts == pytest.approx(50e-6)
    assert any("no current reference" in note for note in run.notes)
    assert any(COMMAND in note for note in run.notes)


def test_cli_reports_bad_bag_with_exit_1(tmp_path, capsys):
    bag = write_topics(tmp_path / "bag", {MEASUREMENT: _table(MEASUREMENT)})
    assert main([str(bag), "--out", str(tmp_path / "out")]) == 1
    assert "missing topic(s) /inverter/current_reference" in capsys.readouterr().err


def test_cli_usage_errors_exit_2(tmp_path, capsys):
    with pytest.raises(SystemExit) as exc:
        main([str(tmp_path / "does_not_exist")])
    assert exc.value.code == 2
    with pytest.raises(SystemExit) as exc:
        main(["--help"])
    assert exc.value.code == 0
    assert "--out DIR" in capsys.readouterr().out
