"""An output folder belongs to one claim: a second is refused at once naming the first, files are never clobbered
without ``force``, and the lock goes with its process (released, ended or killed)."""

from __future__ import annotations

import os
import subprocess
import sys
import time
from pathlib import Path

import pytest

from gfvsi_common.outdir import LOCK_FILE, OutputDirError, claim_output_dir

HOLD = """
import sys
from gfvsi_common.outdir import claim_output_dir
claim = claim_output_dir(sys.argv[1], "holder")
print("claimed", flush=True)
sys.stdin.readline()
"""


def _holder(folder: Path) -> subprocess.Popen[str]:
    process = subprocess.Popen([sys.executable, "-c", HOLD, str(folder)], stdin=subprocess.PIPE,
                               stdout=subprocess.PIPE, text=True)
    assert process.stdout is not None and process.stdout.readline() == "claimed\n"
    return process


def test_a_second_claim_is_refused_at_once_naming_the_first(tmp_path: Path) -> None:
    folder = tmp_path / "out"
    holder = _holder(folder)
    try:
        start = time.monotonic()
        with pytest.raises(OutputDirError, match=rf"{folder} is in use by holder \(pid {holder.pid}, started "):
            claim_output_dir(folder, "second")
        assert time.monotonic() - start < 1.0
    finally:
        holder.kill()
        holder.wait()
    # The kernel drops the lock of a killed process: the folder is free again, with nothing in it but the lock.
    with claim_output_dir(folder, "third") as claim:
        assert claim.existing == () and not claim.created
    assert sorted(os.listdir(folder)) == [LOCK_FILE]


def test_a_released_claim_frees_the_folder_and_a_new_one_is_made(tmp_path: Path) -> None:
    claim = claim_output_dir(tmp_path / "a" / "b", "tool")
    assert claim.created and (tmp_path / "a" / "b").is_dir()
    claim.release()
    claim.release()  # idempotent
    with claim_output_dir(tmp_path / "a" / "b", "tool"):
        pass


def test_files_are_refused_unless_forced_or_accepted_and_left_as_they_are(tmp_path: Path) -> None:
    (tmp_path / "report.md").write_text("mine")
    with pytest.raises(OutputDirError, match=r"holds files already \(report.md\).*pass --force"):
        claim_output_dir(tmp_path, "tool")
    with claim_output_dir(tmp_path, "tool", force=True) as claim:
        assert claim.existing == ("report.md",)
    with claim_output_dir(tmp_path, "tool", reuse=lambda existing: existing == ("report.md",)):
        pass
    assert (tmp_path / "report.md").read_text() == "mine"


@pytest.mark.parametrize("kind", ["empty", "file", "under_a_file"])
def test_unusable_paths_are_refused_in_one_line(tmp_path: Path, kind: str) -> None:
    (tmp_path / "file").write_text("x")
    path = {"empty": "", "file": tmp_path / "file", "under_a_file": tmp_path / "file" / "sub"}[kind]
    message = {"empty": "--out is empty", "file": "is a file, not a directory",
               "under_a_file": "cannot write the directory"}[kind]
    with pytest.raises(OutputDirError, match=message) as raised:
        claim_output_dir(path, "tool")
    assert "\n" not in str(raised.value)
    assert (tmp_path / "file").read_text() == "x"


def test_a_claim_in_this_process_and_one_in_a_child_exclude_each_other(tmp_path: Path) -> None:
    with claim_output_dir(tmp_path, "parent"):
        child = subprocess.run([sys.executable, "-c", HOLD, str(tmp_path)], capture_output=True, text=True,
                               timeout=60, check=False)
    assert child.returncode == 1 and f"is in use by parent (pid {os.getpid()}" in child.stderr
