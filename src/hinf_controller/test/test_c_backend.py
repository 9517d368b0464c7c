"""The C back-end (the design's C export built by gcc, loaded by ctypes) is the runtime controller: the same
commands, clamp, tracking, schedule and estimate, from a build cached by the design file's digest.

(The export's own step-for-step equality on the in-process loop's inputs: scripts/test/test_export_c_loop.py; the
back-end in the node over DDS: test/test_c_backend_graph.py.)
"""

from __future__ import annotations

import hashlib
from pathlib import Path

import numpy as np
import pytest

from gfvsi_common.controller import Sensed, apply_step
from hinf_controller.c_backend import CBackendError, CStateSpaceController, build_library, make_controller
from hinf_controller.design_file import default_design_path, load_design
from hinf_controller.runtime import StateSpaceController
from inverter_plant import load_parameters

PARAMS = load_parameters()
FILE = default_design_path("hinf")
DESIGN = load_design(FILE, plant=PARAMS)
DIGEST = hashlib.sha256(Path(FILE).read_bytes()).hexdigest()


def _inputs(steps: int, amplitude_a: float) -> list[tuple[float, float, float]]:
    """A 60 Hz reference of ``amplitude_a``, a grid current 10 % off it with noise, the grid voltage (A, A, V)."""
    rng = np.random.default_rng(28)
    phase = 2.0 * np.pi * PARAMS.f0 * PARAMS.ts * np.arange(steps)
    i_ref = amplitude_a * np.sin(phase)
    i_inv = 0.9 * i_ref + rng.normal(0.0, 0.5, steps)
    v_pcc = np.sqrt(2.0) * PARAMS.v_rms * np.sin(phase)
    return list(zip(i_ref.tolist(), i_inv.tolist(), v_pcc.tolist(), strict=True))


def _sensed(k: int, u: tuple[float, float, float]) -> Sensed:
    i_ref, i_inv, v_pcc = u
    return Sensed(k, k * PARAMS.ts, i_inv, v_pcc, 0.0, 0.0, i_ref)


@pytest.fixture(scope="module")
def cache(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return tmp_path_factory.mktemp("cache")


@pytest.mark.slow  # two gcc builds
def test_c_backend_equals_the_runtime_in_double_and_within_float32_rounding(cache: Path) -> None:
    # 150 A on a 10 % error saturates the command: the clamp, the anti-windup term, the estimator all run
    inputs = _inputs(4000, 150.0)
    python = StateSpaceController(DESIGN)
    runs = {}
    for real in ("float64", "float32"):
        c = CStateSpaceController(DESIGN, PARAMS.v_dc, DIGEST, real, cache)
        python.reset()
        v_c, v_py, sat_c, sat_py = [], [], [], []
        for k, u in enumerate(inputs):
            now = _sensed(k, u)
            own_c, own_py = c.compute(now), python.compute(now)  # no side effect: apply_step computes them again
            v_c.append(apply_step(c, now, PARAMS.v_dc))
            v_py.append(apply_step(python, now, PARAMS.v_dc))
            sat_c.append(v_c[-1] != own_c)
            sat_py.append(v_py[-1] != own_py)
        assert sum(sat_py) > 100 and sat_c == sat_py
        runs[real] = float(np.max(np.abs(np.subtract(v_c, v_py))))
        if real == "float64":  # float32 may flip an acceptance test at its threshold: on these inputs, whose
            # v_pcc is no grid's answer to the current, one window is accepted at 25 nH (measured)
            assert c.estimator.l_th_h == pytest.approx(python.estimator.l_th_h, abs=1e-12)
            # the state read from the C struct is the runtime's state
            assert np.max(np.abs(c.state - python.state)) <= 1e-9 * np.max(np.abs(python.state))
        c.reset()
        assert not c.state.any() and c.estimator.l_th_h is None
    assert runs["float64"] <= 1e-9  # the same operations in the same order, in double
    assert runs["float32"] <= 0.05  # issue #28's float32 target
    assert runs["float32"] > 0.0  # float32 did run


@pytest.mark.slow  # a gcc build
def test_track_follows_another_command_as_the_runtime(cache: Path) -> None:
    c = CStateSpaceController(DESIGN, PARAMS.v_dc, DIGEST, "float64", cache)
    python = StateSpaceController(DESIGN)
    worst = 0.0
    for k, u in enumerate(_inputs(2000, 20.0)):
        now = _sensed(k, u)
        worst = max(worst, abs(c.compute(now) - python.compute(now)))
        applied = 100.0 * np.sin(0.01 * k)  # another controller's command
        apply_step(c, now, PARAMS.v_dc, applied)
        apply_step(python, now, PARAMS.v_dc, applied)
    assert worst <= 1e-9


def test_the_build_is_cached_by_the_design_digest_outside_the_source_tree(cache: Path) -> None:
    first = build_library(DESIGN, DIGEST, "float32", cache)
    assert first.parent == cache / "c_backend" / DIGEST[:16]
    assert {p.name for p in first.parent.iterdir()} >= {"hinf_controller.c", "hinf_controller.h", first.name}
    built = first.stat().st_mtime_ns
    again = build_library(DESIGN, DIGEST, "float32", cache)
    assert again == first and again.stat().st_mtime_ns == built  # reused, not rebuilt
    assert not list(Path(FILE).parent.glob("*.so"))


def test_make_controller_picks_the_backend_and_refuses_unknown_ones(cache: Path,
                                                                   monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("GFVSI_CACHE_DIR", str(cache))
    assert isinstance(make_controller(DESIGN, FILE, PARAMS.v_dc), StateSpaceController)
    c = make_controller(DESIGN, FILE, PARAMS.v_dc, "c")
    assert isinstance(c, CStateSpaceController) and c.backend == "c float32"
    assert c.library.is_relative_to(cache)
    with pytest.raises(ValueError, match=r"backend must be one of \['python', 'c'\], got 'fortran'"):
        make_controller(DESIGN, FILE, PARAMS.v_dc, "fortran")
    with pytest.raises(ValueError, match="real type must be one of"):
        make_controller(DESIGN, FILE, PARAMS.v_dc, "c", "float16")


def test_without_gcc_the_backend_says_what_to_do(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("PATH", str(tmp_path))
    with pytest.raises(CBackendError, match=r"needs gcc on PATH .* or run with backend 'python'"):
        build_library(DESIGN, DIGEST, "float32", tmp_path / "cache")
    assert not (tmp_path / "cache").exists()  # refused before anything is written
