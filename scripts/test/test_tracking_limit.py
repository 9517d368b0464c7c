"""The physical limit of item 6: the least RMS tracking error reachable with the bridge's +-V_dc."""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.linalg
import scipy.optimize

from gfvsi_tools.analysis.limit import box_least_squares, pulse_response, tracking_limit
from inverter_plant import load_parameters

PARAMS = load_parameters()


def toeplitz(n: int, l_th: float) -> np.ndarray:
    h = pulse_response(PARAMS, l_th, 0.0, n - 1)
    matrix = np.zeros((n, n - 1))
    matrix[1:] = scipy.linalg.toeplitz(h, np.zeros(n - 1))
    return matrix


def test_pulse_response_is_the_sampled_plant() -> None:
    """One volt over one period: the grid current after it is ~Ts^3 / (6 L_f C_f L_T) (three integrations).

    5 %: the next term of the series is of relative order (w_res Ts)^2 / 20 ~ 2 % (w_res ~ 12 000 rad/s)."""
    h = pulse_response(PARAMS, 1e-4, 0.0, 3)
    expected = PARAMS.ts**3 / (6.0 * PARAMS.l_f * PARAMS.c_f * (PARAMS.l_g + 1e-4))
    assert h[0] == pytest.approx(expected, rel=0.05)


def test_a_reachable_reference_has_zero_limit() -> None:
    """A reference made by a feasible command sequence can be tracked exactly from the second sample on."""
    n = 400
    t = np.arange(n) * PARAMS.ts
    v_feasible = 300.0 * np.sin(PARAMS.omega0 * t) + 80.0 * np.sin(2 * math.pi * 900.0 * t)
    v_run = 0.5 * v_feasible
    matrix = toeplitz(n, 5.3e-4)
    i_ref, i_inv = matrix @ v_feasible[1:], matrix @ v_run[1:]
    start_rms = math.sqrt(float(np.mean((i_ref - i_inv) ** 2)))
    limit = tracking_limit(PARAMS, i_ref, i_inv, np.concatenate([[0.0], v_run[1:]]), 5.3e-4, 0.0)
    assert start_rms > 1.0  # amperes: the run itself is far off
    assert limit < 1e-4 * start_rms


def test_box_least_squares_equals_an_exact_active_set_solution() -> None:
    """A small problem that saturates: the barrier method's optimum equals scipy's BVLS (exact active set)."""
    n = 60
    matrix = toeplitz(n, 1e-4)
    t = np.arange(n) * PARAMS.ts
    target = 40.0 * np.sin(PARAMS.omega0 * t + 1.0) + 30.0 * (t > 10 * PARAMS.ts)  # a 30 A jump: saturates
    v = 100.0 * np.sin(PARAMS.omega0 * t[1:])
    lower, upper = -PARAMS.v_dc - v, PARAMS.v_dc - v
    x, squared = box_least_squares(matrix, target, lower, upper, -1e-3 * v)
    exact = scipy.optimize.lsq_linear(matrix, target, bounds=(lower, upper), method="bvls", tol=1e-14)
    exact_squared = float(np.sum((target - matrix @ exact.x) ** 2))
    assert np.any(np.isclose(x, lower, atol=1.0) | np.isclose(x, upper, atol=1.0))  # bounds active
    assert math.sqrt(squared) == pytest.approx(math.sqrt(exact_squared), rel=1e-4)


def test_bad_segments_are_refused() -> None:
    with pytest.raises(ValueError, match="same length"):
        tracking_limit(PARAMS, np.zeros(5), np.zeros(4), np.zeros(5), 0.0, 0.0)
    with pytest.raises(ValueError, match="non-finite"):
        tracking_limit(PARAMS, np.array([0.0, np.nan, 0.0]), np.zeros(3), np.zeros(3), 0.0, 0.0)
