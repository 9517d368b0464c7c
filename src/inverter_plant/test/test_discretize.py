"""The discrete plant's matrices without python-control: the same as the loop analysis' plant, ZOH as control's."""

from __future__ import annotations

import subprocess
import sys

import control
import numpy as np
import pytest

from inverter_plant import load_parameters
from inverter_plant.discretize import discrete_matrices
from inverter_plant.model import state_space
from inverter_plant.sampled_loop import discrete_plant

P = load_parameters()


def test_discretize_loads_no_python_control():
    code = "import sys, inverter_plant.discretize; print('control' in sys.modules)"
    assert subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True,
                          timeout=120).stdout.strip() == "False"


@pytest.mark.parametrize("delay", [False, True])
def test_matrices_are_the_loop_analysis_plant(delay):
    a, b, c, d, states = discrete_matrices(P, 5.3e-4, 0.01, outputs=("v_pcc", "i_inv"), delay=delay)
    plant = discrete_plant(P, 5.3e-4, 0.01, outputs=("v_pcc", "i_inv"), delay=delay)
    for ours, theirs in ((a, plant.A), (b, plant.B), (c, plant.C), (d, plant.D)):
        assert np.array_equal(ours, theirs)
    assert states == list(plant.state_labels)


def test_zoh_agrees_with_python_control():
    """An independent discretisation (control.c2d, zoh); ||Phi|| ~ 1, so 1e-9 is far above expm's round-off."""
    a, b, _, _, _ = discrete_matrices(P, 1e-4, 0.0)
    reference = control.c2d(state_space(P, 1e-4, 0.0), P.ts, method="zoh")
    assert np.allclose(a, reference.A, rtol=0, atol=1e-9)
    assert np.allclose(b, reference.B, rtol=1e-9, atol=0)
