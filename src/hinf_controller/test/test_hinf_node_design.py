"""The paper preset's design file config/hinf_paper_design.yaml is what the synthesis pipeline makes from
config/hinf_weights.yaml today. The pipeline's run is the conftest's ``shipped_design_run``, shared with
test_design_pipeline (one run per session)."""

from __future__ import annotations

import cmath
import hashlib
from pathlib import Path

import numpy as np
import pytest

from hinf_controller.design.config import load_design_config
from hinf_controller.design.pipeline import DesignRun
from hinf_controller.design_file import Design, load_design
from hinf_controller.hinf_node import default_design_path
from inverter_plant import load_parameters

PARAMS = load_parameters()
# Below, at and between the harmonics the design shapes, around the LCL resonance (1.4-1.95 kHz) and up to Nyquist.
FREQUENCIES_HZ = (1.0, 60.0, 180.0, 300.0, 420.0, 1000.0, 1700.0, 3000.0, 9000.0)


@pytest.fixture(scope="module")
def fresh(shipped_design_run: tuple[DesignRun, Path]) -> Design:
    run, out = shipped_design_run
    assert run.failures == []
    return load_design(out / "hinf_design.yaml")


def response(design: Design, f_hz: float) -> complex:
    """K(e^{j 2 pi f Ts}), V/A."""
    return complex(design.to_statespace()(cmath.exp(2j * np.pi * f_hz * design.ts)))


def test_the_node_loads_the_shipped_file() -> None:
    path = Path(default_design_path("hinf_paper"))
    assert path.name == "hinf_paper_design.yaml" and path.parent.name == "config"
    assert load_design(path, expected_ts=PARAMS.ts).ts == PARAMS.ts


@pytest.mark.slow
def test_shipped_design_is_the_pipelines_output(fresh: Design) -> None:
    shipped = load_design(default_design_path("hinf_paper"), expected_ts=PARAMS.ts)
    config = load_design_config()
    assert shipped.provenance["weights_yaml_sha256"] == hashlib.sha256(config.text.encode()).hexdigest()
    assert shipped.order == fresh.order
    # Compared as transfer functions, not matrices: a realisation is only defined up to a state transformation.
    # The pipeline is deterministic (two runs give the same matrices bit for bit, figures on or off); 1e-6 leaves
    # room for another BLAS summing in another order (rounding ~1e-16 amplified by the Riccati and balancing steps,
    # << 1e-6) and still fails on any change of weights, plant or pipeline: W_S's gain 0.25 -> 0.25025 (1e-3
    # relative) moves K by 6e-5 (at 1.7 kHz) to 7e-3 (at 1 Hz) relative at these frequencies.
    for f_hz in FREQUENCIES_HZ:
        expected = response(fresh, f_hz)
        assert abs(response(shipped, f_hz) - expected) <= 1e-6 * abs(expected), f"K differs at {f_hz} Hz"
