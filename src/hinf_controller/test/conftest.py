"""Fixtures shared by the hinf_controller tests.

The synthesis pipeline on config/hinf_weights.yaml is the expensive step of these tests; test_design_pipeline and
test_hinf_node_design both need its output, so it runs once per session here instead of once per module. The
pipeline is imported inside the fixture, so that a broken pipeline fails only the tests that use it.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import pytest

if TYPE_CHECKING:
    from hinf_controller.design.pipeline import DesignRun


@pytest.fixture(scope="session")
def shipped_design_run(tmp_path_factory: pytest.TempPathFactory) -> tuple[DesignRun, Path]:
    """``run_design`` on the shipped config/hinf_weights.yaml, with figures, written to a fresh directory: (run, out).

    Figures are drawn after hinf_design.yaml, the C files and the report are written (see ``run_design``), so they
    change nothing the tests compare; test_design_pipeline checks them. Tests must not write into ``out``.
    """
    from hinf_controller.design.config import load_design_config
    from hinf_controller.design.pipeline import run_design

    out = tmp_path_factory.mktemp("hinf_design")
    run = run_design(load_design_config(), out)
    return run, out
