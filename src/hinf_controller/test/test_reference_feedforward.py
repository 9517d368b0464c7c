"""The reference feed-forward ``l_ff`` of the observer design: the second degree of freedom, outside the loop.

``v_inv += l_ff (i_ref[k] - i_ref[k-1]) / Ts`` reads the reference alone, so every transfer from the measurements
(``i_inv``, ``v_pcc``) to the command is the same with or without it: the closed-loop poles and the input
sensitivity S_i on any grid are unchanged (compared here to rounding, 1e-9 relative). The internal model at w0 still
gives zero steady-state error for any ``l_ff``.
"""

from __future__ import annotations

from dataclasses import asdict, replace
from pathlib import Path

import numpy as np
import pytest

from hinf_controller.design.observer_design import ObserverGains, build_design
from hinf_controller.design.tune_cli import DEFAULT_TUNING, load_tuning
from inverter_plant import load_parameters
from inverter_plant.sampled_loop import LOOP_INPUTS, LOOP_OUTPUTS, closed_loop, input_sensitivity

PARAMS = load_parameters()
SHIPPED = load_tuning().start_gains
L_FF = SHIPPED.l_ff or 1.2e-3  # H: the shipped tuning's feed-forward
GAINS = replace(SHIPPED, l_ff=0.0)  # the same design without it


def test_gains_that_do_not_name_l_ff_have_none() -> None:
    """An ObserverGains (or tuning file) that does not name l_ff builds the design it always did: no extra state."""
    assert ObserverGains(**{k: v for k, v in asdict(SHIPPED).items() if k != "l_ff"}) == GAINS
    assert build_design(PARAMS, replace(GAINS, l_ff=L_FF)).order == build_design(PARAMS, GAINS).order + 1


@pytest.mark.parametrize(("key", "default", "refused"),
                         [("sag_weight", 1.0, 0.0), ("zeta_floor", 0.0, 1.0), ("si_weight", 30.0, 0.0)])
def test_optional_tuning_keys_default_and_are_range_checked(tmp_path: Path, key: str, default: float,
                                                           refused: float) -> None:
    """A tuning file without ``key`` tunes as before the key existed; an out-of-range value is refused by name."""
    text = Path(DEFAULT_TUNING).read_text()
    without = "\n".join(line for line in text.splitlines() if not line.startswith(f"{key}:"))
    (tmp_path / "without.yaml").write_text(without)
    assert getattr(load_tuning(tmp_path / "without.yaml"), key) == default
    (tmp_path / "refused.yaml").write_text(without.replace("seed: 1", f"seed: 1\n{key}: {refused}"))
    with pytest.raises(ValueError, match=key):
        load_tuning(tmp_path / "refused.yaml")


def test_feedforward_is_the_scaled_reference_difference() -> None:
    """From a zero state, a reference step of 1 A asks l_ff / Ts more volts at the step, and nothing more after it
    (the difference of a constant is zero), beside the design without it."""
    with_ff, without = build_design(PARAMS, replace(GAINS, l_ff=L_FF)), build_design(PARAMS, GAINS)
    extra = with_ff.d[0, 0] - without.d[0, 0]
    assert extra == pytest.approx(L_FF / PARAMS.ts, rel=1e-12)
    assert with_ff.c[0, -1] == pytest.approx(-L_FF / PARAMS.ts, rel=1e-12)
    assert with_ff.antiwindup[-1, 0] == 0.0  # the reference delay holds the raw reference


@pytest.mark.parametrize(("l_th", "r_th"), [(0.0, 0.0), (2.65e-4, 0.025), (4.6e-3, 0.0), (5.0e-3, 0.05)])
def test_loop_is_unchanged_by_the_feedforward(l_th: float, r_th: float) -> None:
    with_ff, without = build_design(PARAMS, replace(GAINS, l_ff=L_FF)), build_design(PARAMS, GAINS)
    s_ff = input_sensitivity(PARAMS, with_ff.to_statespace(), l_th, r_th)[1]
    s_0 = input_sensitivity(PARAMS, without.to_statespace(), l_th, r_th)[1]
    assert np.allclose(s_ff, s_0, rtol=1e-9, atol=1e-12)
    poles_ff = np.linalg.eigvals(np.asarray(closed_loop(PARAMS, with_ff.to_statespace(), l_th, r_th).A))
    poles_0 = np.linalg.eigvals(np.asarray(closed_loop(PARAMS, without.to_statespace(), l_th, r_th).A))
    # the feed-forward adds one pole at z = 0 (its reference delay); the others are those of the loop
    assert np.min(np.abs(poles_ff)) < 1e-9
    assert np.max(np.abs(poles_ff)) == pytest.approx(np.max(np.abs(poles_0)), rel=1e-9)


def test_zero_steady_state_error_at_the_fundamental() -> None:
    """i_ref -> e vanishes at w0 (the undamped resonator), with the feed-forward as without it."""
    z = np.exp(1j * PARAMS.omega0 * PARAMS.ts)
    loop = closed_loop(PARAMS, build_design(PARAMS, replace(GAINS, l_ff=L_FF)).to_statespace(), 2.65e-4, 0.025)
    response = loop[LOOP_OUTPUTS.index("e"), LOOP_INPUTS.index("i_ref")](z)
    assert abs(response) < 1e-6
