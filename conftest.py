"""Fixtures shared across the workspace's test directories (scripts/test and test/).

Imports of the workspace packages happen inside the fixtures, so that a broken package fails only the tests that use
them, not the collection of every test.
"""

from __future__ import annotations

import signal
from collections.abc import Callable
from typing import TYPE_CHECKING

import pytest

if TYPE_CHECKING:
    from gfvsi_bringup.scenario import Scenario
    from gfvsi_tools.in_process import InProcessRun


def pytest_configure() -> None:
    """Let the processes the tests start take Ctrl-C even when pytest itself was started ignoring it.

    A shell without job control starts a background command (``make test &``, ``nohup``) with SIGINT ignored, and
    every child inherits that; the tests that interrupt a run (runner, sweep) then saw it finish instead.
    """
    if signal.getsignal(signal.SIGINT) is signal.SIG_IGN:
        signal.signal(signal.SIGINT, signal.default_int_handler)


@pytest.fixture(scope="session")
def shipped_in_process() -> Callable[[str, str], tuple[Scenario, InProcessRun]]:
    """``(case, preset) -> (scenario, run)``: a shipped scenario on the in-process loop, simulated once per session.

    ``scenario`` is ``load_scenario_file(<shipped case>.yaml, preset)`` and ``run`` is ``simulate_scenario(scenario)``,
    as the tests did themselves; test_in_process_comparison and test_weak_grid_graph both need case4 with ``hinf``.
    The run's signal arrays are made read-only so that no test can change what another one reads.
    """
    import numpy as np

    from gfvsi_bringup.scenario import shipped_scenario
    from gfvsi_bringup.scenario_file import load_scenario_file
    from gfvsi_tools.in_process import simulate_scenario

    runs: dict[tuple[str, str], tuple[Scenario, InProcessRun]] = {}

    def get(case: str, preset: str) -> tuple[Scenario, InProcessRun]:
        if (case, preset) not in runs:
            scenario = load_scenario_file(shipped_scenario(f"{case}.yaml"), preset)
            run = simulate_scenario(scenario)
            for value in vars(run.data).values():
                if isinstance(value, np.ndarray):
                    value.flags.writeable = False
            runs[(case, preset)] = (scenario, run)
        return runs[(case, preset)]

    return get
