"""The runner refuses an unusable run directory or domain-lock directory with one line and an exit code, before
any node starts, and never with a traceback; a run directory is never written over without --force, nor its bag."""

from __future__ import annotations

import tempfile
from pathlib import Path

import pytest

from gfvsi_bringup.runner import main
from gfvsi_bringup.scenario import resolve_scenario, shipped_scenario

CASE3 = str(shipped_scenario("case3.yaml"))


@pytest.mark.parametrize("where", ["under_a_file", "in_proc"])
def test_an_unwritable_out_is_refused_with_exit_2(
    tmp_path: Path, where: str, capsys: pytest.CaptureFixture[str]
) -> None:
    (tmp_path / "file").write_text("not a directory")
    out = tmp_path / "file" / "run" if where == "under_a_file" else Path("/proc/gfvsi-run")
    assert main([CASE3, "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert f"cannot write the directory {out}" in err and "Traceback" not in err


@pytest.mark.parametrize("force", [False, True])
def test_a_run_directory_with_a_bag_is_refused_even_with_force(tmp_path: Path, force: bool,
                                                               capsys: pytest.CaptureFixture[str]) -> None:
    (tmp_path / "run" / "bag").mkdir(parents=True)
    assert main([CASE3, "--out", str(tmp_path / "run"), *(["--force"] if force else [])]) == 2
    assert "bag exists already (bags are never overwritten); choose another --out" in capsys.readouterr().err


def test_a_folder_with_files_is_refused_without_force_and_kept(tmp_path: Path,
                                                               capsys: pytest.CaptureFixture[str]) -> None:
    (tmp_path / "run").mkdir()
    (tmp_path / "run" / "run.json").write_text("an earlier record")
    assert main([CASE3, "--out", str(tmp_path / "run")]) == 2
    err = capsys.readouterr().err
    assert "holds files already (run.json)" in err and "--force" in err and "Traceback" not in err
    assert (tmp_path / "run" / "run.json").read_text() == "an earlier record"


@pytest.mark.parametrize("name", ["scenario.yaml", "logs/mine.yaml"])
def test_the_scenario_file_inside_the_run_directory_is_never_overwritten(tmp_path: Path, name: str,
                                                                         capsys: pytest.CaptureFixture[str]) -> None:
    source = tmp_path / "run" / name
    source.parent.mkdir(parents=True, exist_ok=True)
    text = "# the user's own comments\n" + Path(CASE3).read_text()
    source.write_text(text)
    assert main([str(source), "--out", str(tmp_path / "run"), "--force"]) == 2
    assert "would be overwritten by the run" in capsys.readouterr().err
    assert source.read_text() == text


def test_an_empty_out_is_refused_not_taken_for_the_current_directory(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    monkeypatch.chdir(tmp_path)
    assert main([CASE3, "--out", ""]) == 2
    assert "--out is empty" in capsys.readouterr().err and list(tmp_path.iterdir()) == []


def test_a_file_where_the_domain_locks_go_is_named(tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
                                                   capsys: pytest.CaptureFixture[str]) -> None:
    (tmp_path / "gfvsi-domains").write_text("in the way")
    monkeypatch.setattr(tempfile, "tempdir", str(tmp_path))
    assert main([CASE3, "--out", str(tmp_path / "run")]) == 1
    err = capsys.readouterr().err
    assert f"cannot use {tmp_path / 'gfvsi-domains'} for the ROS domain locks" in err
    assert not (tmp_path / "run" / "scenario.yaml").exists()  # nothing written before the domain was claimed


def test_a_shipped_scenario_is_named_with_or_without_its_suffix(tmp_path: Path, monkeypatch: pytest.MonkeyPatch
                                                                 ) -> None:
    monkeypatch.chdir(tmp_path)  # no case3.yaml here: the names resolve to the shipped file
    assert resolve_scenario("case3") == resolve_scenario("case3.yaml") == shipped_scenario("case3.yaml")
    (tmp_path / "case3.yaml").write_text("a local file of that name wins\n")
    assert resolve_scenario("case3.yaml") == Path("case3.yaml")
    assert resolve_scenario("no_such_case") == Path("no_such_case")  # left for the reader to report
    assert resolve_scenario("sub/case3.yaml") == Path("sub/case3.yaml")  # a path is never replaced


def test_an_unknown_scenario_name_is_refused_with_exit_2(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["case9_no_such", "--out", str(tmp_path / "run")]) == 2
    err = capsys.readouterr().err
    assert "case9_no_such" in err and "cannot read the scenario" in err and "Traceback" not in err


def test_the_c_backend_without_an_hinf_controller_is_refused_before_anything_starts(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main([CASE3, "--controller", "pr", "--backend", "c", "--out", str(tmp_path / "run")]) == 2
    err = capsys.readouterr().err
    assert ("--backend c runs the presets that have a C export (['hinf', 'hinf_paper']), but this run has only ['pr']"
            in err and "Traceback" not in err)
    assert not (tmp_path / "run" / "logs").exists()
