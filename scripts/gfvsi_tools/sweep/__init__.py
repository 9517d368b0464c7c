"""Robustness sweeps of the controller presets on the in-process loop.

A scenario over a grid and Monte-Carlo draws of the plant, the grid and the PLL, per controller preset;
``sweep SPEC.yaml --out DIR`` (:mod:`gfvsi_tools.sweep.cli`).
"""

from .engine import SweepCaseError, SweepDirError, SweepInterrupted, SweepOutcome, run_sweep
from .spec import PARAMETERS, Case, SpecError, Sweep, load_sweep

__all__ = ["PARAMETERS", "Case", "SpecError", "Sweep", "SweepCaseError", "SweepDirError", "SweepInterrupted",
           "SweepOutcome", "load_sweep", "run_sweep"]
