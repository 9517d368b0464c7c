"""The shipped design passes every verification check, its files are consistent, the C export equals the Python
controller, and impossible weights fail with a message. The pipeline runs once per session (the conftest's
``shipped_design_run``, shared with test_hinf_node_design); the tests that use it or run hinfsyn are marked slow."""

from __future__ import annotations

import json
import shutil
import subprocess
from pathlib import Path

import control
import numpy as np
import pytest
import yaml

from hinf_controller.design.cli import main
from hinf_controller.design.config import DEFAULT_CONFIG
from hinf_controller.design.export_c import float32_error_bound, float32_error_scale, simulate
from hinf_controller.design_file import Design, load_design
from inverter_plant import load_parameters
from inverter_plant.parameters import default_parameters_path
from inverter_plant.sampled_loop import closed_loop

PARAMS = load_parameters()
REPORT_KEYS = {"gamma", "gamma_unscaled", "order_full", "order", "robust_stable", "max_pole_radius",
               "mu_upper_bound", "g_w0_mag", "g_w0_deg", "y_mag", "margins", "macs_per_sample", "seconds"}


@pytest.mark.slow
def test_shipped_design_passes_every_check(shipped_design_run) -> None:
    run, out = shipped_design_run
    assert run.failures == []
    report = json.loads((out / "report.json").read_text())
    assert REPORT_KEYS <= set(report)
    assert report["gamma"] < 1.0 and report["robust_stable"] is True
    assert report["max_pole_radius"] < 1.0 and report["mu_upper_bound"] < 1.0
    # The remark on the printed M: z_Delta carries i_inv, so without D-scales gamma >= sqrt(2)|G(j w0)|.
    assert report["gamma_unscaled"] >= np.sqrt(2.0) * report["g_w0_mag"] * 0.99
    assert abs(report["g_w0_mag"] - 1.0) <= 0.02 and abs(report["g_w0_deg"]) <= 2.0
    assert set(report["y_mag"]) == {"1", "3", "5", "7"} and max(report["y_mag"].values()) < 0.2
    # stable beyond the paper's box at both R_Th ends (None: stable up to the search limit)
    for boundaries in report["margins"].values():
        assert boundaries["l_th_unstable_h"] is None or boundaries["l_th_unstable_h"] > 5.3e-4
    assert report["order"] <= report["order_full"]
    assert run.radius[2].shape[0] >= 41
    for name in ("weights.png", "g_y_bode.png", "robustness_map.png"):
        assert (out / name).stat().st_size > 1000


@pytest.mark.slow
def test_design_file_is_the_verified_controller(shipped_design_run) -> None:
    run, out = shipped_design_run
    design = load_design(out / "hinf_design.yaml", expected_ts=PARAMS.ts)
    assert design.order == run.report["order"]
    assert design.provenance["gamma"] == pytest.approx(run.report["gamma"])
    assert len(design.provenance["weights_yaml_sha256"]) == 64
    # Re-verify from the file alone: same G(j w0) as the report (bit-exact round trip, so 1e-12).
    loop = closed_loop(PARAMS, design.to_statespace(), 0.5 * sum(PARAMS.l_th_range), 0.5 * sum(PARAMS.r_th_range))
    g = complex(loop(np.exp(1j * PARAMS.omega0 * PARAMS.ts))[0, 0])
    assert abs(g) == pytest.approx(run.report["g_w0_mag"], rel=1e-12)


@pytest.mark.slow
def test_c_export_matches_python(shipped_design_run, tmp_path: Path) -> None:
    _, out = shipped_design_run
    gcc = shutil.which("gcc")
    assert gcc is not None, "gcc is needed to check the C export"
    design = load_design(out / "hinf_design.yaml")
    # A recorded-like error signal: the closed loop at the stiff corner tracking a rated 60 Hz reference from
    # rest against a grid emf with 3 % 5th harmonic (start-up transient, then steady state), 10 000 samples.
    steps = 10_000
    t = np.arange(steps) * PARAMS.ts
    i_ref = PARAMS.i_rated_peak * np.sin(PARAMS.omega0 * t)
    v_th = np.sqrt(2.0) * PARAMS.v_rms * (np.sin(PARAMS.omega0 * t) + 0.03 * np.sin(5 * PARAMS.omega0 * t))
    loop = closed_loop(PARAMS, design.to_statespace(), PARAMS.l_th_range[0], PARAMS.r_th_range[0])
    i_inv = control.forced_response(loop, T=t, U=np.vstack([i_ref, v_th])).outputs[0]
    e = (i_ref - i_inv).astype(np.float32).astype(np.float64)
    main_c = tmp_path / "main.c"
    main_c.write_text(
        '#include <stdio.h>\n#include "hinf_controller.h"\n'
        "int main(void) {\n    hinf_controller_state_t s;\n"
        f"    hinf_controller_init(&s, {PARAMS.v_dc!r}f);\n    float e;\n"  # the runtime's clamp, not reached here
        '    while (scanf("%f", &e) == 1) {\n'
        '        printf("%.9e\\n", (double)hinf_controller_step(&s, e, 0.0f, 0.0f));  /* i_ref - i_inv = e */\n'
        "    }\n    return 0;\n}\n"
    )
    binary = tmp_path / "hinf_test"
    subprocess.run([gcc, "-std=c99", "-O2", "-Wall", "-Wextra", "-Werror", "-I", str(out), str(main_c),
                    str(out / "hinf_controller.c"), "-o", str(binary), "-lm"], check=True, timeout=60)
    result = subprocess.run([str(binary)], input="\n".join(f"{x:.9e}" for x in e), capture_output=True,
                            text=True, check=True, timeout=60)
    v_c = np.array([float(line) for line in result.stdout.split()])
    v_py, states = simulate(design, e)
    assert v_c.shape == v_py.shape == (steps,)
    # The C file holds the coefficients rounded to float32 (9 digits round to the nearest float), a fixed
    # perturbation of the controller, not the random rounding export_c's standard model describes: measured, it
    # alone moves v by 0.044 V here (0.020 V with the previous design, whose coefficients rounded more kindly).
    # So the C arithmetic is compared with the float64 run of those float32 coefficients, to six standard
    # deviations of float32 rounding propagated through the controller (measured: 0.4 sigma); the worst-case bound
    # (coefficient and arithmetic rounding) holds for the whole difference but is ~1000x looser (the lightly
    # damped 60 Hz resonator adds the rounding of ~25 000 steps).
    rounded = Design(design.ts, *(np.asarray(m, np.float32).astype(np.float64) for m in (design.a, design.b,
                                                                                          design.c, design.d)))
    v_rounded, states_rounded = simulate(rounded, e)
    scale = float32_error_scale(rounded, e, states_rounded)
    assert 6.0 * scale < 1e-3 * np.max(np.abs(v_py)), "the tolerance itself must be small for the test to mean anything"
    assert np.max(np.abs(v_c - v_rounded)) <= 6.0 * scale
    # float32 coefficients change the command by < 0.1 % of its peak (measured 1.2e-4).
    assert np.max(np.abs(v_rounded - v_py)) <= 1e-3 * np.max(np.abs(v_py))
    assert np.max(np.abs(v_c - v_py)) <= float32_error_bound(design, e, states)


@pytest.mark.slow  # runs hinfsyn (in a forked child), though the infeasible problem fails within 0.1 s
def test_impossible_weight_fails_with_a_message(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    # |S| -> 1 at high frequency, so a W_S of 1000 up to 100 kHz forces gamma >= ~1000: infeasible from the start.
    data = yaml.safe_load(DEFAULT_CONFIG.read_text())
    data["w_s"]["gain"] = 1000.0
    data["w_s"]["rolloff_hz"] = 1.0e5
    config = tmp_path / "impossible.yaml"
    config.write_text(yaml.safe_dump(data))
    assert main(["--config", str(config), "--out", str(tmp_path / "out"), "--no-figures"]) == 1
    assert "ask the impossible" in capsys.readouterr().err


def test_bad_yaml_is_a_usage_error(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    config = tmp_path / "bad.yaml"
    config.write_text("w_s: 3\n")
    assert main(["--config", str(config), "--out", str(tmp_path / "out")]) == 2
    assert "w_s" in capsys.readouterr().err


@pytest.mark.parametrize(("plant", "problem"), [
    ("negative", "l_f_h: must be > 0, got -0.002"),
    ("missing", "cannot read the parameter file (No such file or directory)"),
])
def test_a_bad_plant_file_is_one_line_and_exit_2(tmp_path: Path, capsys: pytest.CaptureFixture[str], plant: str,
                                                 problem: str) -> None:
    plant_file = tmp_path / "plant.yaml"
    if plant == "negative":
        plant_file.write_text(default_parameters_path().read_text().replace("l_f_h: 2.0e-3", "l_f_h: -2.0e-3"))
    weights = tmp_path / "weights.yaml"
    weights.write_text(DEFAULT_CONFIG.read_text().replace("plant: null", f"plant: {plant_file}", 1))
    assert main(["--config", str(weights), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert problem in err and "Traceback" not in err
