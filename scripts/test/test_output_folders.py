"""Every tool that writes a folder claims it: files already there are refused (exit 2, one line, the files kept)
unless --force, a folder in use is refused naming its holder, a regular file is refused; and a bag that holds fewer
steps than its run or its metadata says is read with a warning."""

from __future__ import annotations

import json
import time
import warnings
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest
import yaml

from gfvsi_common.outdir import claim_output_dir
from gfvsi_tools import analyze_cli, margins, read_run
from gfvsi_tools.analysis.synthetic import write_run_bag
from gfvsi_tools.tables import IncompleteRunWarning
from gfvsi_tools.tables import main as bag_export
from hinf_controller.design import cli as hinf_design
from hinf_controller.design import tune_cli as hinf_tune

N = 200


@pytest.fixture(scope="module")
def bag(tmp_path_factory: pytest.TempPathFactory) -> Path:
    rng = np.random.default_rng(3)
    signals = {name: rng.normal(0.0, 10.0, N) for name in ("i_inv", "v_pcc", "i_ref", "v_inv")}
    return write_run_bag(tmp_path_factory.mktemp("run") / "bag", controller=1, tripped=np.zeros(N), **signals)


#: tool -> arguments with ``{out}`` for the output folder (each refused before any work: nothing takes long)
TOOLS: dict[str, tuple[Callable[[list[str]], int], list[str]]] = {
    "bag_export": (bag_export, ["{bag}", "--out", "{out}"]),
    "analyze_bag": (analyze_cli.main, ["{bag}", "--out", "{out}"]),
    "loop_margins": (margins.main, ["--out", "{out}", "--presets", "pr", "--points", "3"]),
    "hinf_design": (hinf_design.main, ["--out", "{out}"]),
    "hinf_tune": (hinf_tune.main, ["--out", "{out}", "--no-search"]),
}


def _args(template: list[str], out: Path | str, bag: Path) -> list[str]:
    return [part.format(out=out, bag=bag) for part in template]


@pytest.mark.parametrize("tool", sorted(TOOLS))
def test_a_folder_with_files_is_refused_and_kept(tool: str, bag: Path, tmp_path: Path,
                                                 capsys: pytest.CaptureFixture[str]) -> None:
    run, template = TOOLS[tool]
    out = tmp_path / "out"
    out.mkdir()
    (out / "report.json").write_text("someone's")
    assert run(_args(template, out, bag)) == 2
    err = capsys.readouterr().err
    assert f"{out} holds files already (report.json)" in err and "--force" in err and len(err.splitlines()) == 1
    assert (out / "report.json").read_text() == "someone's"


@pytest.mark.parametrize("tool", sorted(TOOLS))
def test_a_folder_in_use_or_a_file_is_refused_in_one_line(tool: str, bag: Path, tmp_path: Path,
                                                          capsys: pytest.CaptureFixture[str]) -> None:
    run, template = TOOLS[tool]
    with claim_output_dir(tmp_path / "busy", "another_tool"):
        assert run(_args(template, tmp_path / "busy", bag)) == 2
    err = capsys.readouterr().err
    assert "is in use by another_tool (pid" in err and len(err.splitlines()) == 1
    (tmp_path / "file").write_text("x")
    assert run(_args(template, tmp_path / "file", bag)) == 2
    err = capsys.readouterr().err
    assert "is a file, not a directory" in err and "Traceback" not in err and len(err.splitlines()) == 1
    assert (tmp_path / "file").read_text() == "x"


def test_bag_export_writes_over_its_own_tables_with_force(bag: Path, tmp_path: Path) -> None:
    out = tmp_path / "tables"
    assert bag_export([str(bag), "--out", str(out)]) == 0
    first = {f.name: f.read_bytes() for f in out.glob("*.parquet")}
    assert bag_export([str(bag), "--out", str(out)]) == 2
    assert bag_export([str(bag), "--out", str(out), "--force"]) == 0
    assert {f.name: f.read_bytes() for f in out.glob("*.parquet")} == first


def test_loop_margins_bounds_its_points_before_any_work(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    started = time.monotonic()
    with pytest.raises(SystemExit) as usage:
        margins.main(["--out", str(tmp_path / "m"), "--points", "1000000"])
    assert usage.value.code == 2 and time.monotonic() - started < 1.0
    assert f"--points must be from 3 to {margins.MAX_POINTS}" in capsys.readouterr().err
    assert not (tmp_path / "m").exists()


def test_read_run_warns_when_the_bag_holds_fewer_steps_than_its_run_says(bag: Path, tmp_path: Path) -> None:
    run = tmp_path / "run"
    run.mkdir()
    (run / "bag").symlink_to(bag, target_is_directory=True)
    with warnings.catch_warnings():
        warnings.simplefilter("error", IncompleteRunWarning)
        (run / "run.json").write_text(json.dumps({"steps": N}))
        assert len(read_run(run)["/inverter/measurement"]) == N  # as many as it says: no warning
    (run / "run.json").write_text(json.dumps({"steps": N + 1}))
    with pytest.warns(IncompleteRunWarning, match=rf"holds {N} measurements but .*run.json says the run had {N + 1}"):
        read_run(run)


def test_read_run_warns_when_the_bag_holds_fewer_messages_than_its_metadata_lists(bag: Path, tmp_path: Path,
                                                                                   capsys: pytest.CaptureFixture[str]
                                                                                   ) -> None:
    copy = tmp_path / "bag"
    copy.mkdir()
    for file in bag.iterdir():
        (copy / file.name).write_bytes(file.read_bytes())
    metadata = yaml.safe_load((copy / "metadata.yaml").read_text())
    for entry in metadata["rosbag2_bagfile_information"]["topics_with_message_count"]:
        if entry["topic_metadata"]["name"] == "/inverter/measurement":
            entry["message_count"] += 7
    (copy / "metadata.yaml").write_text(yaml.safe_dump(metadata))
    with pytest.warns(IncompleteRunWarning, match=rf"/inverter/measurement {N} of {N + 7}"):
        read_run(copy)
    assert bag_export([str(copy), "--out", str(tmp_path / "tables")]) == 0
    assert f"bag_export: warning: {copy} holds fewer messages" in capsys.readouterr().err

