"""Controller presets as LTI systems (what ``loop_margins`` analyses) equal the runtime controllers the nodes run,
and the margins of the PR baseline lose stability where the issue measured (2.59 mH)."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
import yaml

from gfvsi_common import registry
from gfvsi_common.controller import Sensed, apply_step
from gfvsi_tools import margins
from gfvsi_tools.presets import PRESETS, build_controller, controller_system
from hinf_controller.design_file import load_design
from hinf_controller.preset import NODE as HINF_NODE
from inverter_plant import load_parameters
from inverter_plant.margin_sweep import l_th_axis, margin_sweep
from inverter_plant.parameters import default_parameters_path
from inverter_plant.simulator import InverterPlant
from pr_baseline.gains import default_gains_path

PARAMS = load_parameters()


@pytest.mark.parametrize("preset", [preset for preset in PRESETS if registry.preset(preset).lti is not None])
def test_lti_model_equals_the_runtime_controller(preset: str) -> None:
    """The runtime's commands equal the LTI system's to 1e-9 V, each closing the loop on its own plant simulator.

    In closed loop because a controller alone may diverge (a model-based one feeds its own delayed command back with
    a gain > 1), where rounding would grow without bound; both loops are stable, on 1 mH at 0.1 pu, so it stays at
    ~1e-12 of the commands. A design with a feed-forward schedule adds its L_Th estimator's probe (a sinusoid) to the
    reference; the LTI system gets it too. 400 steps are shorter than the estimator's window, so the design's own
    realisation runs; from rest at the emf's zero crossing, pr_paper_il's first v_pcc difference is zero in both."""
    n = 400
    # a sinusoid with white noise, which excites every mode of both loops (10 mA: the model-based presets take the
    # reference's exosystem from two samples, which multiplies its noise by ~1 / (w0 Ts), 53 here, on the command;
    # with their start-up from an empty PCC estimate, 0.1 pu keeps every command inside the bridge's limit)
    i_ref = (0.1 * PARAMS.i_rated_peak * np.sin(PARAMS.omega0 * PARAMS.ts * np.arange(n))
             + np.random.default_rng(3).normal(0.0, 0.01, n))
    row = registry.preset(preset)
    schedule = load_design(row.shipped_file(PARAMS)).schedule if row.node == HINF_NODE else None
    probe = np.zeros(n)
    if schedule is not None:
        settings = schedule.settings.probe
        probe = settings.amplitude * np.sin(2.0 * np.pi * settings.frequency * PARAMS.ts * np.arange(n))
    runtime, system = build_controller(preset, PARAMS), controller_system(preset, PARAMS)
    a, b, c, d = (np.asarray(m, dtype=float) for m in (system.A, system.B, system.C, system.D))
    plants = [InverterPlant(PARAMS, l_th=1e-3), InverterPlant(PARAMS, l_th=1e-3)]
    x, held, got, expected = np.zeros(a.shape[0]), [0.0, 0.0], [], []
    for k in range(n):
        own, lti = (plant.measure() for plant in plants)
        got.append(apply_step(runtime, Sensed(k, own.t, own.i_inv, own.v_pcc, own.i_l, own.v_c, i_ref[k]),
                              PARAMS.v_dc))
        signals = {"i_ref": i_ref[k] + probe[k], "e": i_ref[k] + probe[k] - lti.i_inv, "i_inv": lti.i_inv,
                   "v_pcc": lti.v_pcc, "i_l": lti.i_l, "v_c": lti.v_c}
        u = np.array([signals[name] for name in system.input_labels])
        expected.append(float((c @ x + d @ u)[0]))
        x = a @ x + b @ u
        for plant, command in zip(plants, held, strict=True):
            plant.advance(command)
        held = [got[-1], expected[-1]]
    assert max(abs(v) for v in got) < PARAMS.v_dc  # no clip: the LTI system has none
    assert np.max(np.abs(np.array(got) - expected)) <= 1e-9 * max(1.0, float(np.max(np.abs(expected))))


def test_pr_loses_stability_between_2_4_and_2_8_mh() -> None:
    sweep = margin_sweep(PARAMS, controller_system("pr", PARAMS), l_th_axis(points=31))
    for r_th, boundaries in sweep["boundaries"].items():
        print(f"pr, R_Th = {r_th}: unstable from {boundaries['l_th_unstable_h'] * 1e3:.3f} mH")
        assert 2.4e-3 < boundaries["l_th_unstable_h"] < 2.8e-3
        assert boundaries["scr_unstable"] == pytest.approx(
            PARAMS.v_rms**2 / (PARAMS.omega0 * boundaries["l_th_unstable_h"]) / PARAMS.s_rated)


@pytest.mark.slow
def test_loop_margins_cli_writes_json_and_figure(tmp_path: Path) -> None:
    assert margins.main(["--out", str(tmp_path), "--presets", "pr", "hinf", "--points", "9"]) == 0
    data = json.loads((tmp_path / "margins.json").read_text())
    assert set(data) == {"pr", "hinf"}
    assert (tmp_path / "margins.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    stiff = next(p for p in data["hinf"]["points"] if p["l_th"] == 0.0 and p["r_th"] == 0.0)
    assert stiff["stable"] and math.isinf(stiff["scr"])


def test_the_margins_are_taken_at_the_ends_of_the_systems_r_th_range(tmp_path: Path) -> None:
    """R_Th is not typed: Table I's box gives 0 and 0.05 Ohm; a system whose range is 0.02-0.1 Ohm (the same
    inverter: its stamp still fits) is swept at those ends, and more resistance only damps the PR loop."""
    assert list(margin_sweep(PARAMS, controller_system("pr", PARAMS), l_th_axis(points=3))["boundaries"]) == ["0",
                                                                                                          "0.05"]
    document = yaml.safe_load(Path(default_parameters_path()).read_text()) | {"r_th_range_ohm": [0.02, 0.1]}
    (tmp_path / "system.yaml").write_text(yaml.safe_dump(document))
    params = load_parameters(tmp_path / "system.yaml")
    sweep = margin_sweep(params, controller_system("pr", params), l_th_axis(points=31))
    assert list(sweep["boundaries"]) == ["0.02", "0.1"]
    lost = [sweep["boundaries"][key]["l_th_unstable_h"] for key in ("0.02", "0.1")]
    assert 2.4e-3 < lost[0] < lost[1]


def test_loop_margins_refuses_a_preset_made_for_another_inverter(tmp_path: Path,
                                                                capsys: pytest.CaptureFixture[str]) -> None:
    """Table I at 230 V: no gains beside it, and Table I's put there, are each refused in one line."""
    other = tmp_path / "mine.yaml"
    other.write_text(default_parameters_path().read_text().replace("v_rms: 240.0", "v_rms: 230.0"))
    arguments = ["--presets", "pr", "--system", str(other), "--points", "3"]
    assert margins.main(["--out", str(tmp_path / "a"), *arguments]) == 2
    assert f"mine.yaml has no pr.yaml (looked for {tmp_path / 'mine' / 'pr.yaml'}); make it: pr_design --system " \
           in capsys.readouterr().err
    (tmp_path / "mine").mkdir()
    (tmp_path / "mine" / "pr.yaml").write_text(default_gains_path("pr").read_text())
    assert margins.main(["--out", str(tmp_path / "b"), *arguments]) == 2
    assert "was made for another inverter: v_rms 240 (here 230)" in capsys.readouterr().err
