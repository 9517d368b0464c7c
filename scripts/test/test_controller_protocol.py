"""Every registered preset keeps the controller protocol (:mod:`gfvsi_common.controller`): ``compute`` changes no
state, ``reset`` starts over, the controller reads only the ``inputs`` it declares, its ``design_box`` is its file's,
and the shipped presets keep the command ids their bags carry."""

from __future__ import annotations

import math

import numpy as np
import pytest

from gfvsi_common import registry
from gfvsi_common.controller import Controller, Sensed, apply_step
from gfvsi_tools.presets import PRESETS, build_controller
from inverter_plant import load_parameters

PARAMS = load_parameters()
STEPS = 1200  # past the H-infinity estimator's first window (1000 steps), so its evaluation runs too


def _samples(fill: float | None = None, inputs: tuple[str, ...] = ()) -> list[Sensed]:
    """Rated-ish 60 Hz signals with harmonics; with ``fill``, every field outside ``inputs`` but step and t is it."""
    rows = []
    for k in range(STEPS):
        phase = PARAMS.omega0 * k * PARAMS.ts
        values = {"i_inv": 25.0 * math.sin(phase - 0.3) + 2.0 * math.sin(5 * phase),
                  "v_pcc": 311.0 * math.sin(phase) + 9.0 * math.sin(7 * phase),
                  "i_l": 26.0 * math.sin(phase - 0.25), "v_c": 312.0 * math.sin(phase + 0.01),
                  "i_ref": 27.0 * math.sin(phase - 0.32) * (1.0 if k < 700 else 1.5)}
        if fill is not None:
            values = {name: value if name in inputs else fill for name, value in values.items()}
        rows.append(Sensed(k, k * PARAMS.ts, **values))
    return rows


def _run(controller: Controller, samples: list[Sensed], extra_computes: bool = False) -> np.ndarray:
    """The commands of ``samples`` (V); with ``extra_computes``, each step also computes two other steps first."""
    out = []
    for k, sensed in enumerate(samples):
        if extra_computes:
            controller.compute(samples[(k + 7) % len(samples)])
            controller.compute(sensed._replace(i_ref=sensed.i_ref + 1.0))
        out.append(apply_step(controller, sensed, PARAMS.v_dc))
    return np.array(out)


@pytest.mark.parametrize("preset", PRESETS)
def test_compute_changes_nothing_and_reset_starts_over(preset: str) -> None:
    samples = _samples()
    controller = build_controller(preset, PARAMS)
    plain = _run(controller, samples)
    assert np.all(np.isfinite(plain)) and np.max(np.abs(plain)) > 10.0  # it did compute something
    controller.reset()
    # computed but not committed, other steps leave no trace: the same commands to the bit
    np.testing.assert_array_equal(_run(controller, samples, extra_computes=True), plain)
    sensed = samples[5]
    assert controller.compute(sensed) == controller.compute(Sensed(*sensed))  # twice: the same value


@pytest.mark.parametrize("preset", PRESETS)
def test_the_controller_reads_only_its_declared_inputs(preset: str) -> None:
    controller = build_controller(preset, PARAMS)
    assert set(controller.inputs) <= set(Sensed._fields) and controller.inputs
    # what it does not declare is 0 in one run and 977 in the other: the same commands to the bit (a term with a
    # zero gain, such as pr_paper's active damping, may still multiply a field it does not declare)
    with_zero = _run(controller, _samples(0.0, controller.inputs))
    controller.reset()
    np.testing.assert_array_equal(_run(controller, _samples(977.0, controller.inputs)), with_zero)


@pytest.mark.parametrize("preset", PRESETS)
def test_the_design_box_is_the_files(preset: str) -> None:
    row = registry.preset(preset)
    assert build_controller(preset, PARAMS).design_box == row.design_box(row.shipped_file(PARAMS), PARAMS)


def test_the_shipped_presets_keep_the_command_ids_of_their_bags() -> None:
    # a bag names its controller by this id (bag_reader): a changed id would rename the controllers of old bags
    shipped = {"hinf": 0, "pr": 1, "hinf_paper": 2, "pr_paper": 3, "pr_paper_il": 4}
    assert {name: registry.preset(name).command_id for name in shipped} == shipped
    assert {name: registry.preset(name).node for name in shipped} == {
        "hinf": "hinf_controller", "hinf_paper": "hinf_controller", "pr": "pr_baseline", "pr_paper": "pr_baseline",
        "pr_paper_il": "pr_baseline"}
