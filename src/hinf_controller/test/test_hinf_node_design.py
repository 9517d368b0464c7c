"""The paper preset's design file config/hinf_paper_design.yaml is what the synthesis pipeline makes from
config/hinf_weights.yaml today, whichever BLAS kernels do the arithmetic. The pipeline's run is the conftest's
``shipped_design_run``, shared with test_design_pipeline (one run per session)."""

from __future__ import annotations

import cmath
import hashlib
import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from hinf_controller.design.config import load_design_config
from hinf_controller.design.pipeline import DesignRun
from hinf_controller.design_file import Design, default_design_path, load_design
from inverter_plant import load_parameters

PARAMS = load_parameters()
# Below, at and between the harmonics the design shapes, around the LCL resonance (1.4-1.95 kHz) and up to Nyquist.
FREQUENCIES_HZ = (1.0, 60.0, 180.0, 300.0, 420.0, 1000.0, 1700.0, 3000.0, 9000.0)
# Relative tolerance on gamma and on K(e^{j w Ts}) at FREQUENCIES_HZ. Measured, shipped weights: the pipeline under
# the OpenBLAS kernels Haswell, Sandybridge, Nehalem and Prescott gives gamma equal to 1e-13 and K equal to 2.4e-10
# at 60 Hz (the w0 peak, K ~ 870 V/A, the worst), < 4e-12 elsewhere; relative 1e-15 perturbations of the plant's A
# move K(60 Hz) by 8e-10 (synthesis.py). A real change is >= 50 times the tolerance: W_S's gain 0.25 -> 0.25025
# (1e-3 relative) moves K by 5.9e-5 (1.7 and 3 kHz) to 6.9e-3 (1 Hz) and gamma by 1.2e-4.
REL_TOL = 1e-6
# The two kernels the cross-check forces: both run on any x86_64 that numpy 2's wheels run on (x86-64-v2), and
# they measurably round differently (with the time-scaled synthesis they gave gamma 0.96972 and 0.96934).
KERNELS = ("Nehalem", "Prescott")


@pytest.fixture(scope="module")
def fresh(shipped_design_run: tuple[DesignRun, Path]) -> Design:
    run, out = shipped_design_run
    assert run.failures == []
    return load_design(out / "hinf_design.yaml")


def response(design: Design, f_hz: float) -> complex:
    """K(e^{j 2 pi f Ts}), V/A."""
    return complex(design.to_statespace()(cmath.exp(2j * np.pi * f_hz * design.ts)))


def assert_same_design(actual: Design, expected: Design) -> None:
    """Same order, gamma and K at FREQUENCIES_HZ to REL_TOL (as transfer functions: a realisation is only defined
    up to a state transformation)."""
    assert actual.order == expected.order
    assert actual.plant == expected.plant  # made for the same inverter (the stamp is written by the pipeline)
    gamma = expected.provenance["gamma"]
    assert abs(actual.provenance["gamma"] - gamma) <= REL_TOL * gamma, "gamma differs"
    for f_hz in FREQUENCIES_HZ:
        k = response(expected, f_hz)
        assert abs(response(actual, f_hz) - k) <= REL_TOL * abs(k), f"K differs at {f_hz} Hz"


def test_the_node_loads_the_shipped_file() -> None:
    path = Path(default_design_path("hinf_paper"))
    assert path.name == "hinf_paper_design.yaml" and path.parent.name == "config"
    assert load_design(path, expected_ts=PARAMS.ts).ts == PARAMS.ts


@pytest.mark.slow
def test_shipped_design_is_the_pipelines_output(fresh: Design) -> None:
    shipped = load_design(default_design_path("hinf_paper"), expected_ts=PARAMS.ts)
    config = load_design_config()
    assert shipped.provenance["weights_yaml_sha256"] == hashlib.sha256(config.text.encode()).hexdigest()
    assert_same_design(shipped, fresh)


# Runs the real CLI, then names the OpenBLAS kernels every loaded OpenBLAS (numpy's, scipy's, slycot's) ran.
_CHILD = """
import json, sys
from threadpoolctl import threadpool_info
from hinf_controller.design.cli import main
code = main(["--out", sys.argv[1], "--no-figures"])
kernels = sorted({i.get("architecture") for i in threadpool_info() if i["internal_api"] == "openblas"})
print(json.dumps({"code": code, "kernels": kernels}))
"""


@pytest.mark.slow
def test_two_openblas_kernels_give_the_same_design(tmp_path: Path) -> None:
    children = {}
    try:
        for kernel in KERNELS:
            env = dict(os.environ, OPENBLAS_CORETYPE=kernel, OPENBLAS_NUM_THREADS="1", OMP_NUM_THREADS="1")
            children[kernel] = subprocess.Popen([sys.executable, "-c", _CHILD, str(tmp_path / kernel)], env=env,
                                                stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        results = {}
        for kernel, child in children.items():
            stdout, stderr = child.communicate(timeout=300)
            assert child.returncode == 0, f"hinf_design under {kernel} failed:\n{stderr[-2000:]}"
            results[kernel] = json.loads(stdout.strip().splitlines()[-1])
    finally:
        for child in children.values():
            if child.poll() is None:
                child.kill()
                child.wait()
    assert all(result["code"] == 0 for result in results.values()), results
    # Each child ran one kernel and not the other's: OPENBLAS_CORETYPE took effect in every OpenBLAS it loaded.
    first, second = (set(results[kernel]["kernels"]) for kernel in KERNELS)
    assert len(first) == 1 and len(second) == 1 and not first & second, results
    designs = [load_design(tmp_path / kernel / "hinf_design.yaml", expected_ts=PARAMS.ts) for kernel in KERNELS]
    reports = [json.loads((tmp_path / kernel / "report.json").read_text()) for kernel in KERNELS]
    assert reports[0]["d_scales"] == pytest.approx(reports[1]["d_scales"], rel=REL_TOL)
    assert_same_design(designs[1], designs[0])
