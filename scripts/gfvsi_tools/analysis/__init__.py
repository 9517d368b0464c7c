"""Offline analysis of recorded gfvsi bags.

Tracking error, THD/TDD (IEC 61000-4-7, IEEE 519), P and Q, settling, trips and instability per scenario segment,
with paper-style figures, ``report.md`` and ``summary.json``.

Typical use::

    from gfvsi_tools.analysis import analyse_bag, build_report
    report = build_report([analyse_bag("runs/case3_hinf/bag")], "out")
"""

from gfvsi_bringup.scenario import Scenario, ScenarioError, load_scenario

from .bag_reader import BagFormatError, RunData, read_run
from .config import AnalysisConfig, ConfigError, load_analysis_config
from .pipeline import RunAnalysis, SegmentResult, analyse_bag, analyse_run
from .report import SEGMENT_KEYS, ReportFiles, build_report

__all__ = [
    "SEGMENT_KEYS",
    "AnalysisConfig",
    "BagFormatError",
    "ConfigError",
    "ReportFiles",
    "RunAnalysis",
    "RunData",
    "Scenario",
    "ScenarioError",
    "SegmentResult",
    "analyse_bag",
    "analyse_run",
    "build_report",
    "load_analysis_config",
    "load_scenario",
    "read_run",
]
