"""The L_Th estimator on sensed signals: CASE-3 and case4 with ``hinf`` on the in-process loop, per probe amplitude.

    .venv/bin/python bench/sensor_probe.py [SYSTEM_FILE] [AMPLITUDE_A ...]

(default: the sensors_12bit profile; 0.01 0.03 0.05 A). Per amplitude (the design file's ``schedule.probe``, the
3-cycle window kept): the worst tail (last two cycles of each segment, % of rated RMS) of the true grid current and
of the sensed one, the estimate at the end of each segment, and how long after case4's jump to 4.6 mH the grid reads
weak. Not installed; numbers in README "Sensors".
"""

from __future__ import annotations

import dataclasses
import sys
from pathlib import Path
from tempfile import TemporaryDirectory

import numpy as np
import yaml

import gfvsi_tools.in_process as in_process
import gfvsi_tools.presets as presets
from gfvsi_bringup.scenario import shipped_scenario
from gfvsi_bringup.scenario_file import load_scenario_file
from gfvsi_common.config import shipped_config
from gfvsi_common.controller import Sensed, apply_step
from gfvsi_tools.analysis.pipeline import analyse_run
from hinf_controller.design_file import default_design_path, load_design
from hinf_controller.runtime import StateSpaceController
from inverter_plant import load_parameters


def measure(system: Path, design_file: Path, jump_t_s: float = 0.10, tail_cycles: float = 2.0) -> str:
    params = load_parameters(system)
    shipped = presets.preset_file
    presets.preset_file = lambda preset, system=None: design_file if preset == "hinf" else shipped(preset, system)
    try:
        parts = []
        for case in ("case3", "case4_weak_grid"):
            scenario = dataclasses.replace(load_scenario_file(shipped_scenario(f"{case}.yaml"), "hinf"), system=system)
            run = in_process.simulate_scenario(scenario, params=params)
            data = run.data
            controller = StateSpaceController(load_design(design_file, plant=params))
            estimate, weak = [], []
            for k, (i_ref, i_inv, v_pcc) in enumerate(zip(data.i_ref.tolist(), data.i_inv.tolist(),
                                                          data.v_pcc.tolist(), strict=True)):
                # the loop's own controller, replayed on its inputs
                apply_step(controller, Sensed(k, data.t[k], i_inv, v_pcc, 0.0, 0.0, i_ref), params.v_dc)
                estimate.append(controller.estimator.l_th_h or np.nan)
                weak.append(controller.weak_grid)
            tails, ends = [], []
            for segment in analyse_run(data, scenario, params=params).segments:
                if segment.plan.warmup:
                    continue
                tail = (data.t >= segment.t_end - tail_cycles / params.f0 - 1e-9) & (data.t < segment.t_end - 1e-9)
                rms = [100.0 * float(np.sqrt(np.mean((data.i_ref[tail] - i) ** 2))) / params.i_rated_rms
                       for i in (run.true_i_inv[tail], data.i_inv[tail])]
                tails.append(rms)
                ends.append(1e3 * estimate[int(np.flatnonzero(data.t < segment.t_end - 1e-9)[-1])])
            text = (f"{case}: tail true {max(t[0] for t in tails):.3f} %, sensed {max(t[1] for t in tails):.3f} %, "
                    f"estimates {', '.join(f'{e:.3f}' for e in ends)} mH")
            if case == "case4_weak_grid":
                jump = int(np.flatnonzero(data.t >= jump_t_s - 1e-9)[0])
                later = np.flatnonzero(weak[jump:])
                text += f", weak after {later[0] * params.ts * 1e3:.0f} ms" if later.size else ", never weak"
            parts.append(text)
        return "; ".join(parts)
    finally:
        presets.preset_file = shipped


def main(argv: list[str]) -> None:
    system = Path(argv[0]) if argv else shipped_config("inverter_plant", "system_sensors_12bit.yaml")
    amplitudes = [float(a) for a in argv[1:]] or [0.01, 0.03, 0.05]
    design = yaml.safe_load(Path(default_design_path("hinf")).read_text())
    with TemporaryDirectory() as scratch:
        for amplitude in amplitudes:
            design["schedule"]["probe"]["amplitude_a"] = amplitude
            file = Path(scratch) / f"hinf_probe_{amplitude}.yaml"
            file.write_text(yaml.safe_dump(design, sort_keys=False))
            print(f"probe {amplitude * 1e3:.0f} mA: {measure(system, file)}", flush=True)


if __name__ == "__main__":
    main(sys.argv[1:])
