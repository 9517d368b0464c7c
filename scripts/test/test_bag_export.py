"""bag_export and gfvsi_tools.read_run: a table per topic, a row per message, the labels as columns, the bag values."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from gfvsi_tools import read_run
from gfvsi_tools.analysis.bag_reader import COMMAND, KNOWN_FIELDS, MEASUREMENT, REFERENCE
from gfvsi_tools.analysis.synthetic import write_run_bag, write_topics
from gfvsi_tools.tables import export_run, main, table_file_name

N = 400
TS = 50e-6


@pytest.fixture(scope="module")
def signals() -> dict[str, np.ndarray]:
    rng = np.random.default_rng(11)
    return {"i_inv": rng.normal(0.0, 30.0, N), "v_pcc": rng.normal(0.0, 300.0, N), "i_ref": rng.normal(0.0, 30.0, N),
            "v_inv": rng.uniform(-380.0, 380.0, N), "tripped": (np.arange(N) >= N - 3).astype(float)}


@pytest.fixture(scope="module")
def bag(tmp_path_factory: pytest.TempPathFactory, signals: dict[str, np.ndarray]) -> Path:
    return write_run_bag(tmp_path_factory.mktemp("run") / "bag", controller=1, **signals)


def test_read_run_has_a_row_per_message_the_labels_as_columns_and_the_bags_values(
        bag: Path, signals: dict[str, np.ndarray]) -> None:
    tables = read_run(bag.parent)  # the run directory holding bag/
    assert set(tables) == {MEASUREMENT, REFERENCE, COMMAND, "/clock"}
    for topic in (MEASUREMENT, REFERENCE, COMMAND):
        frame = tables[topic]
        assert list(frame.columns) == list(KNOWN_FIELDS[topic]) and len(frame) == N
        assert frame["step"].dtype == np.int64 and frame["step"].tolist() == list(range(N))
        np.testing.assert_array_equal(frame["t"].to_numpy(), np.arange(N) * TS)
    measurement, reference, command = tables[MEASUREMENT], tables[REFERENCE], tables[COMMAND]
    for name in ("i_inv", "v_pcc"):
        np.testing.assert_array_equal(measurement[name].to_numpy(), signals[name])  # float64 both ways: exact
    np.testing.assert_array_equal(reference["i_ref"].to_numpy(), signals["i_ref"])
    np.testing.assert_array_equal(command["v_inv"].to_numpy(), signals["v_inv"])
    assert command["controller"].eq(1.0).all()
    assert measurement["tripped"].dtype == np.bool_
    assert measurement["tripped"].tolist() == [False] * (N - 3) + [True] * 3
    assert tables["/clock"]["clock_ns"].tolist() == [k * 50_000 for k in range(N)]


def test_columns_follow_the_labels_of_the_bag_whatever_their_order(tmp_path: Path) -> None:
    labels = "t,i_inv,step,v_pcc,tripped,i_l,v_c,v_th,l_th,r_th"  # another recorder's field order
    steps = np.arange(4.0)
    values = np.column_stack([steps * TS, steps + 0.5, steps, -steps, np.zeros(4), *[np.zeros(4)] * 5])
    frame = read_run(write_topics(tmp_path / "bag", {MEASUREMENT: (labels, values)}, clock=False))[MEASUREMENT]
    assert list(frame.columns) == labels.split(",")
    assert frame["step"].tolist() == [0, 1, 2, 3] and frame["i_inv"].tolist() == [0.5, 1.5, 2.5, 3.5]
    assert frame["v_pcc"].tolist() == [0.0, -1.0, -2.0, -3.0]


@pytest.mark.parametrize("fmt", ["parquet", "csv"])
def test_export_writes_one_file_per_topic_that_reads_back_equal(bag: Path, tmp_path: Path, fmt: str) -> None:
    files = export_run(bag, tmp_path / "tables", fmt)
    tables = read_run(bag)
    assert sorted(f.name for f in files) == sorted(table_file_name(topic, fmt) for topic in tables)
    assert table_file_name(MEASUREMENT, fmt) == f"inverter_measurement.{fmt}"
    for topic, frame in tables.items():
        file = tmp_path / "tables" / table_file_name(topic, fmt)
        # CSV writes float64 with repr (the shortest string that reads back to the same double): exact both ways.
        back = pd.read_parquet(file) if fmt == "parquet" else pd.read_csv(file)
        pd.testing.assert_frame_equal(back, frame, check_exact=True)


def test_cli_writes_the_tables_and_says_what_is_wrong_with_a_bad_bag(bag: Path, tmp_path: Path,
                                                                     capsys: pytest.CaptureFixture[str]) -> None:
    assert main([str(bag), "--out", str(tmp_path / "csv"), "--format", "csv"]) == 0
    printed = capsys.readouterr().out.split()
    assert str(tmp_path / "csv" / "inverter_measurement.csv") in printed and len(printed) == 4
    assert main([str(tmp_path / "nothing"), "--out", str(tmp_path / "x")]) == 1
    assert "no such file or directory" in capsys.readouterr().err
    with pytest.raises(SystemExit) as usage:
        main([str(bag)])  # --out is required
    assert usage.value.code == 2
