"""The fleet's sampled-data loop: one unit is the one-unit loop; N identical units split into N Z and N - 1 x 0.

Pole comparisons: the closed loops have 12-120 states with poles of modulus up to ~1; two constructions of one matrix
(here two exact discretisations) agree to ~1e-13, and the eigenvalues of the internal-model resonators, clustered near
the unit circle, are the worst-conditioned: measured 5.8e-9 (hinf, one unit) and 7.8e-9 (three), 5e-14 (pr); 1e-7
leaves a margin of ~13x.
"""

from __future__ import annotations

import numpy as np
import pytest

from gfvsi_tools.presets import controller_system
from inverter_plant import load_parameters
from inverter_plant.network import Unit
from inverter_plant.network_loop import fleet_closed_loop, fleet_modes
from inverter_plant.sampled_loop import closed_loop

P = load_parameters()
L_TH, R_TH = 1.15e-3, 0.02


def _matched(found: np.ndarray, expected: np.ndarray) -> float:
    """Largest distance from each expected pole to its nearest found one, each found pole used once."""
    left = list(found)
    worst = 0.0
    for pole in sorted(expected, key=lambda p: -abs(p)):
        j = int(np.argmin(np.abs(np.array(left) - pole)))
        worst = max(worst, abs(left.pop(j) - pole))
    return worst


@pytest.mark.parametrize("preset", ["hinf", "pr"])
def test_one_unit_has_the_poles_of_the_one_unit_loop(preset: str) -> None:
    law = controller_system(preset, P)
    a, _ = fleet_closed_loop([Unit(P)], [law], (), L_TH, R_TH)
    ours = np.linalg.eigvals(a)
    theirs = np.linalg.eigvals(closed_loop(P, law, L_TH, R_TH).A)
    assert len(ours) == len(theirs) and _matched(ours, theirs) <= 1e-7


@pytest.mark.parametrize("preset", ["hinf", "pr"])
def test_n_identical_units_split_into_the_common_mode_on_n_z_and_differential_modes_on_no_grid(preset: str) -> None:
    law, n = controller_system(preset, P), 3
    a, _ = fleet_closed_loop([Unit(P)] * n, [law] * n, (), L_TH, R_TH)
    common = np.linalg.eigvals(closed_loop(P, law, n * L_TH, n * R_TH).A)
    differential = np.linalg.eigvals(closed_loop(P, law, 0.0, 0.0).A)
    assert _matched(np.linalg.eigvals(a), np.concatenate([common, *[differential] * (n - 1)])) <= 1e-7


def test_pr_fleets_lose_stability_with_the_third_unit_and_the_mode_is_the_fleets_common_one() -> None:
    law = controller_system("pr", P)
    radius = {n: max(abs(np.linalg.eigvals(fleet_closed_loop([Unit(P)] * n, [law] * n, (), L_TH, R_TH)[0])))
              for n in (2, 3)}
    assert radius[2] < 1.0 < radius[3]
    [worst] = fleet_modes([Unit(P)] * 3, [law] * 3, (), L_TH, R_TH, count=1)
    assert worst.radius > 1.0 and max(abs(v - 1 / 3) for v in worst.participation) <= 1e-6  # every unit alike
    hinf = controller_system("hinf", P)
    assert max(abs(np.linalg.eigvals(fleet_closed_loop([Unit(P)] * 4, [hinf] * 4, (), L_TH, R_TH)[0]))) < 1.0
