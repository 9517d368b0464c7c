"""The whole design: Table I + weights YAML -> verified, reduced, discrete, exported H-infinity controller."""

from __future__ import annotations

import datetime
import hashlib
import json
import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import control
import numpy as np
import scipy
import slycot

from gfvsi_common.design_box import DesignBox
from inverter_plant import SystemParameters, load_parameters, resonance_frequency
from inverter_plant.identity import plant_stamp
from inverter_plant.margin_sweep import l_th_axis, margin_sweep
from inverter_plant.sampled_loop import pole_radius

from ..design_file import Design, save_design
from .config import DesignConfig
from .discretize import discretize
from .export_c import footprint, write_c
from .generalized_plant import generalized_plant, pade_delay
from .observer_design import box_si_peak
from .reduction import Reduction, hankel_values, reduce_controller
from .synthesis import SynthesisResult, closed_loop_norm, optimize_d_scales, synthesize
from .uncertainty import GridBox
from .verification import Tracking, edge_theorem, mu_upper_bound, radius_map, tracking

HARMONICS = (1, 3, 5, 7)


@dataclass
class DesignRun:
    """Everything one run produced (``report`` is what goes to ``report.json``)."""

    params: SystemParameters
    box: GridBox
    weights: dict[str, control.StateSpace]
    full: SynthesisResult
    reduction: Reduction
    discrete: control.StateSpace
    tracking: list[Tracking]
    radius: tuple[np.ndarray, np.ndarray, np.ndarray]
    report: dict[str, Any]
    failures: list[str] = field(default_factory=list)


class _Stages:
    def __init__(self, progress: Callable[[str], None]) -> None:
        self.seconds: dict[str, float] = {}
        self.progress = progress
        self._name = ""
        self._start = 0.0

    def start(self, name: str) -> None:
        self.stop()
        self.progress(f"[hinf_design] {name} ...")
        self._name, self._start = name, time.perf_counter()

    def stop(self) -> None:
        if self._name:
            self.seconds[self._name] = round(time.perf_counter() - self._start, 3)
            self._name = ""


def _weights(config: DesignConfig, params: SystemParameters, box: GridBox,
             w_cs_scale: float = 1.0) -> dict[str, control.StateSpace]:
    omega_r = 2.0 * math.pi * (config.f_r_hz or resonance_frequency(params, box.l_th(0.0)))
    return {
        "w_s": config.w_s.system(params.omega0, omega_r),
        "w_cs": replace(config.w_cs, gain=config.w_cs.gain * w_cs_scale).system(params.omega0),
        "w_d": config.w_d.system(params.omega0),
    }


def box_si(params: SystemParameters, controller: control.StateSpace, box: GridBox, points: int) -> float:
    """Return the peak input sensitivity |S_i| of the sampled loop over ``points`` L_Th x both R_Th ends of ``box``.

    inf if the loop is unstable anywhere there (as :func:`.observer_design.box_si_peak`, which ``hinf_tune`` bounds).
    """
    design = Design.from_statespace(controller)  # the 1-DOF design: input e
    l_th = np.linspace(box.l_th(-1.0), box.l_th(1.0), points)
    return box_si_peak(params, design, list(l_th), [box.r_th(-1.0), box.r_th(1.0)])[0]


def _robust_ok(params: SystemParameters, controller: control.StateSpace, box: GridBox, points: int) -> bool:
    d = np.linspace(-1.0, 1.0, points)
    return all(pole_radius(params, controller, box.l_th(dl), box.r_th(dr)) < 1.0 for dl in d for dr in d)


def _choose_order(config: DesignConfig, params: SystemParameters, box: GridBox, plant: control.StateSpace,
                  full: SynthesisResult) -> tuple[Reduction, float]:
    """Find the smallest order whose reduced controller keeps gamma and a stable sampled loop.

    Gamma must stay < 1 (or within 2 % of the full-order gamma if that is already >= 1), and the loop stable on a
    coarse 11 x 11 box grid (the final check uses the fine grid).
    """
    bound = 1.0 if full.gamma < 1.0 else 1.02 * full.gamma
    _, split = hankel_values(full.controller, config.marginal_rad_s)
    orders = [config.order] if config.order else range(max(config.min_order, split.kept.nstates),
                                                       full.controller.nstates + 1)
    for order in orders:
        reduction = reduce_controller(full.controller, order, config.marginal_rad_s)
        gamma = closed_loop_norm(plant, reduction.controller)
        if gamma < bound or config.order:
            discrete = discretize(reduction.controller, params.ts, _prewarp(config))
            if _robust_ok(params, discrete, box, 11) or config.order:
                return reduction, gamma
    reduction = reduce_controller(full.controller, full.controller.nstates, config.marginal_rad_s)
    return reduction, full.gamma


def _prewarp(config: DesignConfig) -> float | None:
    return None if config.prewarp_hz is None else 2.0 * math.pi * config.prewarp_hz


def _versions() -> dict[str, str]:
    return {"control": control.__version__, "slycot": slycot.__version__, "numpy": np.__version__,
            "scipy": scipy.__version__}


def run_design(config: DesignConfig, out: str | Path | None = None,
               progress: Callable[[str], None] = lambda message: None, figures: bool = True) -> DesignRun:
    """Run the pipeline; with ``out`` write hinf_design.yaml, the C files, report.json and the figures there.

    Returns the run; ``run.failures`` lists the verification checks that failed (empty = all passed).
    """
    stages = _Stages(progress)
    stages.start("plant and weights")
    params = config.box_plant(load_parameters(config.plant) if config.plant else load_parameters())
    box = GridBox.from_parameters(params)
    delay_s = config.delay_samples * params.ts
    delay = pade_delay(delay_s, config.pade_order)
    w_cs_scale, attempts = 1.0, 1 + (config.w_cs_backoff_steps if config.w_cs_backoff is not None else 0)
    for attempt in range(attempts):  # with w_cs_backoff: a cheaper control effort until gamma < 1
        weights = _weights(config, params, box, w_cs_scale)

        def build(d_scales: tuple[float, float], weights: dict[str, control.StateSpace] = weights
                  ) -> control.StateSpace:
            return generalized_plant(params, weights["w_s"], weights["w_cs"], weights["w_d"], delay, d_scales)

        stages.start("synthesis (unscaled)")
        unscaled = synthesize(build((1.0, 1.0)), config.gamma_start, config.gamma_rel_tol, config.back_off,
                              config.time_limit_s)
        stages.start("D-scale search")
        d_scales = config.d_scales
        if config.d_scale_iterations:
            d_scales, _ = optimize_d_scales(build, config.d_scales, config.d_scale_iterations,
                                            config.time_limit_s)
        plant = build(d_scales)
        full = synthesize(plant, config.gamma_start, config.gamma_rel_tol, config.back_off, config.time_limit_s)
        if full.gamma < 1.0 or config.w_cs_backoff is None or attempt == attempts - 1:
            break
        progress(f"gamma {full.gamma:.4f} with w_cs.gain {config.w_cs.gain * w_cs_scale:.4g}: backing off by "
                 f"{config.w_cs_backoff:g}")
        w_cs_scale *= config.w_cs_backoff

    stages.start("reduction")
    reduction, gamma_reduced = _choose_order(config, params, box, plant, full)
    stages.start("discretisation")
    discrete = discretize(reduction.controller, params.ts, _prewarp(config))

    stages.start("verification")
    corners = [(0.0, 0.0), (-1.0, -1.0), (-1.0, 1.0), (1.0, -1.0), (1.0, 1.0)]
    tracks = [tracking(params, discrete, box.l_th(dl), box.r_th(dr), HARMONICS) for dl, dr in corners]
    radius = radius_map(params, discrete, box, config.grid_points)
    edges = edge_theorem(params, reduction.controller, box, delay_s, config.edge_pade_order)
    omegas = np.geomspace(1.0, math.pi / params.ts, 400)
    mu = mu_upper_bound(params, reduction.controller, box, delay_s, config.edge_pade_order, omegas,
                        config.time_limit_s)
    sweep = margin_sweep(params, discrete, l_th_axis(config.l_th_limit_h), params.r_th_range)["boundaries"]
    max_radius = float(np.max(radius[2]))
    robust = bool(max_radius < 1.0 and all(edge.stable for edge in edges))
    si_peak = box_si(params, discrete, box, config.si_points)

    failures = []
    if not gamma_reduced < 1.0:
        failures.append(f"gamma of the reduced controller is {gamma_reduced:.3f}, not < 1")
    if max_radius >= 1.0:
        failures.append(f"sampled loop unstable on the box grid: max pole radius {max_radius:.6f}")
    if not si_peak <= config.si_max:
        failures.append(f"peak |S_i| on the box is {si_peak:.3f}, above si_max {config.si_max:g} (modulus margin "
                        f"{1.0 / si_peak:.3f})")
    failures += [f"edge test failed on edge '{edge.name}' (crossing at {edge.crossings})" for edge in edges
                 if not edge.stable]
    for t in tracks:
        at = f"(l_th={t.l_th * 1e3:.3f} mH, r_th={t.r_th:.3f} Ohm)"
        if abs(t.g_mag - 1.0) > config.g_mag_tol:
            failures.append(f"|G(j w0)| = {t.g_mag:.4f} {at}, outside 1 +- {config.g_mag_tol}")
        if abs(t.g_deg) > config.g_deg_tol:
            failures.append(f"angle G(j w0) = {t.g_deg:.2f} deg {at}, outside +-{config.g_deg_tol} deg")
        failures += [f"|Y(j {h} w0)| = {y:.4f} {at} >= {config.y_max}" for h, y in t.y_mag.items()
                     if y >= config.y_max]

    stages.start("export")
    design = Design.from_statespace(discrete, design_box=DesignBox(l_th=box.l_th_range, r_th=box.r_th_range))
    cost = footprint(design)  # of the C export, clamp and anti-windup included
    nominal = tracks[0]
    report: dict[str, Any] = {
        "gamma": gamma_reduced,
        "gamma_full_order": full.gamma,
        "gamma_unscaled": unscaled.gamma,
        "d_scales": list(d_scales),
        "order_full": full.controller.nstates,
        "order": discrete.nstates,
        "hankel_singular_values": reduction.hankel.tolist(),
        "reduction_error_bound": reduction.error_bound,
        "robust_stable": robust,
        "max_pole_radius": max_radius,
        "si_peak": si_peak,
        "w_cs_gain": config.w_cs.gain * w_cs_scale,
        "edge_test": {edge.name: edge.stable for edge in edges},
        "mu_upper_bound": mu,
        "g_w0_mag": nominal.g_mag,
        "g_w0_deg": nominal.g_deg,
        "y_mag": {str(h): v for h, v in nominal.y_mag.items()},
        "corners": [{"l_th": t.l_th, "r_th": t.r_th, "g_w0_mag": t.g_mag, "g_w0_deg": t.g_deg,
                     "y_mag": {str(h): v for h, v in t.y_mag.items()}, "pole_radius": t.pole_radius}
                    for t in tracks],
        # per R_Th end of the box: where |S_i| first exceeds 2 and where stability is lost (None: not up to
        # l_th_limit_h), from inverter_plant.margin_sweep, the same code as `loop_margins`
        "margins": sweep,
        "macs_per_sample": cost.macs_per_sample,
        "memory_bytes": cost.memory_bytes,
        "cpu_share_ts_200MHz": cost.cpu_share,
        "failures": failures,
    }
    if out is not None:
        directory = Path(out)
        directory.mkdir(parents=True, exist_ok=True)
        provenance = {
            "weights_yaml": config.source,
            "weights_yaml_sha256": hashlib.sha256(config.text.encode()).hexdigest(),
            "gamma": float(gamma_reduced), "gamma_unscaled": float(unscaled.gamma), "order": int(discrete.nstates),
            "libraries": _versions(), "date": datetime.datetime.now(datetime.UTC).isoformat(timespec="seconds"),
        }
        design = replace(design, provenance=provenance, plant=plant_stamp(params))
        save_design(directory / "hinf_design.yaml", design)
        write_c(design, directory)
    run = DesignRun(params, box, weights, full, reduction, discrete, tracks, radius, report, failures)
    if out is not None and figures:
        stages.start("figures")
        from .figures import save_figures

        save_figures(run, Path(out))
    stages.stop()
    report["seconds"] = dict(stages.seconds)
    report["seconds"]["total"] = round(sum(stages.seconds.values()), 3)
    if out is not None:
        (Path(out) / "report.json").write_text(json.dumps(report, indent=2) + "\n")
    return run
