"""The shaped reference feed-forward (``ObserverGains.ff_taps``, :mod:`hinf_controller.design.feedforward`).

Facts checked: the taps are a delay line on the reference's differences (tap m is tap 0 delayed m samples, and the
taps superpose), outside the loop (S_i and the closed-loop poles are those without the feed-forward, to rounding),
and :func:`shaped_taps` keeps the feed-forward's inductance (sum 1) while it removes most of the LCL ringing that
the single tap leaves after a reference step on a stiff grid (measured 5.8-8.8x less energy above 1 kHz for the
shipped feedback at L_Th <= 0.5 mH: asserted >= 4x) with no more tracking error there. The loop analysis of a
design with a delay chain (a Jordan block at z = 0, where a modal sum fails) is checked against python-control.
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
import scipy.signal
import yaml

from hinf_controller.design.feedforward import ShapingGrid, scheduled_design, shaped_taps, shaping_grid, step_responses
from hinf_controller.design.observer_design import ObserverGains, _transient, build_design, jump_errors, step_errors
from hinf_controller.design.tune_cli import DEFAULT_TUNING, load_tuning
from hinf_controller.design.tune_cli import main as tune_main
from hinf_controller.design_file import default_design_path, load_design
from inverter_plant import load_parameters, resonance_frequency
from inverter_plant.sampled_loop import _frequency_response, closed_loop, input_sensitivity

PARAMS = load_parameters()
SHIPPED = load_tuning().start_gains
GRID = load_tuning().ff_shaping.grid(PARAMS, load_tuning())  # the shipped tuning's
GAINS = replace(SHIPPED, l_ff=SHIPPED.l_ff or 2.27e-3, ff_taps=())  # a feed-forward, unshaped
TAPS = (0.5, 0.2, -0.1, 0.4)


def _reference_response(gains: ObserverGains, reference: np.ndarray) -> np.ndarray:
    """The design's command for ``reference`` alone (i_inv = v_pcc = 0), from a zero state, V."""
    design = build_design(PARAMS, gains)
    u = np.zeros((reference.size, 3))
    u[:, 0] = reference
    _, y, _ = scipy.signal.dlsim((design.a, design.b, design.c, design.d, PARAMS.ts), u)
    return y[:, 0]


def test_one_tap_is_the_unshaped_feedforward() -> None:
    shaped, plain = build_design(PARAMS, replace(GAINS, ff_taps=(1.0,))), build_design(PARAMS, GAINS)
    for name in ("a", "b", "c", "d"):
        assert np.array_equal(getattr(shaped, name), getattr(plain, name)), name


def test_taps_delay_and_superpose() -> None:
    """Tap m answers m samples after tap 0 and the taps add up: an FIR on the reference, nothing else."""
    reference = np.random.default_rng(3).normal(0.0, 10.0, 200)
    without = _reference_response(replace(GAINS, l_ff=0.0), reference)
    unit = [_reference_response(replace(GAINS, ff_taps=tuple(float(j == m) for j in range(len(TAPS)))), reference)
            - without for m in range(len(TAPS))]
    for m in range(1, len(TAPS)):
        assert np.allclose(unit[m][m:], unit[0][:-m], rtol=1e-9, atol=1e-9 * np.max(np.abs(unit[0])))
        assert np.all(np.abs(unit[m][:m]) <= 1e-9 * np.max(np.abs(unit[0])))  # nothing before its delay
    shaped = _reference_response(replace(GAINS, ff_taps=TAPS), reference) - without
    assert np.allclose(shaped, sum(w * response for w, response in zip(TAPS, unit, strict=True)),
                       rtol=1e-9, atol=1e-9 * np.max(np.abs(shaped)))


@pytest.mark.parametrize(("l_th", "r_th"), [(0.0, 0.0), (2.65e-4, 0.025), (5.0e-3, 0.05)])
def test_loop_is_unchanged_by_the_taps(l_th: float, r_th: float) -> None:
    shaped, without = (build_design(PARAMS, g).to_statespace()
                       for g in (replace(GAINS, ff_taps=TAPS), replace(GAINS, l_ff=0.0)))
    assert np.allclose(input_sensitivity(PARAMS, shaped, l_th, r_th)[1],
                       input_sensitivity(PARAMS, without, l_th, r_th)[1], rtol=1e-9, atol=1e-12)
    radius = [np.max(np.abs(np.linalg.eigvals(np.asarray(closed_loop(PARAMS, s, l_th, r_th).A))))
              for s in (shaped, without)]
    assert radius[0] == pytest.approx(radius[1], rel=1e-9)


def test_frequency_response_of_a_delay_chain_matches_python_control() -> None:
    system = build_design(PARAMS, replace(GAINS, ff_taps=TAPS)).to_statespace()
    z = np.exp(1j * 2.0 * np.pi * np.array([1.0, 60.0, 300.0, 1500.0, 9000.0]) * PARAMS.ts)
    ours = _frequency_response(np.asarray(system.A), np.asarray(system.B), np.asarray(system.C),
                               np.asarray(system.D), z)
    theirs = np.stack([np.asarray(system(point)).reshape(1, -1) for point in z])
    assert np.allclose(ours, theirs, rtol=1e-9, atol=1e-12)


def test_transient_by_products_equals_the_modal_sum() -> None:
    """On a diagonalisable loop both ways of ``out A^k x0`` agree; on one with taps the products are used."""
    loop = closed_loop(PARAMS, build_design(PARAMS, GAINS).to_statespace(), 2.65e-4, 0.025)
    a = np.asarray(loop.A)
    x0 = np.random.default_rng(1).normal(size=(a.shape[0], 2))
    out = np.asarray(loop.C)[0]
    modal, products = _transient(a, x0, out, 400, iterate=False), _transient(a, x0, out, 400, iterate=True)
    assert np.allclose(modal, products, rtol=1e-8, atol=1e-9 * np.max(np.abs(products)))
    assert all(np.isfinite(step_errors(PARAMS, build_design(PARAMS, replace(GAINS, ff_taps=TAPS)), 2.65e-4)))


def test_shaped_taps_keep_the_inductance_and_remove_the_ringing() -> None:
    taps = shaped_taps(PARAMS, GAINS, GRID)
    assert len(taps) == 12
    assert sum(taps) == pytest.approx(1.0, abs=1e-12)
    highpass = scipy.signal.butter(4, 1000.0, "highpass", fs=1.0 / PARAMS.ts, output="sos")
    for l_th in (0.0, 2.65e-4, 5.0e-4):
        (e_single, i_single), (e_shaped, i_shaped) = (
            step_responses(PARAMS, build_design(PARAMS, g), l_th, 0.025, 0.03, 8)
            for g in (GAINS, replace(GAINS, ff_taps=taps)))
        ringing = [np.sum(scipy.signal.sosfilt(highpass, i, axis=1) ** 2) for i in (i_single, i_shaped)]
        assert ringing[0] >= 4.0 * ringing[1], l_th
        assert np.sum(e_shaped**2) <= np.sum(e_single**2), l_th


def test_shaped_taps_refuses_what_it_cannot_shape() -> None:
    with pytest.raises(ValueError, match="l_ff"):
        shaped_taps(PARAMS, replace(GAINS, l_ff=0.0), GRID)
    with pytest.raises(ValueError, match="tau_ff"):
        replace(GAINS, ff_taps=TAPS, tau_ff=1e-3)
    assert shaped_taps(PARAMS, GAINS, GRID, n_taps=1) == (1.0,)


def _tuning_file(path: Path, start: dict | None = None, **keys: object) -> Path:
    """The shipped tuning file with top-level ``keys`` and ``start`` entries replaced, written to ``path``."""
    document = yaml.safe_load(Path(DEFAULT_TUNING).read_text())
    document.update(keys)
    document["start"].update(start or {})
    path.write_text(yaml.safe_dump(document, sort_keys=False))
    return path


def test_tuning_file_takes_taps(tmp_path: Path) -> None:
    """``ff_taps`` in a tuning file's start gains is a list of numbers; without it the gains have none."""
    assert load_tuning().start_gains.ff_taps == ()
    taps = _tuning_file(tmp_path / "taps.yaml", {"ff_taps": [0.5, 0.5]}, ff_shaping=None, schedule=None)
    assert load_tuning(taps).start_gains.ff_taps == (0.5, 0.5)


def test_the_shipped_design_file_is_the_tuning_files_start_gains() -> None:
    """``hinf_tune --no-search`` rebuilds config/hinf_design.yaml (to 1e-12: the file holds 17 significant digits):
    the start gains, their feed-forward shaped as the file says, the single tap as the weak-grid realisation."""
    tuning = load_tuning()
    gains = replace(SHIPPED, ff_taps=tuning.ff_shaping.taps(PARAMS, tuning, SHIPPED))
    schedule = tuning.schedule.resolve(PARAMS.f0, PARAMS.ts)  # the probe's f0 and frequency from the plant
    shipped, rebuilt = load_design(default_design_path("hinf")), scheduled_design(PARAMS, gains, schedule)
    for name in ("a", "b", "c", "d", "antiwindup"):
        assert np.allclose(getattr(shipped, name), getattr(rebuilt, name), rtol=1e-12, atol=1e-12), name
    assert shipped.schedule.settings == schedule
    for name in ("a", "b", "c", "d"):
        assert np.allclose(getattr(shipped.schedule, name), getattr(rebuilt.schedule, name), rtol=1e-12,
                           atol=1e-12), name


def test_hinf_tune_shapes_the_feedforward_when_the_tuning_file_asks(tmp_path: Path) -> None:
    shaped = _tuning_file(tmp_path / "shaped.yaml", ff_shaping={"n_taps": 8, "weak_weight": 3.0}, schedule=None)
    assert tune_main(["--out", str(tmp_path / "out"), "--config", str(shaped), "--no-search"]) == 0
    design = load_design(tmp_path / "out" / "hinf_design.yaml")
    taps = tuple(design.provenance["gains"]["ff_taps"])
    # no l_th_h, highpass_hz or schedule: the tuning box's points at its middle R_Th, ringing and weak weight from
    # the top of the system's box (0.53 mH), the high-pass at half the LCL resonance there
    tuning = load_tuning()
    derived = ShapingGrid(tuple(sorted(set(tuning.l_th_box))), 0.025, 5.3e-4, 5.3e-4,
                          0.5 * resonance_frequency(PARAMS, 5.3e-4))
    assert taps == pytest.approx(shaped_taps(PARAMS, SHIPPED, derived, n_taps=8, weak_weight=3.0), abs=1e-15)
    assert design.order == build_design(PARAMS, SHIPPED).order + 7
    assert design.schedule is None
    # taps given by hand as well, nothing to shape, or a schedule with nothing to switch from: refused by name
    cases = {"both": ({"ff_taps": [0.5, 0.5]}, {}, "not both"), "none": ({"l_ff": 0.0}, {}, "l_ff > 0"),
             "unshaped": ({}, {"ff_shaping": None}, "schedule needs"),
             "one tap": ({}, {"ff_shaping": {"n_taps": 1}}, "at least two taps")}
    for name, (start, keys, words) in cases.items():
        with pytest.raises(ValueError, match=words):
            load_tuning(_tuning_file(tmp_path / f"{name}.yaml", start, **keys))


def test_the_shaping_grid_follows_the_box_and_the_plant() -> None:
    """The shipped tuning's grid weighs the same points as the values typed before it was derived (R_Th 0.025 Ohm,
    ringing at L_Th <= 0.51 mH, weak weight from 1.9 mH); on a 5 kVA, 50 Hz plant with a 0-3 mH box the rule gives
    its own: R_Th the box's middle, the ringing up to 3 mH, the high-pass at half the resonance there."""
    grid = GRID
    assert grid.l_th == (0.0, 1.25e-4, 2.65e-4, 5.0e-4, 1.0e-3, 2.0e-3, 4.6e-3) and grid.r_th == 0.025
    assert [v <= grid.stiff_below for v in grid.l_th] == [v <= 5.1e-4 for v in grid.l_th]
    assert [v >= grid.weak_from for v in grid.l_th] == [v >= 1.9e-3 for v in grid.l_th]
    other = load_parameters(Path(DEFAULT_TUNING).parents[2] / "inverter_plant/config/system_5kva_230v_50hz.yaml")
    grid = shaping_grid(other, [0.0, 1.0e-3, 3.0e-3], [0.0, 0.1])
    assert grid.l_th == (0.0, 1.0e-3, 3.0e-3) and grid.r_th == 0.05
    assert grid.stiff_below == grid.weak_from == 3.0e-3
    l_t = other.l_g + 3.0e-3
    assert grid.highpass_hz == pytest.approx(0.5 * np.sqrt((other.l_f + l_t) / (other.l_f * l_t * other.c_f))
                                             / (2.0 * np.pi), rel=1e-12)


def test_errors_measured_in_cycles_of_f0_are_the_shipped_figures() -> None:
    """The step and jump errors, now windows of 5.4 cycles of f0 with a two-cycle tail, are on Table I what the
    shipped design's provenance recorded with the 90 ms / 2/60 s typed before (to 1e-9: closed-form sums)."""
    design, tuning = load_design(default_design_path("hinf")), load_tuning()
    figures = design.provenance["figures"]
    jump = jump_errors(PARAMS, design, tuning.l_th_perf[0], tuning.l_th_perf[-1])
    assert jump == pytest.approx(tuple(figures["jump_error_pct"]), rel=1e-9)
    for l_th in tuning.l_th_perf:
        assert step_errors(PARAMS, design, l_th) == pytest.approx(tuple(figures["step_errors_pct"][f"{l_th:g}"]),
                                                                  rel=1e-9)
