"""The C export refuses what it cannot reproduce exactly, naming why, and its footprint is what the C holds.

(That the exported C equals the runtime step by step on the in-process loop: scripts/test/test_export_c_loop.py.)
"""

from __future__ import annotations

import ctypes
import dataclasses
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

from hinf_controller.design.export_c import ExportError, footprint, write_c
from hinf_controller.design.export_cli import main
from hinf_controller.design_file import default_design_path, load_design

DEFAULT = load_design(default_design_path("hinf"))
PAPER = load_design(default_design_path("hinf_paper"))


@pytest.mark.parametrize(("change", "reason"), [
    ({"inputs": ("i_ref", "i_l", "v_pcc")}, "it reads 'i_l', which the runtime has no signal for"),
    ({"a": np.zeros((0, 0)), "b": np.zeros((0, 3)), "c": np.zeros((1, 0)), "antiwindup": None, "schedule": None},
     "it has no state"),
    ({"d": np.array([[np.nan, 0.0, 0.0]])}, "'d' holds non-finite numbers"),
    ({"antiwindup": np.zeros((26, 1))}, "leaves A - L C unstable"),  # the internal model's poles on the circle
])
def test_what_cannot_be_exported_is_refused_and_nothing_written(tmp_path: Path, change: dict[str, object],
                                                                reason: str) -> None:
    with pytest.raises(ExportError, match="cannot export this design to C exactly: .*" + reason):
        write_c(dataclasses.replace(DEFAULT, **change), tmp_path / "out")
    assert not (tmp_path / "out").exists()


def _sizes(directory: Path, double: bool) -> tuple[int, int]:
    gcc = shutil.which("gcc")
    assert gcc is not None, "gcc is needed to check the C export"
    library = directory / f"lib{int(double)}.so"
    subprocess.run([gcc, "-std=c99", "-O2", "-Wall", "-Wextra", "-Werror", "-shared", "-fPIC",
                    *(["-DHINF_CONTROLLER_DOUBLE"] if double else []), str(directory / "hinf_controller.c"),
                    "-o", str(library), "-lm"], check=True, timeout=120)
    lib = ctypes.CDLL(str(library))
    lib.hinf_controller_state_bytes.restype = lib.hinf_controller_table_bytes.restype = ctypes.c_size_t
    return lib.hinf_controller_table_bytes(), lib.hinf_controller_state_bytes()


@pytest.mark.slow  # two gcc builds of each
@pytest.mark.parametrize("design", [DEFAULT, PAPER], ids=["hinf", "hinf_paper"])
def test_footprint_counts_what_the_c_holds(tmp_path: Path, design: object) -> None:
    assert isinstance(design, type(DEFAULT))
    write_c(design, tmp_path)
    single, double = footprint(design), footprint(design, real_bytes=8)
    assert _sizes(tmp_path, double=False) == (single.table_bytes, single.state_bytes)
    assert _sizes(tmp_path, double=True)[0] == double.table_bytes


def test_default_footprint_meets_the_dsp_budget() -> None:
    # issue #28: <= 300 multiply-adds in the worst step and <= 24 KB in float32
    cost = footprint(DEFAULT)
    assert cost.macs_per_sample <= 300
    assert cost.memory_bytes <= 24 * 1024
    # sparse: the reference's delay line (12 states) is copied, not multiplied
    assert cost.copies_per_sample == 12
    assert cost.macs_mean < cost.macs_per_sample


def test_the_cli_exports_the_default_and_prints_its_footprint(tmp_path: Path,
                                                              capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["--out", str(tmp_path / "c")]) == 0
    printed = capsys.readouterr().out
    cost = footprint(DEFAULT)
    assert f"{cost.macs_per_sample} worst" in printed and "schedule" in printed
    assert {p.name for p in (tmp_path / "c").iterdir()} >= {"hinf_controller.h", "hinf_controller.c"}


def test_the_cli_refuses_a_bad_design_with_exit_2(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["--design", str(tmp_path / "missing.yaml"), "--out", str(tmp_path / "c")]) == 2
    assert "missing.yaml" in capsys.readouterr().err
