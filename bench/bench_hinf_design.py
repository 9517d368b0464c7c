"""Benchmark for ``make bench``: the whole pipeline, synthesis to verified export (target < 60 s)."""

from __future__ import annotations

import tempfile

from hinf_controller.design.config import load_design_config
from hinf_controller.design.pipeline import run_design


def bench_pipeline() -> dict[str, float]:
    """Run the shipped design once into a temporary directory; seconds per stage and ``total``."""
    with tempfile.TemporaryDirectory() as directory:
        run = run_design(load_design_config(), directory)
    return dict(run.report["seconds"])
