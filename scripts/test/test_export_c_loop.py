"""The exported C controller equals the Python runtime step by step on the in-process loop's own inputs.

Each scenario runs once on the in-process loop with the Python runtime (the nodes' code); its per-step i_ref, i_inv
and v_pcc then drive a fresh Python controller and the C library (gcc -O2 -Wall -Wextra -Werror, loaded by ctypes)
in float64 and float32. Targets of issue #28: float64 within 1e-9 V, float32 within 0.05 V, the L_Th estimate
within 1 uH, every schedule switch at the same step.
"""

from __future__ import annotations

import ctypes
import dataclasses
import shutil
import subprocess
from functools import cache
from pathlib import Path

import numpy as np
import pytest

import gfvsi_tools.in_process as in_process
from gfvsi_bringup.scenario import shipped_scenario
from gfvsi_bringup.scenario_file import load_scenario_file
from gfvsi_common.controller import Sensed, apply_step
from gfvsi_tools.analysis.bag_reader import RunData
from hinf_controller.design.export_c import write_c
from hinf_controller.design_file import Design, default_design_path, load_design
from hinf_controller.runtime import StateSpaceController, antiwindup_gain
from inverter_plant import load_parameters

pytestmark = pytest.mark.slow
PARAMS = load_parameters()
NAME = "hinf_controller"


class CController:
    """The compiled export of ``design`` (``double`` or float), driven through ctypes like the runtime."""

    def __init__(self, design: Design, directory: Path, double: bool) -> None:
        gcc = shutil.which("gcc")
        assert gcc is not None, "gcc is needed to check the C export"
        write_c(design, directory, NAME)
        library = directory / f"lib{NAME}_{'f64' if double else 'f32'}.so"
        subprocess.run([gcc, "-std=c99", "-O2", "-Wall", "-Wextra", "-Werror", "-shared", "-fPIC",
                        *([f"-D{NAME.upper()}_DOUBLE"] if double else []), str(directory / f"{NAME}.c"),
                        "-o", str(library), "-lm"], check=True, timeout=120)
        self.lib = lib = ctypes.CDLL(str(library))
        self.real = real = ctypes.c_double if double else ctypes.c_float
        signatures = {"init": (None, [real]), "step": (real, [real] * 3), "track": (real, [real] * 4),
                      "saturated": (ctypes.c_int, []), "state_bytes": (ctypes.c_size_t, None)}
        if design.schedule is not None:
            signatures |= {"weak_variant": (ctypes.c_int, []),
                           "estimate": (ctypes.c_int, [ctypes.POINTER(real)] * 2)}
        for name, (restype, args) in signatures.items():
            function = getattr(lib, f"{NAME}_{name}")
            function.restype = restype
            function.argtypes = [] if args is None else [ctypes.c_void_p, *args]
        self.state = ctypes.create_string_buffer(lib.hinf_controller_state_bytes())
        self._l_th, self._r_th = real(), real()
        lib.hinf_controller_init(self.state, PARAMS.v_dc)

    def step(self, i_ref: float, i_inv: float, v_pcc: float) -> float:
        return float(self.lib.hinf_controller_step(self.state, i_ref, i_inv, v_pcc))

    def track(self, v_applied: float, i_ref: float, i_inv: float, v_pcc: float) -> float:
        return float(self.lib.hinf_controller_track(self.state, v_applied, i_ref, i_inv, v_pcc))

    @property
    def saturated(self) -> bool:
        return bool(self.lib.hinf_controller_saturated(self.state))

    @property
    def weak_variant(self) -> bool:
        return bool(self.lib.hinf_controller_weak_variant(self.state))

    @property
    def l_th_h(self) -> float:
        known = self.lib.hinf_controller_estimate(self.state, ctypes.byref(self._l_th), ctypes.byref(self._r_th))
        return float(self._l_th.value) if known else np.nan


@cache
def _loop(preset: str, case: str) -> RunData:
    return in_process.simulate_scenario(load_scenario_file(shipped_scenario(f"{case}.yaml"), preset)).data


def _drive(controller: StateSpaceController | CController, run: RunData, scheduled: bool = True
           ) -> dict[str, np.ndarray]:
    """Step ``controller`` on the run's inputs; per step: v (V), saturated, and if ``scheduled`` variant, L_Th (H)."""
    v, saturated, weak, l_th = [], [], [], []
    for k, (i_ref, i_inv, v_pcc) in enumerate(zip(run.i_ref.tolist(), run.i_inv.tolist(), run.v_pcc.tolist(),
                                                  strict=True)):
        if isinstance(controller, CController):  # the export's own step: its clamp, as on the DSP
            v.append(controller.step(i_ref, i_inv, v_pcc))
            saturated.append(controller.saturated)
        else:  # as the node steps the runtime
            now = Sensed(k, k * PARAMS.ts, i_inv, v_pcc, 0.0, 0.0, i_ref)
            own = controller.compute(now)
            v.append(apply_step(controller, now, PARAMS.v_dc))
            saturated.append(v[-1] != own)
        if scheduled:
            weak.append(controller.weak_variant)
            if isinstance(controller, CController):
                l_th.append(controller.l_th_h)
            else:
                estimate = controller.estimator.l_th_h
                l_th.append(np.nan if estimate is None else estimate)
    return {"v": np.array(v), "saturated": np.array(saturated), "weak": np.array(weak, dtype=bool),
            "l_th": np.array(l_th)}


@pytest.fixture(scope="module")
def exported(tmp_path_factory: pytest.TempPathFactory) -> dict[tuple[str, bool], CController]:
    """Each preset's export built in float64 and float32 (``_fresh`` resets one before use)."""
    out = tmp_path_factory.mktemp("export_c")
    built = {}
    for preset in ("hinf", "hinf_paper"):
        design = load_design(default_design_path(preset), expected_ts=PARAMS.ts)
        for double in (True, False):
            directory = out / f"{preset}_{'f64' if double else 'f32'}"
            built[preset, double] = CController(design, directory, double)
    return built


def _fresh(controller: CController) -> CController:
    controller.lib.hinf_controller_init(controller.state, PARAMS.v_dc)
    return controller


@pytest.mark.parametrize("case", ["case1", "case3", "case4_weak_grid", "case5_distorted_grid"])
def test_default_export_equals_the_runtime(exported: dict[tuple[str, bool], CController], case: str) -> None:
    run = _loop("hinf", case)
    design = load_design(default_design_path("hinf"), expected_ts=PARAMS.ts)
    python = _drive(StateSpaceController(design), run)
    np.testing.assert_array_equal(python["v"], run.v_inv)  # the replay is the loop's own controller
    for double, volts in ((True, 1e-9), (False, 0.05)):
        c = _drive(_fresh(exported["hinf", double]), run)
        assert np.max(np.abs(c["v"] - python["v"])) <= volts, f"float{64 if double else 32}"
        # the clamp and the realisation switch at the very same steps
        np.testing.assert_array_equal(c["saturated"], python["saturated"])
        np.testing.assert_array_equal(np.flatnonzero(np.diff(c["weak"])), np.flatnonzero(np.diff(python["weak"])))
        np.testing.assert_array_equal(np.isnan(c["l_th"]), np.isnan(python["l_th"]))
        # float64: the sums differ by rounding only (re-sync, twiddle table); float32: issue #28's 1 uH
        assert np.nanmax(np.abs(c["l_th"] - python["l_th"])) <= (1e-12 if double else 1e-6)
    if case == "case4_weak_grid":
        assert python["weak"].any(), "case4's weak grid must switch the realisation, or the test checks nothing"


def test_default_export_tracks_like_the_runtime(exported: dict[tuple[str, bool], CController]) -> None:
    # an inactive controller follows another's command (bumpless swap): half the loop's command, so the anti-windup
    # term carries the difference every step
    run = _loop("hinf", "case1")
    design = load_design(default_design_path("hinf"), expected_ts=PARAMS.ts)
    python, c = StateSpaceController(design), _fresh(exported["hinf", True])
    own_python, own_c = [], []
    for k, (v, i_ref, i_inv, v_pcc) in enumerate(zip(run.v_inv.tolist(), run.i_ref.tolist(), run.i_inv.tolist(),
                                                     run.v_pcc.tolist(), strict=True)):
        own_python.append(python.compute(Sensed(k, k * PARAMS.ts, i_inv, v_pcc, 0.0, 0.0, i_ref)))
        python.update(0.5 * v)
        own_c.append(c.track(0.5 * v, i_ref, i_inv, v_pcc))
    assert np.max(np.abs(np.array(own_c) - np.array(own_python))) <= 1e-9


def _float32_coefficients(design: Design) -> Design:
    def rounded(m: np.ndarray) -> np.ndarray:
        return np.asarray(m, np.float32).astype(np.float64)

    gain = design.antiwindup if design.antiwindup is not None else antiwindup_gain(design)
    return dataclasses.replace(design, a=rounded(design.a), b=rounded(design.b), c=rounded(design.c),
                               d=rounded(design.d), antiwindup=rounded(gain))


def test_paper_export_equals_the_runtime_with_its_clamp(exported: dict[tuple[str, bool], CController]) -> None:
    run = _loop("hinf_paper", "case1")  # saturates at the 150 % step: the clamp and the anti-windup are exercised
    design = load_design(default_design_path("hinf_paper"), expected_ts=PARAMS.ts)
    python = _drive(StateSpaceController(design), run, scheduled=False)
    assert python["saturated"].sum() >= 5
    c64 = _drive(_fresh(exported["hinf_paper", True]), run, scheduled=False)
    assert np.max(np.abs(c64["v"] - python["v"])) <= 1e-9
    np.testing.assert_array_equal(c64["saturated"], python["saturated"])
    # float32: this realisation is sensitive to its coefficients' float32 rounding (alone it moves v by 0.065 V,
    # measured), so the arithmetic is compared with the runtime on those rounded coefficients (measured 0.004 V),
    # and the whole difference against the coefficients' own effect
    c32 = _drive(_fresh(exported["hinf_paper", False]), run, scheduled=False)
    rounded = _drive(StateSpaceController(_float32_coefficients(design)), run, scheduled=False)
    assert np.max(np.abs(c32["v"] - rounded["v"])) <= 0.01
    assert np.max(np.abs(c32["v"] - python["v"])) <= 0.01 + np.max(np.abs(rounded["v"] - python["v"]))
